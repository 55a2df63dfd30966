"""Plot a performance: commanded joint angle against time, one panel per joint group, with the
time markers (note onsets) that cued each move (like thesis Fig. 5.18, in degrees with the joint
limits shaded).

matplotlib is imported here, inside the function, so the command line starts fast.
"""

from __future__ import annotations

import os
from pathlib import Path

from .._io import atomic_write
from ..errors import InputError
from ..performance import Performance

PLOT_FORMATS = ("png", "svg", "pdf")


def plot_performance(
    perf: Performance,
    path: str | os.PathLike,
    *,
    t_max: float | None = None,
    title: str | None = None,
    dpi: int = 110,
    simulated: bool = False,
) -> Path:
    """Draw ``perf`` to an image file (PNG, SVG or PDF by extension), written atomically.

    Parameters
    ----------
    t_max : float, optional
        Show only the first ``t_max`` seconds (default: the whole performance).
    simulated : bool
        Draw the servo model's trajectory over the commanded targets.
    """
    fmt = Path(path).suffix.lstrip(".").lower()
    if fmt not in PLOT_FORMATS:
        raise InputError(
            path, f"plot format {fmt or '(none)'!r} not supported; use {', '.join(PLOT_FORMATS)}"
        )
    fig = performance_figure(perf, t_max=t_max, title=title, simulated=simulated)
    return _save(fig, path, fmt, dpi)


def performance_figure(
    perf: Performance, *, t_max: float | None = None, title: str | None = None, simulated=False
):
    """The matplotlib figure :func:`plot_performance` saves: one panel per joint group, the
    commanded targets as steps, each joint's limits as dashed lines of its colour, the servo
    model's trajectory when ``simulated``, and each panel's legend outside it, on the right."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    robot = perf.robot
    moved = [j for j in robot.joints if any(j.name in c.targets for c in perf.cues)]
    joints = moved or robot.joints
    groups: dict[str, list] = {}
    for j in joints:
        groups.setdefault(j.group, []).append(j)
    end = perf.duration_s if t_max is None else t_max
    fig, axes = plt.subplots(
        len(groups), 1, sharex=True, figsize=(10, 1.9 * len(groups) + 1.0), squeeze=False
    )
    onsets = [
        c.t
        for c in perf.cues
        if c.t <= end and (c.cause.get("kind") == "note" or c.cause.get("marker") is not None)
    ]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    traj = None
    if simulated:
        from ..motion.servo import simulate

        traj = simulate(perf, rate=100.0)
    for ax, (group, js) in zip(axes[:, 0], groups.items(), strict=True):
        for t in onsets:
            ax.axvline(t, color="0.85", lw=0.6, zorder=0)
        for k, j in enumerate(js):
            ts, vs = [0.0], [j.home]
            for c in perf.cues:
                if c.t > end:
                    break
                if j.name in c.targets:
                    ts.append(c.t)
                    vs.append(c.targets[j.name])
            color = colors[k % len(colors)]
            # a servo goes to its target and holds it: draw the commanded targets as steps
            ax.plot(ts, vs, "-", drawstyle="steps-post", lw=1.0, color=color, label=j.name)
            ax.plot(ts[1:], vs[1:], "o", ms=2.5, color=color)
            if traj is not None:
                keep = traj.t <= end
                ax.plot(
                    traj.t[keep],
                    traj.column(j.name)[keep],
                    "-",
                    lw=1.6,
                    alpha=0.55,
                    color=color,
                    label=f"{j.name} (servo model)",
                )
            # the joint's limits as thin dashed lines of its colour: readable where the limits of
            # several joints overlap (shaded bands of each joint did not stay apart)
            for lim in (j.min, j.max):
                ax.axhline(lim, color=color, lw=0.7, ls=(0, (4, 3)), alpha=0.8, zorder=1)
        ax.set_ylabel(f"{group}\n(degrees)")
        from matplotlib.lines import Line2D

        handles, labels = ax.get_legend_handles_labels()
        handles.append(Line2D([], [], color="0.4", lw=0.7, ls=(0, (4, 3))))
        labels.append("joint limits")
        # outside the plot, to its right, so it covers no data
        ax.legend(
            handles,
            labels,
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            fontsize=7,
            frameon=False,
            borderaxespad=0.0,
        )
        ax.grid(axis="y", color="0.9", lw=0.5)
    axes[-1, 0].set_xlabel(
        "time (s)  -  commanded targets; grey lines: the time markers that cued them"
    )
    axes[-1, 0].set_xlim(0, max(end, 1e-3))
    src = Path(perf.source.get("path") or "").name or "performance"
    fig.suptitle(title or f"{src}: {perf.mode} ({perf.preset}) on {robot.name}", fontsize=11)
    fig.tight_layout()
    return fig


def plot_scenario(
    perf: Performance, path: str | os.PathLike, *, joint: str | None = None, dpi: int = 110
) -> Path:
    """The thesis's scenario figures for one joint: the original scenario data against the data
    the music modified, by stroke (Fig. 5.21), and the modified data against the time markers
    (Fig. 5.22). Needs a scenario performance (its cues carry the original poses)."""
    fmt = Path(path).suffix.lstrip(".").lower()
    if fmt not in PLOT_FORMATS:
        raise InputError(
            path, f"plot format {fmt or '(none)'!r} not supported; use {', '.join(PLOT_FORMATS)}"
        )
    cues = [c for c in perf.cues if c.cause.get("kind") == "gesture" and "original" in c.cause]
    if not cues:
        raise InputError(None, "not a scenario performance: its cues carry no original poses")
    moved = [j for j in perf.robot.joint_names if any(j in c.targets for c in cues)]
    if joint is None:
        joint = max(moved, key=lambda j: sum(j in c.targets for c in cues))
    if joint not in moved:
        raise InputError(
            None, f"joint {joint!r} is not moved by this scenario; it moves: {', '.join(moved)}"
        )
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    rows = [(c.t, c.cause["original"][joint], c.targets[joint]) for c in cues if joint in c.targets]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6.5))
    k = list(range(len(rows)))
    a1.plot(k, [r[1] for r in rows], "--o", ms=3, lw=1, color="0.4", label="original scenario")
    a1.plot(k, [r[2] for r in rows], "-o", ms=3, lw=1.2, color="C3", label="modified by the music")
    a1.set_xlabel("data point (stroke)")
    a1.set_ylabel(f"{joint} (degrees)")
    a1.set_title("Original and modified scenario data (thesis Fig. 5.21)", fontsize=10)
    a1.legend(fontsize=8, frameon=False)
    a2.plot(
        [r[0] for r in rows],
        [r[2] for r in rows],
        "-o",
        ms=3,
        lw=1.2,
        color="C3",
        drawstyle="steps-post",
    )
    a2.set_xlabel("time marker (s)")
    a2.set_ylabel(f"{joint} (degrees)")
    a2.set_title(
        "Modified scenario data mapped to the time markers (thesis Fig. 5.22)", fontsize=10
    )
    for ax in (a1, a2):
        ax.grid(color="0.9", lw=0.5)
    fig.tight_layout()
    return _save(fig, path, fmt, dpi)


def _save(fig, path, fmt: str, dpi: int) -> Path:
    """Write a figure atomically and close it."""
    import matplotlib.pyplot as plt

    try:
        return atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, dpi=dpi))
    finally:
        plt.close(fig)
