"""Every studio endpoint through FastAPI's test client, bad input included."""

import json
from importlib import resources
from pathlib import Path

import pytest
from conftest import STUDIO_TOKEN
from fastapi.testclient import TestClient

from melomotion.studio.app import MAX_UPLOAD, create_app

SONGS = Path(str(resources.files("melomotion").joinpath("data", "songs")))


TOKEN = STUDIO_TOKEN


@pytest.fixture
def client(studio_client):
    return studio_client


def _upload(client, name="mozart_k545.mid", data=None):
    data = data if data is not None else (SONGS / "mozart_k545.mid").read_bytes()
    return client.post(
        "/api/songs",
        params={"name": name},
        content=data,
        headers={"Content-Type": "application/octet-stream"},
    )


def test_library_and_model(client):
    robots = client.get("/api/robots").json()
    assert [r["name"] for r in robots] == ["al5a", "khr1"]
    g = client.get("/api/robots/khr1/gestures").json()
    box = next(x for x in g if x["name"] == "box")
    assert box["category"] == "iconic" and box["strokes"] == 6 and len(box["poses"]) == 6
    model = client.get("/api/robots/khr1/model").json()
    names = json.dumps(model)
    assert "r_shoulder_pitch" in names and "torso" in names
    assert client.get("/api/robots/r2d2/gestures").status_code == 400
    assert client.get("/").status_code == 200 and "melomotion" in client.get("/").text
    assert client.get("/static/app.js").status_code == 200


def test_scenarios_save_load_and_errors(client):
    body = {"robot": "khr1", "sequence": ["home", {"gesture": "box", "repeat": 2, "invert": True}]}
    r = client.put("/api/scenarios/scene1", json=body)
    assert r.status_code == 200
    assert client.get("/api/scenarios").json() == ["scene1"]
    assert client.get("/api/scenarios/scene1").json() == body
    bad = client.put(
        "/api/scenarios/scene2", json={"robot": "khr1", "sequence": ["box", "moonwalk"]}
    )
    assert bad.status_code == 400
    assert bad.json() == {"error": "unknown gesture 'moonwalk' (item 1)"}
    assert not (client.data_dir / "scenarios" / "scene2.yaml").exists()
    for evil in ("..%2F..%2Fetc%2Fpasswd", "..", ".hidden"):
        r = client.put(f"/api/scenarios/{evil}", json=body)
        assert r.status_code in (400, 404), evil
    assert client.get("/api/scenarios/nothere").status_code == 404
    assert client.put("/api/scenarios/x", content=b"not json").status_code == 415  # no type
    bad = client.put(
        "/api/scenarios/x", content=b"not json", headers={"Content-Type": "application/json"}
    )
    assert bad.status_code == 400 and "not valid JSON" in bad.json()["error"]


def test_song_upload_analysis_audio_and_bad_uploads(client):
    r = _upload(client)
    assert r.status_code == 200
    d = r.json()
    assert d["name"] == "mozart_k545.mid" and d["beats"] and d["phrases"] and d["notes"]
    # the uploaded song first, then the bundled ones (a fresh studio offers songs at once)
    assert client.get("/api/songs").json() == ["mozart_k545.mid", "beethoven_5.mid"]
    info = client.get("/api/songs/mozart_k545.mid/analysis").json()
    assert info["tempo"] == pytest.approx(132, rel=0.01)
    # the song panel's track list: the same facts as `melomotion tracks`
    rows = info["tracks"]["tracks"]
    assert len(rows) >= 1 and sum(r["melody"] for r in rows) == 1
    assert info["tracks"]["melody"]["track"] == info["track"]["index"]
    assert all(r["notes"] > 0 and r["lowest"] <= r["highest"] for r in rows)
    a = client.get("/api/songs/mozart_k545.mid/audio")
    assert a.status_code == 200 and a.content[:4] == b"RIFF"
    big = _upload(client, "big.mid", b"MThd" + bytes(MAX_UPLOAD + 10))
    assert big.status_code == 413 and "too large" in big.json()["error"]
    junk = _upload(client, "junk.mid", b"this is not music at all")
    assert junk.status_code == 400 and "not a MIDI file" in junk.json()["error"]
    assert str(client.data_dir) not in junk.json()["error"]  # no server paths in answers
    evil = _upload(client, "../../etc/passwd", b"MThd")
    assert evil.status_code == 400 and "bad file name" in evil.json()["error"]
    exe = _upload(client, "song.exe", b"MZ")
    assert exe.status_code == 400
    assert sorted(p.name for p in (client.data_dir / "songs").iterdir()) == ["mozart_k545.mid"]
    assert list((client.data_dir / "cache").glob("upload-*")) == []
    assert client.get("/api/songs/missing.mid/analysis").status_code == 404


