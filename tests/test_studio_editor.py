"""The studio's editor in a real browser (Playwright, Debian's Chromium, headless): seek, drag a
keyframe, undo/redo, lock and regenerate, live drive on the sim driver, save and reload; and a
keyframe drag on a 10-minute song. How fast the page answers is benchmarks/editor_response.py's
to measure (a wall-clock limit here would fail on a loaded machine, not on a slow studio)."""

import json
import re
import sys
from pathlib import Path

import pytest
from test_studio_browser import SONGS, browser, server  # noqa: F401 - the shared fixtures

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from _browser import (  # noqa: E402 - the page scripts editor_response.py times
    DRAG,
    KEY_XY,
    PICK,
    SLIDER_MOVES,
    generate,
    load_song,
    open_page,
    ten_minute_song,
)

pytestmark = pytest.mark.browser

T_XY = """([t, y]) => {
  const e = window.melomotionEditor, r = e.cv.getBoundingClientRect();
  return [r.left + e.x(t) * (r.width / e.cv.width), r.top + y * (r.height / e.cv.height)];
}"""


def _saved(page, timeout=30000):
    page.wait_for_function(
        "(() => { const d = document.getElementById('editor').dataset;"
        " return d.edits && d.saved === d.edits; })()",
        timeout=timeout,
    )


def _download(page, base, pid):
    r = page.request.get(f"{base}/api/performances/{pid}")
    assert r.ok, r.text()
    return json.loads(r.text())


