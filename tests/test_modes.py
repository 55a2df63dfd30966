"""The one mode API: every face (command line, studio, batch) takes every option of a mode, by
the same name, with the same checks."""

from __future__ import annotations

import pytest

from melomotion.errors import InputError
from melomotion.modes import (
    DanceOptions,
    ImproviseOptions,
    ScenarioOptions,
    option_names,
    options_for,
)

CLI_COMMANDS = {"dance": "dance", "scenario": "scenario", "improvise": "improvise"}
# how the command line spells an option where its name differs from the API's
CLI_SPELLING = {"beat_track": "tracks"}  # --tracks melody=N,beat=M


def _cli_params(command: str) -> set[str]:
    import typer

    from melomotion.cli import app

    group = typer.main.get_command(app)
    cmd = group.commands[command]
    return {p.name for p in cmd.params}


@pytest.mark.parametrize("mode", ["dance", "scenario", "improvise"])
def test_every_option_exists_on_the_command_line(mode):
    params = _cli_params(CLI_COMMANDS[mode])
    for name in option_names(mode):
        assert CLI_SPELLING.get(name, name) in params, (mode, name, sorted(params))


def _tones(path):
    """A recording of plucked tones (a rising and falling line, 2 per second, 12 s)."""
    import numpy as np
    import soundfile as sf

    sr = 22050
    y = np.zeros(12 * sr, np.float32)
    t = np.arange(int(0.5 * sr)) / sr
    for i, midi in enumerate([60, 62, 64, 65, 67, 69, 71, 72] * 3):
        f = 440 * 2 ** ((midi - 69) / 12)
        tone = sum(np.sin(2 * np.pi * h * f * t) / h for h in (1, 2, 3)) * np.exp(-5 * t)
        y[i * len(t) : (i + 1) * len(t)] += 0.3 * tone.astype(np.float32)
    sf.write(path, y, sr)


@pytest.mark.slow  # ~30 generations through the studio's job processes: 10 s a mode
@pytest.mark.parametrize("mode", ["dance", "scenario", "improvise"])
def test_every_option_reaches_the_studio(studio_client, mode):
    # each option given to the studio with a non-default value changes what it builds, or is
    # refused by the same check when the value is bad
    base = {
        "robot": "khr1",
        "mode": mode,
        "song": "mozart_k545.mid",
        "scenario": {"sequence": ["box", "head_updown"]},
    }
    values = {
        "tempo": 60.0, "track": 1, "preset": "thesis", "beat_track": 1, "idle": "breathing",
        "factor": 0.3, "blend": "sigmoid", "overlap": 0.1, "spacing": 0.7, "seed": 5,
        "analyzer": "dsp",
    }  # fmt: skip
    bad = {
        "tempo": 0, "track": -1, "preset": "wild", "beat_track": "x", "idle": "dream",
        "factor": "x", "blend": "swirl", "overlap": -1, "spacing": 0, "seed": "abc",
        "analyzer": "wild",
    }  # fmt: skip
    _tones(studio_client.data_dir / "songs" / "tones.wav")
    plain = studio_client.post("/api/performances", json=base)
    assert plain.status_code == 200, plain.text
    for name in option_names(mode):
        # overlap shapes the blend; spacing times a scene without a song
        # the analyzer transcribes a recording (the reference: the default analyzer on it)
        ctx = {
            "overlap": {"blend": "sigmoid"},
            "spacing": {"song": None},
            "analyzer": {"song": "tones.wav"},
        }.get(name, {})
        ref = studio_client.post("/api/performances", json={**base, **ctx}) if ctx else plain
        r = studio_client.post("/api/performances", json={**base, **ctx, name: values[name]})
        assert r.status_code == 200, (name, r.text)
        got, was = r.json(), ref.json()
        assert any(got[key] != was[key] for key in ("cues", "t", "q", "preset")), name
        r = studio_client.post("/api/performances", json={**base, name: bad[name]})
        assert r.status_code == 400 and name in r.json()["error"], (name, r.text)


def test_batch_takes_every_option(tmp_path):
    from importlib import resources
    from pathlib import Path

    from melomotion.batch import run_batch

    songs = tmp_path / "songs"
    songs.mkdir()
    src = Path(str(resources.files("melomotion").joinpath("data", "songs", "mozart_k545.mid")))
    (songs / "k.mid").write_bytes(src.read_bytes())
    fast = run_batch(songs, tmp_path / "a", robot="al5a", mode="dance", options={"tempo": 240})
    slow = run_batch(songs, tmp_path / "b", robot="al5a", mode="dance", options={"tempo": 60})
    assert fast[0].ok and slow[0].ok
    import json

    dur = [
        json.loads(Path(r[0].performance).read_text())["source"]["duration_s"] for r in (fast, slow)
    ]
    assert dur[1] == pytest.approx(4 * dur[0], rel=0.01)  # the tempo reached the batch jobs
    with pytest.raises(InputError, match="dance takes no option"):
        run_batch(songs, tmp_path / "c", robot="al5a", mode="dance", options={"spin": 1})
    with pytest.raises(InputError, match="tempo must be greater than 0"):
        run_batch(songs, tmp_path / "c", robot="al5a", mode="dance", options={"tempo": 0})
    r = run_batch(songs, tmp_path / "d", robot="khr1", mode="improvise", preset="expressive")
    assert r[0].ok  # batch's improvise takes the preset


def test_option_objects_validate_and_name_the_option():
    assert DanceOptions().validate().preset == "expressive"
    for cls, kw, word in [
        (DanceOptions, {"idle": "snore"}, "idle"),
        (DanceOptions, {"tempo": 3000}, "tempo"),
        (ScenarioOptions, {"spacing": 0}, "spacing"),
        (ScenarioOptions, {"blend": "x"}, "blend"),
        (ImproviseOptions, {"seed": 1.5}, "seed"),
    ]:
        with pytest.raises(InputError, match=word) as exc:
            cls(**kw).validate()
        assert "--" not in str(exc.value)  # library errors do not name a face's flags
    assert options_for("improvise", {"seed": 3.0, "preset": None}).seed == 3