@pytest.mark.slow
def test_generate_download_and_perform(client):
    _upload(client)
    for mode in ("dance", "improvise", "scenario"):
        r = client.post(
            "/api/performances",
            json={
                "robot": "khr1",
                "mode": mode,
                "song": "mozart_k545.mid",
                "preset": "expressive",
                "scenario": {"sequence": ["home", "box", "point_up_right"]},
            },
        )
        assert r.status_code == 200, r.text
        p = r.json()
        assert p["cues"] > 0 and len(p["t"]) == len(p["q"]) and len(p["joints"]) == 20
        assert p["preset"] == "expressive"  # every mode takes the studio's preset
    pid = p["id"]
    perf = client.get(f"/api/performances/{pid}").json()
    assert perf["format"] == "melomotion-performance"
    csv = client.get(f"/api/performances/{pid}/csv")
    assert csv.status_code == 200 and csv.text.startswith("t,head_tilt")
    mp4 = client.get(f"/api/performances/{pid}/mp4?renderer=2d")
    assert mp4.status_code == 200 and mp4.content[4:8] == b"ftyp"
    assert client.get("/api/performances/zzz").status_code == 400
    assert client.get("/api/performances/0123456789ab").status_code == 404
    assert (
        client.post("/api/performances", json={"robot": "khr1", "mode": "fly"}).status_code == 400
    )
    bad = client.post(
        "/api/performances",
        json={"robot": "khr1", "mode": "dance", "song": "mozart_k545.mid", "analyzer": "x"},
    )
    assert bad.status_code == 400 and "analyzer must be one of neural, dsp" in bad.text
    ok = client.post(
        "/api/performances",
        json={"robot": "al5a", "mode": "dance", "song": "mozart_k545.mid", "analyzer": "dsp"},
    )
    assert ok.status_code == 200, ok.text  # a MIDI song ignores the analyzer
    short = client.post(
        "/api/performances",
        json={"robot": "al5a", "mode": "scenario", "scenario": {"sequence": ["home", "box"]}},
    ).json()
    r = client.post(f"/api/performances/{short['id']}/play", json={"driver": "sim"})
    assert r.status_code == 200 and r.json()["state"] == "playing"
    assert (
        client.post(f"/api/performances/{short['id']}/play", json={"driver": "sim"}).status_code
        == 400
    )
    import time

    stopped = client.post("/api/show/stop").json()
    assert stopped["state"] in ("stopping", "stopped", "done")  # STOP answers at once
    deadline = time.monotonic() + 5
    while client.get("/api/show").json()["state"] == "playing" and time.monotonic() < deadline:
        time.sleep(0.02)
    assert client.get("/api/show").json()["state"] in ("stopped", "done")
    assert (
        client.post(f"/api/performances/{short['id']}/play", json={"driver": "rcb1"}).status_code
        == 400
    )