def test_edit_seek_drag_undo_lock_regenerate_drive_reload(server, browser):  # noqa: F811
    base = server.split("/?")[0]
    page, errors = open_page(browser, server)
    # a fresh studio lists the bundled songs and has one loaded
    options = page.locator("#song option").all_inner_texts()
    assert "mozart_k545.mid" in options and "beethoven_5.mid" in options
    page.select_option("#song", "mozart_k545.mid")
    page.wait_for_function("window.melomotionEditor.analysis && window.melomotionEditor.wave")
    pid = generate(page)
    n_cues = page.evaluate("window.melomotionEditor.cues.length")
    assert n_cues > 10

    # seek: click the music lane at 5 s
    x, y = page.evaluate(T_XY, [5.0, 40])
    page.mouse.click(x, y)
    page.wait_for_function(
        "Math.abs(parseFloat(document.getElementById('editor').dataset.playhead) - 5) < 0.15"
    )

    # drag a keyframe of head_pan upwards: a new value, the same time and cue count
    joint = "head_pan"
    i = page.evaluate(PICK, joint)
    assert i >= 0
    before = page.evaluate("(i) => structuredClone(window.melomotionEditor.cues[i])", i)
    x, y = page.evaluate(KEY_XY, [i, joint])
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x, y - 6, steps=2)
    page.mouse.move(x, y - 14, steps=6)
    page.mouse.up()
    after = page.evaluate("(i) => structuredClone(window.melomotionEditor.cues[i])", i)
    assert after["t"] == before["t"]
    assert after["targets"][joint] > before["targets"][joint] + 1.0
    assert after["cause"]["kind"] == "edited" and after["cause"]["was"] == before["cause"]
    _saved(page)
    doc = _download(page, base, pid)
    assert len(doc["cues"]) == n_cues
    assert doc["cues"][i]["targets"][joint] == pytest.approx(after["targets"][joint], abs=1e-3)
    assert doc["cues"][i]["cause"]["kind"] == "edited"
    assert doc["parameters"]["edited"] is True

    # undo and redo (buttons and keys)
    page.click("#undo")
    v = page.evaluate("(i) => window.melomotionEditor.cues[i].targets['head_pan']", i)
    assert v == pytest.approx(before["targets"][joint])
    page.keyboard.press("Control+Shift+Z")
    v = page.evaluate("(i) => window.melomotionEditor.cues[i].targets['head_pan']", i)
    assert v == pytest.approx(after["targets"][joint])
    _saved(page)

    # lock 3 s either side of the edit (drag on the music lane), regenerate with the thesis preset
    lo, hi = max(0.2, after["t"] - 3), after["t"] + 3
    x0, y0 = page.evaluate(T_XY, [lo, 50])
    x1, _ = page.evaluate(T_XY, [hi, 50])
    page.mouse.move(x0, y0)
    page.mouse.down()
    page.mouse.move(x1, y0, steps=8)
    page.mouse.up()
    page.click("#lock")
    locks = page.evaluate("window.melomotionEditor.locks")
    assert len(locks) == 1 and locks[0][0] == pytest.approx(lo, abs=0.1)
    _saved(page)
    locked_before = [
        c for c in _download(page, base, pid)["cues"] if locks[0][0] <= c["t"] <= locks[0][1]
    ]
    outside_before = [
        c for c in _download(page, base, pid)["cues"] if not locks[0][0] <= c["t"] <= locks[0][1]
    ]
    assert locked_before and any(c["cause"].get("kind") == "edited" for c in locked_before)
    page.select_option("#preset", "thesis")
    page.click("#regenerate")
    page.wait_for_function(
        "document.getElementById('edit-status').textContent.startsWith('regenerated')",
        timeout=60000,
    )
    doc = _download(page, base, pid)
    locked_after = [c for c in doc["cues"] if locks[0][0] <= c["t"] <= locks[0][1]]
    outside_after = [c for c in doc["cues"] if not locks[0][0] <= c["t"] <= locks[0][1]]
    assert locked_after == locked_before  # the locked cues, edit included, unchanged
    assert outside_after != outside_before  # the rest is the thesis preset's now
    assert doc["preset"] == "thesis"

    # live drive on the sim driver: the reported pose follows each slider move, none sticks
    # (how soon it follows is measured by benchmarks/editor_response.py, target 100 ms median)
    page.select_option("#driver", "sim")
    page.click("#drive-connect")
    page.wait_for_selector("#drive-status[data-state='driving']")
    times = page.evaluate(SLIDER_MOVES, [[-4, 0, 4], 3000])
    print(f"live drive: the sim pose followed in {times} ms")
    assert all(ms is not None for ms in times), times
    assert json.loads(page.get_attribute("#pose", "data-pose"))["head_pan"] == pytest.approx(4)
    st = json.loads(page.request.get(f"{base}/api/drive").text())
    assert st["state"] == "driving" and st["pose"]["head_pan"] == pytest.approx(4, abs=0.5)
    page.click("#stop")  # STOP ends live drive: home, closed
    page.wait_for_function("document.getElementById('drive-status').dataset.state !== 'driving'")
    st = json.loads(page.request.get(f"{base}/api/drive").text())
    assert st["state"] == "closed"

    # save, reload: the edit is there
    edited_t = after["t"]
    page.click("#save")
    _saved(page)
    page.reload()
    page.wait_for_selector("body[data-ready='1']", timeout=60000)
    page.wait_for_function(
        "window.melomotionEditor.perf && window.melomotionEditor.cues.length > 0"
    )
    assert page.evaluate("window.melomotionEditor.perf.id") == pid
    cues = page.evaluate("window.melomotionEditor.cues")
    mine = [c for c in cues if c["t"] == edited_t and joint in c["targets"]]
    assert mine and mine[0]["targets"][joint] == pytest.approx(after["targets"][joint], abs=1e-3)
    assert page.evaluate("window.melomotionEditor.locks") == locks
    assert not errors, errors
    page.close()


