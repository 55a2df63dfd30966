"""Export a performance as a table: one row per cue, ``t`` then one column per joint.

A cue moves only some joints; the others keep their last target (home before the first cue), so
each row is the robot's whole commanded pose at that cue. Units: ``degrees``, or the name of a
controller the robot file calibrates (``asc16``, ``ssc32``, ``rcb1``, ...), converted with each
joint's calibration (``units = zero + degrees * per_degree``), so the thesis's ASC16 counts come
back.
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

from .._io import atomic_write_text
from ..errors import InputError
from ..performance import Performance


def _fmt(v: float) -> str:
    s = f"{v:.6f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def export_rows(perf: Performance, units: str = "degrees") -> tuple[list[str], list[list[float]]]:
    """Header and rows of the export table."""
    joints = perf.joints
    if units != "degrees":
        missing = [j.name for j in perf.robot.joints if units not in j.controllers]
        if missing:
            covering = ["degrees"] + [
                c
                for c in perf.robot.controllers
                if all(c in j.controllers for j in perf.robot.joints)
            ]
            shown = ", ".join(missing[:4]) + (
                f" and {len(missing) - 4} more" if len(missing) > 4 else ""
            )
            raise InputError(
                None,
                f"robot {perf.robot.name!r} has no {units} calibration for {len(missing)} of its "
                f"{len(perf.robot.joints)} joints ({shown}); units that cover every joint: "
                f"{', '.join(covering)}",
            )
    pose = perf.robot.home
    rows = []
    for cue in perf.cues:
        pose.update(cue.targets)
        if units == "degrees":
            vals = [pose[j] for j in joints]
        else:
            vals = [perf.robot.to_units(units, j, pose[j]) for j in joints]
        rows.append([cue.t, *vals])
    return ["t", *joints], rows


def write_export(
    perf: Performance, path: str | os.PathLike | None, *, fmt: str = "csv", units: str = "degrees"
) -> str:
    """Write the export table to ``path`` (atomically); return its text either way."""
    header, rows = export_rows(perf, units)
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            w.writerow([_fmt(v) for v in r])
        text = buf.getvalue()
    elif fmt == "json":
        text = (
            json.dumps(
                {"robot": perf.robot.name, "units": units, "columns": header, "rows": rows},
                indent=1,
            )
            + "\n"
        )
    else:
        raise InputError(None, f"unknown export format {fmt!r}; use csv or json")
    if path is not None:
        atomic_write_text(Path(path), text)
    return text
