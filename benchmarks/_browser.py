"""The studio in a real browser, for the browser tests and ``editor_response.py``: a studio
server in a thread, Debian's Chromium headless through Playwright, a 10-minute song, and the
in-page scripts that move a slider and drag a keyframe (run inside the page, as a hand's events
would come, so what they time is the studio and not the test driver's round trips)."""

from __future__ import annotations

import socket
import threading
import time
from contextlib import contextmanager
from importlib import resources
from pathlib import Path

SONGS = Path(str(resources.files("melomotion").joinpath("data", "songs")))
CHROMIUM = "/usr/bin/chromium"
TOKEN = "browser-token"

# Move the head_pan slider to each target in turn; per move, the ms until the sim driver's
# reported pose (the drive status the page shows) is within 0.5 degrees of it, or null after
# ``limit`` ms. ``[targets, limit]`` in.
SLIDER_MOVES = """async ([targets, limit]) => {
  const el = document.querySelector('#sliders input[data-joint="head_pan"]');
  const out = [];
  for (const target of targets) {
    const t0 = performance.now();
    let ms = null;
    el.value = target; el.dispatchEvent(new Event('input'));
    while (performance.now() - t0 < limit) {
      const p = JSON.parse(document.getElementById('drive-status').dataset.pose || '{}');
      if (Math.abs((p.head_pan ?? 1e9) - target) < 0.51) { ms = performance.now() - t0; break; }
      await new Promise((r) => setTimeout(r, 2));
    }
    out.push(ms);
    await new Promise((r) => setTimeout(r, 150));
  }
  return out; }"""

# A keyframe drag from (x, y): one pointer event a frame for ``frames`` frames.
DRAG = """async ([x, y, frames]) => {
  const cv = document.getElementById('editor');
  const ev = (type, dx, dy) => cv.dispatchEvent(new PointerEvent(type, { clientX: x + dx,
    clientY: y + dy, pointerId: 1, bubbles: true, isPrimary: true, buttons: 1 }));
  ev('pointerdown', 0, 0);
  for (let k = 1; k <= frames; k++) {
    await new Promise((r) => requestAnimationFrame(r));
    ev('pointermove', k % 7, -k * 0.15);
  }
  await new Promise((r) => requestAnimationFrame(r));
  ev('pointerup', frames % 7, -18);
}"""

# The page's own frame rate with nothing to draw: the ceiling a drag's redraws can reach.
IDLE_FRAMES = """async (frames) => {
  const t = [];
  for (let k = 0; k <= frames; k++) t.push(await new Promise((r) => requestAnimationFrame(r)));
  return (t.length - 1) / ((t[t.length - 1] - t[0]) / 1000); }"""


@contextmanager
def studio_server(data: Path):
    """A studio on a free local port over ``data``; yields its URL with the token."""
    import uvicorn

    from melomotion.studio.app import create_app

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    app = create_app(data, token=TOKEN, hosts=[f"127.0.0.1:{port}"])
    srv = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=srv.run, daemon=True)
    thread.start()
    deadline = time.time() + 15
    while not srv.started and time.time() < deadline:
        time.sleep(0.05)
    if not srv.started:
        raise RuntimeError("the studio did not start within 15 s")
    try:
        yield f"http://127.0.0.1:{port}/?token={TOKEN}"
    finally:
        srv.should_exit = True
        thread.join(timeout=5)


@contextmanager
def chromium():
    """Debian's Chromium, headless, with no network of its own and software WebGL."""
    from playwright.sync_api import sync_playwright

    if not Path(CHROMIUM).exists():
        raise RuntimeError(f"{CHROMIUM} is missing: the test command installs Debian's chromium")
    with sync_playwright() as p:
        b = p.chromium.launch(
            executable_path=CHROMIUM,
            headless=True,
            args=[
                "--no-sandbox",
                "--disable-gpu",
                "--disable-background-networking",
                "--disable-quic",
                "--no-first-run",
                "--disable-component-update",
                "--disable-sync",
                "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader",
                "--autoplay-policy=no-user-gesture-required",
            ],
        )
        try:
            yield b
        finally:
            b.close()


def open_page(browser, url: str, height: int = 1500):
    """A page on the studio, ready; returns (page, list of the page's uncaught errors)."""
    page = browser.new_page(viewport={"width": 1400, "height": height}, bypass_csp=True)
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(url)
    page.wait_for_selector("body[data-ready='1']", timeout=60000)
    return page, errors


def generate(page, timeout: int = 60000):
    """Press Generate, wait for the performance, bring the editor into view; its id."""
    page.click("#generate")
    page.wait_for_function(
        "document.getElementById('status').textContent.startsWith('performance')",
        timeout=timeout,
    )
    page.locator("#editor").scroll_into_view_if_needed()
    return page.evaluate("window.melomotionEditor.perf.id")


def ten_minute_song(path: Path) -> float:
    """The bundled K. 545 repeated to at least 10 minutes, written to ``path``; its length (s)."""
    import mido

    src = mido.MidiFile(str(SONGS / "mozart_k545.mid"))
    out = mido.MidiFile(ticks_per_beat=src.ticks_per_beat)
    reps = int(600 // src.length) + 1
    for track in src.tracks:
        t = mido.MidiTrack()
        events = [m for m in track if not m.is_meta or m.type in ("set_tempo", "time_signature")]
        body = [m for m in events if m.type != "end_of_track"]
        for _ in range(reps):
            t.extend(m.copy() for m in body)
            t.append(mido.Message("note_off", note=60, velocity=0, time=src.ticks_per_beat))
        t.append(mido.MetaMessage("end_of_track", time=0))
        out.tracks.append(t)
    out.save(str(path))
    return reps * src.length


def load_song(page, path: Path, timeout: int = 120000) -> None:
    """Upload ``path`` through the song picker and wait until the studio has it."""
    page.set_input_files("#song-file", str(path))
    page.wait_for_function(
        f"document.getElementById('status').textContent.includes({path.name!r})", timeout=timeout
    )


# A keyframe of a joint well inside the view with room to move up; -1 if none.
PICK = """(j) => { const e = window.melomotionEditor, lane = e.lanes.find((l) => l.joint.name === j);
  const span = lane.joint.max - lane.joint.min;
  for (let i = 2; i < e.cues.length; i++) { const c = e.cues[i];
    if (j in c.targets && c.targets[j] < lane.joint.max - 0.3 * span && c.t > 1) return i; }
  return -1; }"""

# The page coordinates of keyframe i of a joint.
KEY_XY = """([i, j]) => {
  const e = window.melomotionEditor, lane = e.lanes.find((l) => l.joint.name === j);
  const c = e.cues[i], r = e.cv.getBoundingClientRect();
  const sx = r.width / e.cv.width, sy = r.height / e.cv.height;
  return [r.left + e.x(c.t) * sx, r.top + e.vy(lane, c.targets[j]) * sy];
}"""