def test_drag_stays_responsive_on_a_ten_minute_song(server, browser, tmp_path):  # noqa: F811
    """A drag on a 10-minute song redraws the editor as the pointer moves and lands where it was
    let go (its redraw rate is measured by benchmarks/editor_response.py, target 30 a second)."""
    song = tmp_path / "ten_minutes.mid"
    assert ten_minute_song(song) >= 600
    page, errors = open_page(browser, server)
    load_song(page, song)
    generate(page, timeout=120000)
    assert page.evaluate("window.melomotionEditor.duration()") >= 600
    assert page.evaluate("window.melomotionEditor.cues.length") > 1000
    joint = "head_pan"
    i = page.evaluate(PICK, joint)
    before = page.evaluate("(i) => window.melomotionEditor.cues[i].targets['head_pan']", i)
    x, y = page.evaluate(KEY_XY, [i, joint])
    page.evaluate("window.melomotionEditor.stats.dragDraws = []")
    page.evaluate(DRAG, [x, y, 120])
    draws = page.evaluate("window.melomotionEditor.stats.dragDraws")
    # one redraw a pointer event at most, and at least one every few: the drag is drawn as it
    # moves, not only at its end
    assert 10 <= len(draws) <= 122, len(draws)
    after = page.evaluate("(i) => window.melomotionEditor.cues[i].targets['head_pan']", i)
    assert after > before + 1.0  # dragged up by 18 px, the keyframe's value rose
    assert not errors, errors
    page.close()


