"""Motion: what the servos do with a performance's commands.

=====================  ==========================================================
:func:`simulate`       the predicted trajectory of every joint (servo model), and a reach report
:func:`move_time`      trapezoidal rest-to-rest move time for a distance, speed and acceleration
:func:`command_times`  when each cue's command takes effect as a show plays it (lead included)
=====================  ==========================================================
"""

from .servo import ServoReport, Trajectory, command_times, move_time, simulate

__all__ = ["ServoReport", "Trajectory", "command_times", "move_time", "simulate"]
