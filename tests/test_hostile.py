"""The hostile-file set: files that ask for huge work are refused, or performed, within 2 s and
500 MB each (measured in a fresh process: time of the work, peak resident memory)."""

from __future__ import annotations

import hostile as _fuzz  # fuzz/hostile.py (pytest's pythonpath)
import pytest

TIME_S, MEMORY_MB = 2.0, 500.0
SONGS = _fuzz.hostile_songs()
SCENARIOS = _fuzz.hostile_scenarios()


@pytest.mark.parametrize("name", sorted(SONGS))
def test_hostile_songs(name, tmp_path):
    suffix, blob = SONGS[name]
    path = tmp_path / f"{name}{suffix}"
    path.write_bytes(blob)
    outcome, secs, rss = _fuzz.run_hostile("song", path)
    assert not outcome.startswith("crashed"), outcome
    assert secs < TIME_S and rss < MEMORY_MB, (name, outcome, secs, rss)
    if name.startswith(("tiny", "huge", "slowest", "fastest", "two_million", "muse_huge")):
        assert outcome.startswith("refused"), (name, outcome)
        assert "\n" not in outcome


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_hostile_scenarios(name, tmp_path):
    path = tmp_path / f"{name}.yaml"
    path.write_bytes(SCENARIOS[name])
    outcome, secs, rss = _fuzz.run_hostile("scenario", path)
    assert outcome.startswith("refused"), outcome
    assert secs < TIME_S and rss < MEMORY_MB, (name, outcome, secs, rss)
