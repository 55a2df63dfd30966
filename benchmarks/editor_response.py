"""The studio editor's response in a real browser: how soon the robot follows a slider, and how
fast a keyframe drag redraws on a 10-minute song, each next to its baseline in the same run.

A studio server (in this process, on a free port) and Debian's Chromium headless (Playwright).

- **Slider to pose** (target: median <= 100 ms): the live-drive panel on the ``sim`` driver;
  ``--moves`` slider moves of 4 degrees, each timed in the page from the slider's input event
  to the drive status showing the sim driver's pose within 0.5 degrees of it. Baseline: the
  same moves sent straight to the server's drive API from Python (POST the pose, poll the
  status every 2 ms), so the difference is what the page adds.
- **Drag redraws** (targets: >= 30 redraws a second, median draw < 33 ms): a keyframe drag of
  ``--frames`` pointer events, one a frame from inside the page, on K. 545 repeated to 10
  minutes (over 1,000 cues). Baseline: the page's own frame rate with nothing to draw.

    python benchmarks/editor_response.py [--moves 30] [--frames 240] [--check]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import httpx

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _browser import (  # noqa: E402
    DRAG,
    IDLE_FRAMES,
    KEY_XY,
    PICK,
    SLIDER_MOVES,
    TOKEN,
    chromium,
    generate,
    load_song,
    open_page,
    studio_server,
    ten_minute_song,
)


def pct(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, max(0, round(q * (len(v) - 1))))]


def _targets(n: int) -> list[float]:
    return [(-4.0, 0.0, 4.0, 0.0)[k % 4] for k in range(n)]


def api_moves(url: str, robot: str, n: int) -> list[float]:
    """The baseline: ``n`` poses sent straight to the drive API; ms until the status shows each."""
    base = url.split("/?")[0]
    headers = {"X-Studio-Token": TOKEN, "Origin": base}
    out = []
    with httpx.Client(base_url=base, headers=headers, timeout=30) as c:
        c.post("/api/drive", json={"robot": robot, "driver": "sim"}).raise_for_status()
        try:
            for target in _targets(n):
                t0 = time.perf_counter()
                c.post("/api/drive/pose", json={"pose": {"head_pan": target}}).raise_for_status()
                ms = None
                while time.perf_counter() - t0 < 3.0:
                    pose = c.get("/api/drive").json().get("pose", {})
                    if abs(pose.get("head_pan", 1e9) - target) < 0.51:
                        ms = (time.perf_counter() - t0) * 1e3
                        break
                    time.sleep(0.002)
                out.append(ms)
                time.sleep(0.15)
        finally:
            c.post("/api/drive/stop")
    return out


def page_moves(browser, url: str, n: int) -> tuple[str, list[float]]:
    page, errors = open_page(browser, url)
    robot = page.evaluate("document.getElementById('robot').value")
    page.select_option("#driver", "sim")
    page.click("#drive-connect")
    page.wait_for_selector("#drive-status[data-state='driving']")
    times = page.evaluate(SLIDER_MOVES, [_targets(n), 3000])
    page.click("#stop")
    page.wait_for_function("document.getElementById('drive-status').dataset.state !== 'driving'")
    page.close()
    if errors:
        raise SystemExit(f"the page raised: {errors[0]}")
    return robot, times


def drag(browser, url: str, frames: int, tmp: Path) -> dict:
    song = tmp / "ten_minutes.mid"
    seconds = ten_minute_song(song)
    page, errors = open_page(browser, url)
    load_song(page, song)
    generate(page, timeout=120000)
    cues = page.evaluate("window.melomotionEditor.cues.length")
    idle = page.evaluate(IDLE_FRAMES, frames)
    i = page.evaluate(PICK, "head_pan")
    x, y = page.evaluate(KEY_XY, [i, "head_pan"])
    page.evaluate("window.melomotionEditor.stats.dragDraws = []")
    page.evaluate(DRAG, [x, y, frames])
    draws = page.evaluate("window.melomotionEditor.stats.dragDraws")
    page.close()
    if errors:
        raise SystemExit(f"the page raised: {errors[0]}")
    span_s = (draws[-1]["at"] - draws[0]["at"]) / 1000
    ms = [d["ms"] for d in draws]
    return {
        "seconds": seconds,
        "cues": cues,
        "idle_fps": idle,
        "fps": (len(draws) - 1) / span_s,
        "draws": len(draws),
        "p50_ms": statistics.median(ms),
        "p95_ms": pct(ms, 0.95),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--moves", type=int, default=30, help="slider moves timed")
    ap.add_argument("--frames", type=int, default=240, help="frames of the keyframe drag")
    ap.add_argument("--check", action="store_true", help="exit 1 if a target is missed")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp, studio_server(Path(tmp) / "studio") as url:
        with chromium() as browser:
            robot, page_ms = page_moves(browser, url, args.moves)
            api_ms = api_moves(url, robot, args.moves)
            d = drag(browser, url, args.frames, Path(tmp))
    stuck = sum(m is None for m in page_ms) + sum(m is None for m in api_ms)
    page_ok = [m for m in page_ms if m is not None]
    api_ok = [m for m in api_ms if m is not None]
    print(f"slider to the sim driver's pose, {args.moves} moves of 4 degrees ({robot}):\n")
    print("| path | median | p95 | max | stuck (> 3 s) |")
    print("|---|---|---|---|---|")
    for what, v, raw in (
        ("page (slider event to status)", page_ok, page_ms),
        ("drive API alone (baseline)", api_ok, api_ms),
    ):
        print(
            f"| {what} | {statistics.median(v):.1f} ms | {pct(v, 0.95):.1f} ms | "
            f"{max(v):.1f} ms | {sum(m is None for m in raw)} |"
        )
    print(f"\npage / API median: {statistics.median(page_ok) / statistics.median(api_ok):.2f}")
    print(
        f"\nkeyframe drag, {d['seconds'] / 60:.1f}-minute song, {d['cues']} cues, "
        f"{args.frames} frames:\n"
    )
    print("| | redraws / s | median draw | p95 draw |")
    print("|---|---|---|---|")
    print(f"| drag | {d['fps']:.0f} | {d['p50_ms']:.1f} ms | {d['p95_ms']:.1f} ms |")
    print(f"| idle page (baseline: frames / s) | {d['idle_fps']:.0f} | | |")
    ok = (
        stuck == 0
        and statistics.median(page_ok) <= 100
        and d["fps"] >= 30
        and d["p50_ms"] < 1000 / 30
    )
    if args.check and not ok:
        print(
            f"TARGET MISSED: slider median {statistics.median(page_ok):.1f} ms (100), "
            f"stuck {stuck}, drag {d['fps']:.0f} redraws/s (30), median draw "
            f"{d['p50_ms']:.1f} ms (33)"
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
