"""The bundled songs and the demo."""

import importlib.util
import json
from importlib import resources
from pathlib import Path

from melomotion.analysis import analyze
from melomotion.music import read_song

ROOT = Path(__file__).resolve().parent.parent
SONGS = Path(str(resources.files("melomotion").joinpath("data", "songs")))


def _load_composer():
    spec = importlib.util.spec_from_file_location(
        "compose_songs", ROOT / "examples" / "compose_songs.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_committed_songs_match_their_score(tmp_path):
    mod = _load_composer()
    mod.main(tmp_path)
    for name in mod.SONGS:
        fresh, shipped = read_song(tmp_path / name), read_song(SONGS / name)
        assert [t.notes for t in fresh.tracks] == [t.notes for t in shipped.tracks]
        assert fresh.tempo_map == shipped.tempo_map


def test_bundled_songs_are_what_they_say():
    k545 = read_song(SONGS / "mozart_k545.mid")
    a = analyze(k545)
    assert a.track.name == "Right hand" and a.key.name == "C major"
    assert [n.pitch for n in a.track.notes[:4]] == [72, 76, 79, 71]  # C5 E5 G5 B4
    b5 = read_song(SONGS / "beethoven_5.mid")
    first = [n.pitch for n in b5.tracks[0].notes[:8]]
    assert first == [67, 67, 67, 63, 65, 65, 65, 62]  # G G G Eb, F F F D
    assert len(b5.tempo_map.changes) == 5  # the fermatas


def test_demo_writes_performance_and_plot(cli, tmp_path):
    code, out, err = cli("demo", "--out-dir", tmp_path / "demo")
    assert code == 0, err
    perf = tmp_path / "demo" / "performance.json"
    png = tmp_path / "demo" / "performance.png"
    assert str(perf) in out and str(png) in out
    assert json.loads(perf.read_text())["robot"] == "al5a"
    assert png.read_bytes()[:4] == b"\x89PNG"
