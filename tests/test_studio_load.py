"""A load test of a real studio server: clients uploading and generating while a show plays on
the sim driver. STOP answers within 100 ms (p99), the show's dispatch p99 stays within 1 ms of
the idle one, the Listen panel's Tap answers while listening, no answer is a 5xx, memory stays
bounded. (benchmarks/studio_load.py runs the same
with 20 clients and prints the table.)"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import studio_load  # noqa: E402

pytestmark = pytest.mark.slow


def test_studio_under_load_stop_answers_and_the_show_keeps_time():
    res = studio_load.run(clients=8, stops=8, show_s=20.0, taps=6)
    idle_show, idle_stops, idle_peak = res["idle"]
    load_show, load_stops, load_peak = res["load"]
    assert all(code < 500 for code in res["statuses"]), res["statuses"]
    assert sum(res["statuses"].values()) > 20  # the clients really did work
    assert studio_load.pct(load_stops, 0.99) <= 0.1, load_stops
    assert idle_show["state"] == load_show["state"] == "done"
    assert load_show["p99_ms"] - idle_show["p99_ms"] <= 1.0, (idle_show, load_show)
    assert load_peak < 1500, load_peak  # MB: the server and its (at most 2) job processes
    # the Listen panel's Tap answers while the robot listens, loaded or not (each tap's time is
    # taken when its request arrives: the answer's time bounds how late)
    assert len(res["taps"]["idle"]) == len(res["taps"]["load"]) == 6
    assert studio_load.pct(res["taps"]["load"], 0.99) <= 0.1, res["taps"]