def test_box_select_add_delete_interpolate_loop_and_deep_undo(server, browser, tmp_path):  # noqa: F811
    import subprocess
    import sys

    base = server.split("/?")[0]
    page, errors = open_page(browser, server)
    page.select_option("#song", "mozart_k545.mid")
    page.wait_for_function("window.melomotionEditor.analysis")
    pid = generate(page)
    page.evaluate("document.getElementById('editor').scrollIntoView({block: 'start'})")
    ed = "window.melomotionEditor"
    n0 = page.evaluate(f"{ed}.cues.length")

    # box-select two neighbouring head_pan keyframes, drag one: both move by the same amount
    keys = page.evaluate(
        f"""(() => {{ const e = {ed}; const out = [];
          e.cues.forEach((c, i) => {{ if ('head_pan' in c.targets && c.t > 2 && c.targets.head_pan < 20
            && c.targets.head_pan > -60) out.push(i); }});
          return out; }})()"""
    )
    a, b = keys[0], next(k for k in keys[1:] if k > keys[0])
    xa, ya = page.evaluate(KEY_XY, [a, "head_pan"])
    xb, yb = page.evaluate(KEY_XY, [b, "head_pan"])
    lane = page.evaluate(
        f"(() => {{ const e = {ed}, l = e.lanes.find((l) => l.joint.name === 'head_pan');"
        " const r = e.cv.getBoundingClientRect(), s = r.height / e.cv.height;"
        " return [r.top + l.y * s + 2, r.top + (l.y + l.h) * s - 2]; })()"
    )
    page.keyboard.down("Shift")
    page.mouse.move(min(xa, xb) - 4, lane[0])
    page.mouse.down()
    page.mouse.move(max(xa, xb) + 4, lane[1], steps=5)
    page.mouse.up()
    page.keyboard.up("Shift")
    sel = page.evaluate(f"[...{ed}.selected]")
    assert f"{a}:head_pan" in sel and f"{b}:head_pan" in sel
    va0, vb0 = (page.evaluate(f"(i) => {ed}.cues[i].targets.head_pan", k) for k in (a, b))
    page.mouse.move(xa, ya)
    page.mouse.down()
    page.mouse.move(xa, ya - 10, steps=5)
    page.mouse.up()
    va1, vb1 = (page.evaluate(f"(i) => {ed}.cues[i].targets.head_pan", k) for k in (a, b))
    assert va1 - va0 > 1 and (vb1 - vb0) == pytest.approx(va1 - va0, abs=0.01)
    assert page.evaluate(f"{ed}.cues.length") == n0

    # double-click an empty lane adds a keyframe there (selected); Delete removes it
    x, _ = page.evaluate(T_XY, [9.37, 0])
    knee = page.evaluate(
        f"(() => {{ const e = {ed}, l = e.lanes.find((l) => l.joint.name === 'l_knee');"
        " const r = e.cv.getBoundingClientRect(), s = r.height / e.cv.height;"
        " return r.top + (l.y + l.h / 2) * s; })()"
    )
    page.mouse.dblclick(x, knee)
    # a new cue, or the l_knee target joins a cue within 4 px that lacks it
    assert page.evaluate(f"{ed}.cues.length") in (n0, n0 + 1)
    added = page.evaluate(f"{ed}.cues.find((c) => 'l_knee' in c.targets)")
    assert added["cause"]["kind"] == "edited" and 0 <= added["targets"]["l_knee"] <= 130
    page.keyboard.press("Delete")
    assert page.evaluate(f"{ed}.cues.length") == n0
    assert page.evaluate(f"{ed}.cues.some((c) => 'l_knee' in c.targets)") is False

    # a sigmoid segment into a keyframe: in-between cues from the previous keyframe, monotone
    page.mouse.click(xb, page.evaluate(KEY_XY, [b, "head_pan"])[1])
    assert page.evaluate(f"[...{ed}.selected]") == [f"{b}:head_pan"]
    page.select_option("#interp", "sigmoid")
    n1 = page.evaluate(f"{ed}.cues.length")
    assert n1 > n0
    seg = page.evaluate(
        f"""(() => {{ const e = {ed};
          const keys = e.cues.filter((c) => 'head_pan' in c.targets && c.cause.kind !== 'interpolated');
          const k = keys.findIndex((c) => c.cause.interpolation && c.cause.interpolation.head_pan === 'sigmoid');
          const p = keys[k - 1], q = keys[k];
          const mid = e.cues.filter((c) => c.cause.kind === 'interpolated' && c.t > p.t && c.t < q.t);
          return [p.targets.head_pan, q.targets.head_pan, mid.map((c) => c.targets.head_pan)]; }})()"""
    )
    v0, v1, mid = seg
    assert len(mid) >= 3
    steps = [y - x for x, y in zip([v0, *mid], [*mid, v1], strict=True)]
    assert all(s * (v1 - v0) >= -1e-6 for s in steps)  # never turns back
    assert abs(steps[0]) < abs(steps[len(steps) // 2])  # eases in: a sigmoid, not a line
    _saved(page)
    doc = _download(page, base, pid)
    assert len(doc["cues"]) == n1
    assert any(c["cause"].get("kind") == "interpolated" for c in doc["cues"])
    perf = tmp_path / "edited.json"
    perf.write_text(json.dumps(doc))
    out = subprocess.run(
        [sys.executable, "-m", "melomotion", "simulate", str(perf), "--report"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    page.select_option("#interp", "step")
    assert page.evaluate(f"{ed}.cues.length") == n0

    # 120 edits, then 120 undos: back to where they started (the undo stack keeps 200)
    start = page.evaluate(f"JSON.stringify({ed}.cues)")
    page.evaluate(
        f"""(() => {{ const e = {ed};
          for (let k = 0; k < 120; k++) {{ e.remember(); e.cues[{a}].targets.head_pan -= 0.1; }}
          e.hooks.changed('test'); }})()"""
    )
    assert page.evaluate(f"{ed}.cues[{a}].targets.head_pan") == pytest.approx(va1 - 12, abs=1e-6)
    for _ in range(3):
        page.click("#undo")
    page.evaluate(f"(() => {{ for (let k = 0; k < 117; k++) {ed}.undo(); }})()")
    assert page.evaluate(f"JSON.stringify({ed}.cues)") == start

    # loop a region at half speed: the play head wraps inside it
    x0, y0 = page.evaluate(T_XY, [2.0, 50])
    x1, _ = page.evaluate(T_XY, [3.0, 50])
    page.mouse.move(x0, y0)
    page.mouse.down()
    page.mouse.move(x1, y0, steps=6)
    page.mouse.up()
    region = page.evaluate(f"{ed}.region")
    page.check("#loop")
    page.select_option("#rate", "0.5")
    page.check("#mute")
    page.evaluate("document.getElementById('editor').scrollIntoView({block: 'start'})")
    page.mouse.click(*page.evaluate(T_XY, [region[0] + 0.05, 40]))
    assert page.evaluate(f"{ed}.region") == region  # a click inside the region keeps it
    page.click("#play")
    heads = page.evaluate(
        """async () => { const out = [];
          for (let k = 0; k < 60; k++) { out.push([performance.now(),
            parseFloat(document.getElementById('editor').dataset.playhead)]);
            await new Promise((r) => setTimeout(r, 50)); }
          return out; }"""
    )
    page.click("#pause")
    ts = [h for _, h in heads]
    assert min(ts) >= region[0] - 0.05 and max(ts) <= region[1] + 0.1
    assert any(b < a for a, b in zip(ts, ts[1:], strict=False))  # it wrapped
    assert page.evaluate("document.getElementById('audio').playbackRate") == 0.5
    run = [
        (t1 - t0) / 1000 for (t0, h0), (t1, h1) in zip(heads, heads[1:], strict=False) if h1 > h0
    ]
    gained = [h1 - h0 for (_, h0), (_, h1) in zip(heads, heads[1:], strict=False) if h1 > h0]
    assert sum(gained) / sum(run) == pytest.approx(0.5, abs=0.15)

    # record slider moves into keyframes while the song plays
    page.uncheck("#loop")
    page.select_option("#rate", "1")
    page.check("#drive-record")
    n2 = page.evaluate(f"{ed}.cues.length")
    page.click("#play")
    # the song under way first: on a loaded machine the audio element takes a while to start,
    # and the page's clock follows it, so the first two moves could fall in one keyframe's window
    page.wait_for_function("document.getElementById('audio').currentTime > 0.05")
    played = page.evaluate(
        """async () => { const el = document.querySelector('#sliders input[data-joint="l_knee"]');
          const times = [];
          for (const v of [10, 25, 40, 55, 70]) {
            // the song's position as the slider moves (the drawn play head can lag it by a
            // frame or more on a loaded machine; the keyframe belongs where the song is)
            times.push(document.getElementById('audio').currentTime);
            el.value = v; el.dispatchEvent(new Event('input'));
            await new Promise((r) => setTimeout(r, 150)); }
          return times; }"""
    )
    page.click("#pause")
    rec = page.evaluate(f"{ed}.cues.filter((c) => 'l_knee' in c.targets)")
    assert [c["targets"]["l_knee"] for c in rec] == [10, 25, 40, 55, 70]
    assert all(c["cause"]["action"] == "recorded" for c in rec)
    # each keyframe where the song was, or on a keyframe already within 60 ms of it (setKey's
    # window: a move recorded into it, not a second keyframe beside it)
    assert [c["t"] for c in rec] == pytest.approx(played, abs=0.06 + 0.01)
    assert rec[-1]["t"] > rec[0]["t"] + 0.4  # the song moved on while recording
    assert page.evaluate(f"{ed}.cues.length") <= n2 + 5
    page.click("#undo")  # one undo takes the whole take back
    assert page.evaluate(f"{ed}.cues.filter((c) => 'l_knee' in c.targets).length") == 0
    assert not errors, errors
    page.close()


def test_listen_panel_dances_to_a_song_heard_live_and_stop_ends_it(server, browser):  # noqa: F811
    base = server.split("/?")[0]
    page, errors = open_page(browser, server, height=1000)
    page.request.post(f"{base}/api/drive/stop")  # whatever an earlier test left connected
    page.select_option("#song", "mozart_k545.mid")
    page.wait_for_function("window.melomotionEditor.analysis")
    page.check("#mute")
    page.select_option("#driver", "sim")
    page.click("#listen-start")
    page.wait_for_selector("#listen-status[data-state='listening']", timeout=30000)
    # after a few seconds of the song the robot has danced on its beats at about its tempo
    page.wait_for_function(
        "parseInt(document.getElementById('listen-status').dataset.moves) >= 6", timeout=30000
    )
    tempo = float(page.get_attribute("#listen-status", "data-tempo"))
    summary = json.loads(page.request.get(f"{base}/api/songs/mozart_k545.mid/analysis").text())
    # at the song's tempo or an octave of it (the live tracker may dance on the half notes
    # during the first bars of K. 545; the octave is not settled this early)
    ratio = tempo / summary["tempo"]
    assert any(ratio == pytest.approx(k, rel=0.1) for k in (0.5, 1.0, 2.0)), tempo
    pose = json.loads(page.get_attribute("#pose", "data-pose"))
    assert any(abs(v) > 1 for v in pose.values())  # the 3D robot moves with it
    # the onsets heard so far, and the melody's last pitch as a note name (K. 545's piano)
    page.wait_for_function(
        "document.getElementById('listen-status').dataset.pitch !== undefined", timeout=30000
    )
    assert int(page.get_attribute("#listen-status", "data-onsets")) >= 6
    assert re.fullmatch(r"[A-G]#?-?\d", page.get_attribute("#listen-status", "data-pitch") or "")
    assert "onsets" in page.inner_text("#listen-status")
    # an operator taps along (as listen --tap): the Tap button four times, 0.6 s apart, then
    # the T key; the tempo tapped is the median interval's, said in the status
    for _ in range(4):
        page.click("#listen-tap")
        page.wait_for_timeout(600)
    page.keyboard.press("t")  # the button has the focus, not a field: T taps
    page.wait_for_function(
        "document.getElementById('listen-status').dataset.taps === '5'", timeout=10000
    )
    tapped = json.loads(page.request.get(f"{base}/api/listen").text())["tempo_tapped"]
    assert 75 <= tapped <= 105, tapped  # 0.6 s and the clicks' own time
    page.wait_for_function(
        "document.getElementById('listen-status').textContent.includes('tapped')", timeout=5000
    )
    # no show and no live drive while listening
    r = page.request.post(
        f"{base}/api/drive",
        data=json.dumps({"robot": "khr1", "driver": "sim"}),
        headers={"Content-Type": "application/json"},
    )
    assert r.status == 400 and "listening" in r.json()["error"]
    page.click("#stop")  # STOP ends listening: home, closed
    page.wait_for_function(
        "document.getElementById('listen-status').dataset.state !== 'listening'", timeout=10000
    )
    st = json.loads(page.request.get(f"{base}/api/listen").text())
    assert st["state"] == "done" and st["moves"] >= 6 and st["taps"] == 5
    r = page.request.post(f"{base}/api/listen/tap")  # a tap with nothing heard: said, no tap
    assert r.status == 409 and "not listening" in r.json()["error"]
    assert not errors, errors
    page.close()


def test_listen_panel_hears_a_sound_card_input(server, browser, fake_sound_input):  # noqa: F811
    """The Listen panel on a sound-card input (a stand-in for sounddevice: this machine has no
    sound card), K. 545 on channel 2: the inputs there are are offered, a missing one is said
    in one line before anything moves; the right one makes the robot dance; STOP ends it."""
    from pathlib import Path

    import numpy as np

    import melomotion
    from melomotion.music.synth import song_audio

    y, sr, _how = song_audio(Path(melomotion.__file__).parent / "data/songs/mozart_k545.mid")
    y = np.asarray(y, np.float32).reshape(len(y), -1)[: 20 * sr, 0]
    if sr != 44100:
        import soxr

        y = soxr.resample(y, sr, 44100).astype(np.float32)
    fake_sound_input["audio"] = np.stack([np.zeros_like(y), y], axis=1)
    base = server.split("/?")[0]
    page, errors = open_page(browser, server, height=1000)
    page.request.post(f"{base}/api/drive/stop")  # whatever an earlier test left connected
    page.select_option("#driver", "sim")
    assert page.is_hidden("#listen-device")
    page.select_option("#listen-input", "device")
    assert page.is_visible("#listen-device") and page.is_visible("#listen-channel")
    # the inputs there are are offered (melomotion inputs): the output is not one
    page.wait_for_function("document.querySelectorAll('#listen-devices option').length > 0")
    offered = page.eval_on_selector_all("#listen-devices option", "os => os.map(o => o.value)")
    assert offered == ["Fake In"]
    assert page.get_attribute("#listen-device", "placeholder") == "default: Fake In"
    assert page.get_attribute("#listen-channel", "max") == "2"  # the default input's channels
    page.fill("#listen-device", "nope")
    page.click("#listen-start")
    page.wait_for_function(
        "document.getElementById('listen-status').textContent.includes('no audio input')"
    )
    assert "'nope'" in page.inner_text("#listen-status")
    assert json.loads(page.request.get(f"{base}/api/listen").text())["state"] != "listening"
    for bad, said in (
        ({"input": "mic"}, "input is 'song' or 'device'"),
        ({"input": "device", "device": "Fake In", "channel": "2"}, "counted from 1"),
        ({"input": "device", "device": "Fake In", "channel": 3}, "has channels 1..2, not 3"),
        ({"input": "device", "device": ["Fake In"]}, "a name or a number"),
        ({"input": "device", "device": "Fake In", "tempo": 300}, "55 to 215 bpm"),
        ({"input": "device", "device": "Fake In", "tempo": "fast"}, "tempo is beats a minute"),
    ):
        r = page.request.post(
            f"{base}/api/listen",
            data=json.dumps({"robot": "al5a", "driver": "sim", **bad}),
            headers={"Content-Type": "application/json"},
        )
        assert r.status == 400 and said in r.json()["error"], (bad, r.text())
    page.fill("#listen-device", "Fake In")
    assert page.get_attribute("#listen-channel", "max") == "2"
    page.fill("#listen-channel", "2")
    page.fill("#listen-tempo", "120")  # as listen --tempo
    page.check("#listen-auto-gain")  # as listen --auto-gain
    page.click("#listen-start")
    page.wait_for_function(
        "parseInt(document.getElementById('listen-status').dataset.moves) >= 6", timeout=30000
    )
    assert fake_sound_input["streams"][-1] == {"device": "Fake In", "channels": 2, "rate": 44100}
    st = json.loads(page.request.get(f"{base}/api/listen").text())
    assert st["tempo_given"] == 120.0 and st["auto_gain"] is True
    # the level meter: the input's last second, and the gain it is heard with
    page.wait_for_function("document.getElementById('listen-level-text').dataset.peak")
    # read in one go: the panel redraws the meter on every poll, so two reads can straddle one
    meter, peak, text = page.evaluate(
        "() => { const t = document.getElementById('listen-level-text');"
        " return [document.getElementById('listen-level').value, t.dataset.peak, t.innerText]; }"
    )
    peak = float(peak)
    assert -40.0 < peak < 0.0
    assert meter == pytest.approx(peak)
    assert re.search(r"dBFS, heard [+-]\d+ dB", text) and "quiet" not in text, text
    page.click("#stop")
    page.wait_for_function(
        "document.getElementById('listen-status').dataset.state !== 'listening'", timeout=10000
    )
    assert not errors, errors
    page.close()


def test_listen_panel_counts_a_band_in_with_the_tap_button(
    server,  # noqa: F811
    browser,  # noqa: F811
    fake_sound_input,
):
    """A sound-card input whose music comes in after a silence, at real-time pace; the count-in
    set to 4 (as ``listen --count-in 4``), breathing at rest (``listen --idle breathing``), and
    the Tap button pressed four times in the silence: the robot breathes in it, the status says
    where the downbeat was counted to, the report keeps the count-in, and once the music comes
    in the robot dances. A count-in the live path cannot take is refused in
    one line."""
    from pathlib import Path

    import numpy as np

    import melomotion
    from melomotion.music.synth import song_audio

    y, sr, _how = song_audio(Path(melomotion.__file__).parent / "data/songs/mozart_k545.mid")
    y = np.asarray(y, np.float32).reshape(len(y), -1)[: 4 * sr, 0]
    if sr != 44100:
        import soxr

        y = soxr.resample(y, sr, 44100).astype(np.float32)
    y = np.concatenate([np.zeros(int(3.5 * 44100), np.float32), y])
    fake_sound_input.update(audio=np.stack([y, y], axis=1), pace=1.0)
    base = server.split("/?")[0]
    page, errors = open_page(browser, server, height=1000)
    page.request.post(f"{base}/api/drive/stop")  # whatever an earlier test left connected
    for bad, said in (
        ({"count_in": 1}, "2 to 8 (0: none)"),
        ({"count_in": "4"}, "beats, not"),
        ({"idle": "snore"}, "none or breathing"),
    ):
        r = page.request.post(
            f"{base}/api/listen",
            data=json.dumps({"robot": "al5a", "driver": "sim", "input": "device", **bad}),
            headers={"Content-Type": "application/json"},
        )
        assert r.status == 400 and said in r.json()["error"], (bad, r.text())
    page.select_option("#driver", "sim")
    page.select_option("#listen-input", "device")
    page.fill("#listen-device", "Fake In")
    page.fill("#listen-count-in", "4")
    page.select_option("#listen-idle", "breathing")  # as listen --idle breathing
    page.click("#listen-start")
    page.wait_for_function(
        "document.getElementById('listen-status').dataset.state === 'listening'", timeout=10000
    )
    for _ in range(4):  # "one, two, three, four", about 120 a minute
        page.click("#listen-tap")
        page.wait_for_timeout(450)
    page.wait_for_function(
        "document.getElementById('listen-status').textContent.includes('counted in: downbeat')",
        timeout=5000,
    )
    st = json.loads(page.request.get(f"{base}/api/listen").text())
    assert st["count_in"] == 4 and any(s["kind"] == "count_in" for s in st["said"])
    assert st["idle"] == "breathing" and st["breaths"] >= 3  # it breathed in the silence
    page.wait_for_function(
        "parseInt(document.getElementById('listen-status').dataset.moves) >= 4", timeout=15000
    )
    page.click("#stop")
    page.wait_for_function(
        "document.getElementById('listen-status').dataset.state !== 'listening'", timeout=10000
    )
    assert not errors, errors
    page.close()


def test_listen_panel_says_applause_has_no_steady_pulse(server, browser, fake_sound_input):  # noqa: F811
    """A crowd applauding into a sound-card input (fifteen people, the listening tests' own
    synthesis): the Listen panel's status says the beat was lost for want of a steady pulse
    and that the robot sways, in those words, not only that the beat was lost."""
    import numpy as np
    from test_live import _applause

    y = _applause(30.0, 15, 1, 44100)
    fake_sound_input["audio"] = np.stack([y, y], axis=1)
    base = server.split("/?")[0]
    page, errors = open_page(browser, server, height=1000)
    page.request.post(f"{base}/api/drive/stop")  # whatever an earlier test left connected
    page.select_option("#driver", "sim")
    page.select_option("#listen-input", "device")
    page.fill("#listen-device", "Fake In")
    page.click("#listen-start")
    page.wait_for_function(
        "document.getElementById('listen-status').textContent.includes('no steady pulse: swaying')",
        timeout=20000,
    )
    st = json.loads(page.request.get(f"{base}/api/listen").text())
    assert st["said"][-1]["kind"] == "beat_lost" and "pulse" in st["said"][-1]
    page.click("#stop")
    page.wait_for_function(
        "document.getElementById('listen-status').dataset.state !== 'listening'", timeout=10000
    )
    assert not errors, errors
    page.close()
