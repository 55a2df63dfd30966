"""Turning a Performance into things people and programs look at.

=====================  ==========================================================
:func:`export_rows`    one row per cue, every joint's held value, in degrees or controller units
:func:`write_export`   those rows as CSV or JSON
:func:`plot_performance`  joint angles against time with note onsets marked (matplotlib)
=====================  ==========================================================
"""

from .export import export_rows, write_export
from .plot import plot_performance

__all__ = ["export_rows", "plot_performance", "write_export"]
