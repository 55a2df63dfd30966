"""Motion: the commanded trajectory, the servo model that follows it, and shaping.

=========================  ==================================================================
:func:`plan_commands`      the commanded trajectory: what leaves for each joint, and when
:class:`Capabilities`      what a controller can be told (speed, acceleration) and its wire
:func:`simulate`           the servo model over a performance's commanded trajectory
:func:`follow`             the servo model over any set-points (a plan's, or decoded bytes)
:func:`command_times`      when each cue's move departs (the ideal controller)
=========================  ==================================================================
"""

from ..robots.dynamics import move_time
from .commanded import IDEAL, Capabilities, CommandPlan, CuePlan, SetPoint, plan_commands
from .servo import ServoReport, Trajectory, command_times, follow, simulate

__all__ = [
    "IDEAL",
    "Capabilities",
    "CommandPlan",
    "CuePlan",
    "ServoReport",
    "SetPoint",
    "Trajectory",
    "command_times",
    "follow",
    "move_time",
    "plan_commands",
    "simulate",
]
