"""Servo-controller drivers, chosen by name and imported lazily.

=============  =================================================================================
``sim``        a virtual controller (no hardware), simulates the servos and logs every command
``asc16``      Medonis ASC16, the thesis's board (binary, 9600 baud)
``ssc32``      Lynxmotion SSC-32/32U (ASCII group moves)
``maestro``    Pololu Maestro (compact or Pololu protocol, optional CRC-7)
``rcb1``       Kondo RCB-1 (12-channel frames, the KHR-1's own board)
``dynamixel``  ROBOTIS Dynamixel Protocol 2.0 (X series)
=============  =================================================================================

Every driver puts the safety gate (joint and speed limits) in front of every command; see
:mod:`melomotion.drivers.base`. Emulators for the tests live in :mod:`melomotion.drivers.emulators`.
"""

from __future__ import annotations

from importlib import import_module

from ..errors import InputError
from .base import Command, DriverError, SafetyGate, ServoController, check_port, list_ports

DRIVERS = {
    "sim": "sim:SimDriver",
    "asc16": "asc16:ASC16Driver",
    "ssc32": "ssc32:SSC32Driver",
    "maestro": "maestro:MaestroDriver",
    "rcb1": "rcb1:RCB1Driver",
    "dynamixel": "dynamixel:DynamixelDriver",
}


def get_driver(name: str) -> type[ServoController]:
    """The driver class called ``name``."""
    try:
        module, cls = DRIVERS[name].split(":")
    except KeyError:
        raise InputError(None, f"unknown driver {name!r}; drivers: {', '.join(DRIVERS)}") from None
    return getattr(import_module(f"{__name__}.{module}"), cls)


__all__ = [
    "DRIVERS",
    "Command",
    "DriverError",
    "SafetyGate",
    "ServoController",
    "check_port",
    "get_driver",
    "list_ports",
]
