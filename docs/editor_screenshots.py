"""Screenshots of the studio's editor, one per step, written to ``docs/editor/`` (or ``--out``).

The steps are those of the browser test (``tests/test_studio_editor.py``): a fresh studio with a
bundled song loaded, a generated dance, a seek, a keyframe dragged, a region locked and the rest
regenerated, and live drive of one joint on the ``sim`` driver. The studio runs on a temporary data
folder; nothing but the pictures is written.

    python docs/editor_screenshots.py [--out docs/editor]

Needs the test dependencies (Playwright) and Debian's ``chromium``.
"""

from __future__ import annotations

import argparse
import socket
import sys
import tempfile
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ARGS = ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
XY = """([t, y]) => { const e = window.melomotionEditor, r = e.cv.getBoundingClientRect();
  return [r.left + e.x(t) * (r.width / e.cv.width), r.top + y * (r.height / e.cv.height)]; }"""
KEY = """([i, j]) => { const e = window.melomotionEditor;
  const lane = e.lanes.find((l) => l.joint.name === j), c = e.cues[i];
  const r = e.cv.getBoundingClientRect(), sx = r.width / e.cv.width, sy = r.height / e.cv.height;
  return [r.left + e.x(c.t) * sx, r.top + e.vy(lane, c.targets[j]) * sy]; }"""


def _serve(data: str):
    import uvicorn

    from melomotion.studio.app import create_app

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    app = create_app(data, token="shots", hosts=[f"127.0.0.1:{port}"])
    srv = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    threading.Thread(target=srv.run, daemon=True).start()
    while not srv.started:
        time.sleep(0.05)
    return srv, f"http://127.0.0.1:{port}/?token=shots"


def main(argv=None) -> int:
    from playwright.sync_api import sync_playwright

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=HERE / "editor")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as data:
        srv, url = _serve(data)
        with sync_playwright() as p:
            b = p.chromium.launch(executable_path="/usr/bin/chromium", headless=True, args=ARGS)
            page = b.new_page(viewport={"width": 1400, "height": 1000}, bypass_csp=True)
            page.goto(url)
            page.wait_for_selector("body[data-ready='1']", timeout=60000)
            editor = page.locator("#editor-panel")

            def shot(name, what=editor):
                what.screenshot(path=str(args.out / f"{name}.png"))
                print(args.out / f"{name}.png")

            shot("1_fresh_studio", page.locator("body"))
            page.click("#generate")
            page.wait_for_function(
                "document.getElementById('status').textContent.startsWith('performance')",
                timeout=60000,
            )
            top = "document.getElementById('editor').scrollIntoView({block: 'start'})"
            page.evaluate(top)
            x, y = page.evaluate(XY, [6.0, 40])
            page.mouse.click(x, y)
            shot("2_generated_and_seeked")
            i = page.evaluate(
                "(() => { const e = window.melomotionEditor;"
                " return e.cues.findIndex((c) => c.t > 6 && 'head_pan' in c.targets"
                " && c.targets.head_pan < 40); })()"
            )
            page.evaluate(top)
            x, y = page.evaluate(KEY, [i, "head_pan"])
            page.mouse.move(x, y)
            page.mouse.down()
            page.mouse.move(x, y - 16, steps=8)
            page.mouse.up()
            page.wait_for_timeout(1500)
            shot("3_keyframe_dragged")
            page.evaluate(top)
            x0, y0 = page.evaluate(XY, [3.0, 50])
            x1, _ = page.evaluate(XY, [9.0, 50])
            page.mouse.move(x0, y0)
            page.mouse.down()
            page.mouse.move(x1, y0, steps=8)
            page.mouse.up()
            page.click("#lock")
            page.select_option("#preset", "thesis")
            page.click("#regenerate")
            page.wait_for_function(
                "document.getElementById('edit-status').textContent.startsWith('regenerated')",
                timeout=60000,
            )
            shot("4_locked_and_regenerated")
            page.click("#drive-connect")
            page.wait_for_selector("#drive-status[data-state='driving']")
            page.evaluate(
                "(() => { for (const [j, v] of [['head_pan', 40], ['l_shoulder_pitch', 90]]) {"
                " const el = document.querySelector(`#sliders input[data-joint='${j}']`);"
                " el.value = v; el.dispatchEvent(new Event('input')); } })()"
            )
            page.wait_for_timeout(600)
            page.locator("#watch-panel").scroll_into_view_if_needed()
            shot("5_live_drive", page.locator("main"))
            page.click("#stop")
            b.close()
        srv.should_exit = True
    return 0


if __name__ == "__main__":
    sys.exit(main())
