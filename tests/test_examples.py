"""The examples run as written: ``examples/python_api.py`` uses every stage from Python."""

import runpy
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_python_api_example_uses_every_stage(tmp_path, capsys):
    mod = runpy.run_path(str(ROOT / "examples" / "python_api.py"))
    out = mod["main"](tmp_path / "out")
    assert {"k545_al5a.json", "k545_al5a.csv", "k545_al5a.png"} <= set(out["files"])
    assert out["sent"] == out["cues"] > 20  # every cue reached the simulated controller
    assert out["metrics"]["safety.limit_violations"] == 0
    printed = capsys.readouterr().out
    for stage in ("analysis:", "dance:", "simulate:", "play (sim):", "scenario:"):
        assert stage in printed
    assert not list(ROOT.glob("*.png")) and not (ROOT / "k545_al5a.json").exists()