def test_token_required_everywhere_on_loopback_too(tmp_path):
    app = create_app(tmp_path / "d", token="s3cret")
    with TestClient(app) as c:
        assert c.get("/api/robots").status_code == 401
        assert c.get("/api/robots", headers={"X-Studio-Token": "s3cret"}).status_code == 200
        assert c.get("/api/robots?token=s3cret").status_code == 401  # not in URLs of the API
        assert c.get("/api/robots", headers={"X-Studio-Token": "wrong"}).status_code == 401
        # the page is public; opening the printed URL sets the token as a strict cookie
        r = c.get("/?token=s3cret")
        assert r.status_code == 200
        cookie = r.headers["set-cookie"].lower()
        assert "samesite=strict" in cookie and "httponly" in cookie
        assert c.get("/api/robots").status_code == 200  # the cookie now carries it
        assert c.get("/?token=bad").status_code == 401


def test_the_listen_panel_is_told_the_sound_card_inputs(tmp_path, fake_sound_input, monkeypatch):
    """``GET /api/inputs`` (token required, as every request): the inputs with an input channel
    (``melomotion inputs``); with no PortAudio to ask, none, and why."""
    import sys

    app = create_app(tmp_path / "d", token=TOKEN)
    with TestClient(app) as c:
        assert c.get("/api/inputs").status_code == 401
        r = c.get("/api/inputs", headers={"X-Studio-Token": TOKEN}).json()
        assert [d["name"] for d in r["audio"]] == ["Fake In"] and r["audio"][0]["channels"] == 2
        assert r["audio"][0]["default"] and r["said"] == ""
        monkeypatch.setitem(sys.modules, "sounddevice", None)
        r = c.get("/api/inputs", headers={"X-Studio-Token": TOKEN}).json()
        assert r["audio"] == [] and "libportaudio2" in r["said"]


