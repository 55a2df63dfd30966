import csv
import io
from importlib import resources
from pathlib import Path

import pytest
from conftest import THESIS_MED

from melomotion.analysis import analyze
from melomotion.choreography import Cue, Performance, dance
from melomotion.errors import InputError
from melomotion.music import read_song
from melomotion.render import export_rows, plot_performance, write_export
from melomotion.robots import load_robot


@pytest.fixture
def perf():
    return dance(analyze(read_song(THESIS_MED)), load_robot("al5a"))


def test_export_asc16_reproduces_thesis_counts(perf):
    header, rows = export_rows(perf, "asc16")
    assert header == ["t", "base", "shoulder", "elbow", "head"]
    assert rows[0][1:] == pytest.approx([2660, 1202.4242, 1202.4242, 2660], abs=1e-4)
    assert len(rows) == len(perf.cues)


def test_export_holds_joints_a_cue_does_not_move():
    bot = load_robot("al5a")
    p = Performance(bot, "dance", "thesis", (Cue(0.5, {"base": 10.0}), Cue(1.0, {"head": -5.0})))
    header, rows = export_rows(p)
    assert rows == [[0.5, 10.0, 0.0, 0.0, 0.0], [1.0, 10.0, 0.0, 0.0, -5.0]]
    text = write_export(p, None, fmt="csv", units="ssc32")
    table = list(csv.reader(io.StringIO(text)))
    assert table[1] == ["0.5", f"{1500 + 10 * 2000 / 180:.6f}", "1500", "1500", "1500"]


def test_export_unknown_units(perf):
    with pytest.raises(
        InputError,
        match=r"no rcb1 calibration for 4 of its 4 joints \(base, shoulder, elbow, head\); "
        "units that cover every joint: degrees, asc16, ssc32",
    ):
        export_rows(perf, "rcb1")


def test_plot_writes_a_picture(perf, tmp_path):
    out = plot_performance(perf, tmp_path / "p.png")
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    svg = plot_performance(perf, tmp_path / "p.svg", t_max=3.0).read_text()
    assert "<svg" in svg and "base" in svg
    with pytest.raises(InputError, match="plot format 'txt' not supported"):
        plot_performance(perf, tmp_path / "p.txt")


def test_plot_legends_name_the_limits_and_cover_no_data():
    """Each panel's legend lists every joint and the joint limits, and sits outside its axes (it
    covered the KHR-1's data at upper right); the limits are lines, not overlapping bands."""
    import matplotlib.pyplot as plt

    from melomotion.analysis import analyze
    from melomotion.choreography import dance
    from melomotion.music import read_song
    from melomotion.render.plot import performance_figure
    from melomotion.robots import load_robot

    song = Path(str(resources.files("melomotion").joinpath("data", "songs", "beethoven_5.mid")))
    perf = dance(analyze(read_song(song)), load_robot("khr1"))
    fig = performance_figure(perf, simulated=True)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        legend = ax.get_legend()
        labels = [t.get_text() for t in legend.get_texts()]
        assert "joint limits" in labels and any("(servo model)" in lb for lb in labels)
        box, area = legend.get_window_extent(renderer), ax.get_window_extent(renderer)
        assert box.x0 >= area.x1  # entirely to the right of the data
        assert not ax.patches  # no shaded limit bands
    plt.close(fig)


@pytest.mark.parametrize("robot_name", ["al5a", "khr1"])
def test_the_2d_drawing_is_the_robot_from_its_geometry(robot_name):
    """The 2D renderer draws the robot's links from its geometry: the elbow (the KHR-1's, from the
    arm model the collision test uses; the AL5A's, from its link lengths) is drawn where the pose
    puts it, in the arm's colour, and moves when the pose changes."""
    import math

    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    import numpy as np

    from melomotion.gestures.collision import arm_points
    from melomotion.render.video import draw_pose

    robot = load_robot(robot_name)
    poses = (
        [{}, {"shoulder": -40.0, "elbow": -50.0}]
        if robot_name == "al5a"
        else [{}, {"l_shoulder_pitch": 150.0, "l_elbow": 60.0}]
    )

    def hand(pose):  # the elbow: the arm's colour is drawn there in every pose
        full = {**robot.home, **pose}
        if robot_name == "khr1":
            _s, e, _h = arm_points(robot.geometry["arms"]["left"], full)
            return e[0], e[2]
        links = robot.geometry["links_mm"]
        a1 = math.radians(full["shoulder"])
        up = links["upper_arm"]
        return -up * math.sin(a1), links["base_height"] + up * math.cos(a1)

    spots = []
    for pose in poses:
        fig = plt.figure(figsize=(4, 3), dpi=100)
        ax = fig.add_axes([0, 0, 1, 1])
        ax.set_axis_off()
        draw_pose(ax, robot, pose)
        fig.canvas.draw()
        img = np.asarray(fig.canvas.buffer_rgba())[:, :, :3].astype(int)
        px, py = ax.transData.transform(hand(pose))
        row, col = int(round(img.shape[0] - py)), int(round(px))
        patch = img[max(row - 3, 0) : row + 4, max(col - 3, 0) : col + 4].reshape(-1, 3)
        red = (patch[:, 0] > 150) & (patch[:, 1] < 100) & (patch[:, 2] < 100)
        assert red.any(), (robot_name, pose)
        spots.append((row, col))
        plt.close(fig)
    assert abs(spots[0][0] - spots[1][0]) + abs(spots[0][1] - spots[1][1]) > 20
