"""Emulated controllers for the tests: decode a driver's byte stream, check checksums and framing,
reject malformed packets, answer like the hardware, and simulate the servos' motion.

=====================  ==========================================================
:class:`ASC16Emulator`      binary moves and accelerations
:class:`SSC32Emulator`      ASCII group moves, ``VER``, ``Q``
:class:`MaestroEmulator`    compact / Pololu protocol, CRC-7, get errors
:class:`RCB1Emulator`       16-byte frames with checksum, ``ID 06`` replies
:class:`DynamixelEmulator`  Protocol 2.0 packets, CRC-16, stuffing, status replies
:class:`PtyLink`            an emulator behind a pseudo-terminal pair, for pyserial
:class:`EmulatorPort`       an emulator behind an in-memory port (a driver's ``serial``)
=====================  ==========================================================
"""

from .base import Emulator, EmulatorPort, PtyLink
from .protocols import (
    ASC16Emulator,
    DynamixelEmulator,
    MaestroEmulator,
    RCB1Emulator,
    SSC32Emulator,
)

EMULATORS = {
    "asc16": ASC16Emulator,
    "ssc32": SSC32Emulator,
    "maestro": MaestroEmulator,
    "rcb1": RCB1Emulator,
    "dynamixel": DynamixelEmulator,
}

__all__ = [
    "EMULATORS",
    "ASC16Emulator",
    "DynamixelEmulator",
    "Emulator",
    "EmulatorPort",
    "MaestroEmulator",
    "PtyLink",
    "RCB1Emulator",
    "SSC32Emulator",
]