def test_the_listen_panel_says_a_quiet_input_and_hears_it_at_one_level(tmp_path, fake_sound_input):
    """The Listen panel's status carries the input's level (the log's ``level``, each second):
    its last second's loudest frame, the loudest so far and, with ``auto_gain`` (``listen
    --auto-gain``), the gain the input is heard with. K. 545 with its loudest frame at -46 dBFS
    (a sound card's gain far too low): said quiet after 3 s, heard some 16 dB up, danced to.
    ``auto_gain`` that is not true or false is refused before anything moves."""
    import time

    import numpy as np

    import melomotion
    from melomotion.music.synth import song_audio

    y, sr, _how = song_audio(Path(melomotion.__file__).parent / "data/songs/mozart_k545.mid")
    y = np.asarray(y, np.float32).reshape(len(y), -1)[: 16 * sr, 0]
    if sr != 44100:
        import soxr

        y = soxr.resample(y, sr, 44100).astype(np.float32)
    hops = y[: len(y) // 441 * 441].reshape(-1, 441).astype(np.float64)
    y *= 10 ** (-46 / 20) / np.sqrt((hops**2).mean(1)).max()
    fake_sound_input["audio"] = np.stack([y, y], axis=1)
    body = {"robot": "al5a", "driver": "sim", "input": "device", "device": "Fake In"}
    app = create_app(tmp_path / "d", token=TOKEN)
    with TestClient(app, headers={"X-Studio-Token": TOKEN}) as c:
        for bad in ("yes", 1, None):
            r = c.post("/api/listen", json={**body, "auto_gain": bad})
            assert r.status_code == 400 and "auto_gain is true or false" in r.json()["error"]
        assert c.get("/api/listen").json()["state"] == "idle"
        r = c.post("/api/listen", json={**body, "auto_gain": True})
        assert r.status_code == 200 and r.json()["auto_gain"] is True
        fake_sound_input["done"].wait(30)  # 16 s of input at 4x real time
        time.sleep(0.5)
        st = c.post("/api/listen/stop").json()
    assert st["quiet"] is True and -47.0 < st["loudest_db"] < -45.0
    assert st["level"]["peak_db"] <= st["loudest_db"]
    level, gain = st["level"]["level_db"], st["level"]["gain_db"]
    assert -50.0 < level < -45.0 and gain > 10.0
    from melomotion.live.listen import LEVEL_REF_DB

    assert level + gain == pytest.approx(LEVEL_REF_DB, abs=1.0)  # heard at the one level
    assert st["moves"] >= 10


def test_saving_is_atomic_when_the_server_dies_mid_save(tmp_path):
    import os
    import subprocess
    import sys
    import time

    data = tmp_path / "d"
    app = create_app(data, token=TOKEN)
    with TestClient(app, headers={"X-Studio-Token": TOKEN}) as c:
        assert (
            c.put("/api/scenarios/keep", json={"robot": "khr1", "sequence": ["box"]}).status_code
            == 200
        )
    original = (data / "scenarios" / "keep.yaml").read_text()
    # a studio job that hangs inside the write, after the temporary file is started
    code = f"""
import time, melomotion._io as io
real = io.atomic_write
def slow(path, write):
    def w(tmp):
        tmp.write_text("robot: khr1\\nsequence: [box")  # half a file
        time.sleep(30)
        write(tmp)
    return real(path, w)
import melomotion.studio.work as work
work.atomic_write_text = lambda p, text: slow(p, lambda t: t.write_text(text))
work.save_scenario({str(data)!r}, "keep", {{"robot": "khr1", "sequence": ["home", "box"]}})
"""
    proc = subprocess.Popen([sys.executable, "-c", code])
    deadline = time.time() + 20
    while time.time() < deadline and not list((data / "scenarios").glob(".keep.yaml.*")):
        time.sleep(0.1)
    assert list((data / "scenarios").glob(".keep.yaml.*")), "the save never started"
    os.kill(proc.pid, 9)
    proc.wait()
    assert (data / "scenarios" / "keep.yaml").read_text() == original


def test_edit_regenerate_waveform_options_and_bad_edits(client):
    opts = client.get("/api/options").json()
    assert opts["improvise"]["seed"] == 0 and opts["dance"]["idle"] == "none"
    assert opts["scenario"]["factor"] == 0.1 and opts["scenario"]["blend"] == "none"
    summary = client.get("/api/songs/mozart_k545.mid/analysis").json()
    assert summary["downbeats"][:2] == [0.0, pytest.approx(4 * 60 / 132, abs=0.01)]
    assert len(summary["melody"]) == summary["tracks"]["tracks"][0]["notes"]
    wave = client.get("/api/songs/mozart_k545.mid/waveform", params={"buckets": 500}).json()
    assert len(wave["min"]) == len(wave["max"]) == 500
    assert max(wave["max"]) == pytest.approx(1.0, abs=1e-3) or min(wave["min"]) == -1.0
    # the synthesised song, with its last notes' release
    assert summary["duration_s"] <= wave["duration_s"] <= summary["duration_s"] + 3
    bad = client.get("/api/songs/mozart_k545.mid/waveform", params={"buckets": 5})
    assert bad.status_code == 400 and "buckets" in bad.json()["error"]

    gen = client.post(
        "/api/performances", json={"robot": "khr1", "mode": "dance", "song": "mozart_k545.mid"}
    ).json()
    pid, cues = gen["id"], gen["cue_list"]
    assert len(cues) == gen["cues"] and gen["edited"] is False
    k = next(i for i, c in enumerate(cues) if "head_pan" in c["targets"])
    cues[k]["targets"]["head_pan"] = 33.0
    cues[k]["cause"] = {"kind": "edited", "action": "moved", "was": cues[k]["cause"]}
    r = client.put(f"/api/performances/{pid}", json={"cues": cues, "locks": [[0.5, 4.0]]})
    assert r.status_code == 200, r.text
    assert r.json()["edited"] is True and r.json()["locks"] == [[0.5, 4.0]]
    saved = client.get(f"/api/performances/{pid}").json()
    assert saved["cues"][k]["targets"]["head_pan"] == 33.0 and len(saved["cues"]) == len(cues)
    assert client.get(f"/api/performances/{pid}/preview").json()["cue_list"] == saved["cues"]

    # a target outside its limits, a cue out of order, an unknown joint, bad locks: 400, unsaved
    for bad_cues, locks, needle in (
        ([{**cues[k], "targets": {"head_pan": 500.0}}], None, "outside its limits"),
        ([cues[1], cues[0]], None, "comes before"),
        ([{**cues[0], "targets": {"tail": 1.0}}], None, "no joint 'tail'"),
        (cues, [[3.0, 1.0]], "lock 0"),
        (cues, "everything", "locks must be"),
    ):
        r = client.put(f"/api/performances/{pid}", json={"cues": bad_cues, "locks": locks})
        assert r.status_code == 400 and needle in r.json()["error"], r.text
    assert client.get(f"/api/performances/{pid}").json() == saved
    assert client.put("/api/performances/0123456789ab", json={"cues": []}).status_code == 404

    # regenerate with the thesis preset: the locked cues stay exactly as they were
    locked = [c for c in saved["cues"] if 0.5 <= c["t"] <= 4.0]
    r = client.post(
        f"/api/performances/{pid}/regenerate",
        json={
            "robot": "khr1",
            "mode": "dance",
            "song": "mozart_k545.mid",
            "preset": "thesis",
            "cues": saved["cues"],
            "locks": [[0.5, 4.0]],
        },
    )
    assert r.status_code == 200, r.text
    again = client.get(f"/api/performances/{pid}").json()
    assert again["preset"] == "thesis"
    assert [c for c in again["cues"] if 0.5 <= c["t"] <= 4.0] == locked
    assert [c for c in again["cues"] if c["t"] > 4.0] != [c for c in saved["cues"] if c["t"] > 4.0]
    assert sorted(p.name for p in (client.data_dir / "performances").iterdir()) == [f"{pid}.json"]


def test_live_drive_gate_and_stop(client):
    assert client.get("/api/drive").json() == {"state": "idle"}
    assert client.post("/api/drive/pose", json={"pose": {"head_pan": 1}}).status_code == 409
    r = client.post("/api/drive", json={"robot": "khr1", "driver": "sim"})
    assert r.status_code == 200 and r.json()["state"] == "driving"
    r = client.post("/api/drive/pose", json={"pose": {"head_pan": 500.0}})  # past the limit
    assert r.status_code == 200 and r.json()["clamped"] == 1
    import time

    time.sleep(0.4)
    assert client.get("/api/drive").json()["pose"]["head_pan"] == pytest.approx(80.0)  # the max
    for bad, needle in (
        ({"pose": {"tail": 1}}, "no joint 'tail'"),
        ({"pose": {"head_pan": "up"}}, "not a finite number"),
        ({"pose": []}, "pose must be"),
    ):
        r = client.post("/api/drive/pose", json=bad)
        assert r.status_code == 400 and needle in r.json()["error"]
    # no show while driving live; a serial driver needs a device
    gen = client.post(
        "/api/performances", json={"robot": "khr1", "mode": "dance", "song": "mozart_k545.mid"}
    ).json()
    r = client.post(f"/api/performances/{gen['id']}/play", json={"driver": "sim"})
    assert r.status_code == 400 and "live drive is on" in r.json()["error"]
    r = client.post("/api/drive", json={"robot": "khr1", "driver": "ssc32", "port": "loop://"})
    assert r.status_code == 400 and "serial device" in r.json()["error"]
    # STOP ends live drive: the robot goes home, the session closes
    client.post("/api/drive", json={"robot": "khr1", "driver": "sim"})
    client.post("/api/drive/pose", json={"pose": {"head_pan": 20.0}})
    client.post("/api/show/stop")
    for _ in range(50):
        st = client.get("/api/drive").json()
        if st["state"] == "closed":
            break
        time.sleep(0.02)
    assert st["state"] == "closed"
    time.sleep(0.4)
    assert client.get("/api/drive").json()["pose"]["head_pan"] == pytest.approx(0.0, abs=0.5)
    assert client.post("/api/drive/pose", json={"pose": {"head_pan": 1}}).status_code == 409
