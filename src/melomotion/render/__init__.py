"""Turning a Performance into things people and programs look at.

=====================  ==========================================================
:func:`export_rows`    one row per cue, every joint's held value, in degrees or controller units
:func:`write_export`   those rows as CSV or JSON
:func:`plot_performance`  joint angles against time with note onsets marked (matplotlib)
:func:`plot_scenario`  original vs modified scenario data (thesis Fig. 5.21, 5.22)
:func:`render_video`   MP4 of the performance with its music (:mod:`.video`)
=====================  ==========================================================
"""

from .export import export_rows, write_export
from .plot import plot_performance, plot_scenario

__all__ = ["export_rows", "plot_performance", "plot_scenario", "write_export"]
