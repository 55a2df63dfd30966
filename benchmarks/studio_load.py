"""The studio under load: STOP latency, a show's dispatch timing, errors and memory, with and
without clients hammering the server, in one run.

A real server (``melomotion studio --port 0`` in its own process) plays a performance on the
``sim`` driver while ``--clients`` threads upload songs and generate dances as fast as they can.
Measured: the time STOP takes to answer (``--stops`` shows started and stopped), the show's
dispatch error p50/p99/max as the server reports it, the time the Listen panel's Tap takes to
answer while the robot listens to a song (``--taps`` taps, half a second apart: the server
takes a tap's time when its request arrives, so the answer's time bounds how late a tap is
taken), every answer's status (no 5xx allowed), and the peak resident memory of the server and
its job processes.

    python benchmarks/studio_load.py [--clients 20] [--stops 20] [--taps 20] [--check]
"""

from __future__ import annotations

import argparse
import math
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from importlib import resources
from pathlib import Path

import httpx

SONGS = Path(str(resources.files("melomotion").joinpath("data", "songs")))


def pct(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, math.ceil(q * len(v)) - 1)] if v else float("nan")


def rss_mb(pid: int) -> float:
    """Resident memory of a process and all its descendants (MB)."""
    total = 0
    todo = [pid]
    while todo:
        p = todo.pop()
        try:
            status = Path(f"/proc/{p}/status").read_text()
            total += int(re.search(r"VmRSS:\s+(\d+)", status).group(1))
            for task in Path(f"/proc/{p}/task").iterdir():
                kids = (task / "children").read_text().split()
                todo.extend(int(k) for k in kids)
        except (OSError, AttributeError):
            continue
    return total / 1024


class Studio:
    def __init__(self, data: Path):
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "melomotion.cli", "studio", "--port", "0", "--data", str(data)],
            stderr=subprocess.PIPE,
            text=True,
        )
        line = ""
        deadline = time.time() + 60
        while "studio: http" not in line and time.time() < deadline:
            line = self.proc.stderr.readline()
        m = re.search(r"(http://\S+)/\?token=(\S+)", line)
        if not m:
            self.proc.kill()
            raise SystemExit(f"the studio did not start: {line!r}")
        self.base, self.token = m.group(1), m.group(2)

    def client(self) -> httpx.Client:
        return httpx.Client(base_url=self.base, headers={"X-Studio-Token": self.token}, timeout=300)

    def close(self):
        self.proc.terminate()
        self.proc.wait(timeout=10)


def _dense_song(seconds: float) -> bytes:
    """A melody of eighth notes at 240 bpm (8 a second) with a rising and falling line and
    changing loudness: a show of about 8 commands a second, enough for percentiles."""
    import io

    import mido

    mid = mido.MidiFile(ticks_per_beat=480)
    tr = mido.MidiTrack()
    mid.tracks.append(tr)
    tr.append(mido.MetaMessage("set_tempo", tempo=250_000, time=0))
    for k in range(int(seconds * 8)):
        p = 60 + (k % 12 if (k // 12) % 2 == 0 else 11 - k % 12)
        v = 40 + (k * 7) % 80
        tr.append(mido.Message("note_on", note=p, velocity=v, time=0))
        tr.append(mido.Message("note_off", note=p, velocity=64, time=240))
    buf = io.BytesIO()
    mid.save(file=buf)
    return buf.getvalue()


def run(clients: int, stops: int, show_s: float = 40.0, taps: int = 20) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        studio = Studio(Path(tmp))
        statuses: dict[int, int] = {}
        lock = threading.Lock()
        peak = [0.0]
        halt = threading.Event()

        def note(code):
            with lock:
                statuses[code] = statuses.get(code, 0) + 1

        def monitor():
            while not halt.is_set():
                peak[0] = max(peak[0], rss_mb(studio.proc.pid))
                time.sleep(0.1)

        def hammer(k):
            c = studio.client()
            data = (SONGS / ("beethoven_5.mid" if k % 2 else "mozart_k545.mid")).read_bytes()
            n = 0
            while not halt.is_set():
                name = f"load{k}_{n % 3}.mid"
                r = c.post(
                    "/api/songs",
                    params={"name": name},
                    content=data,
                    headers={"Content-Type": "application/octet-stream"},
                )
                note(r.status_code)
                if halt.is_set():
                    break
                r = c.post(
                    "/api/performances",
                    json={"robot": "khr1", "mode": "dance", "song": name, "preset": "expressive"},
                )
                note(r.status_code)
                n += 1

        try:
            c = studio.client()
            r = c.post(
                "/api/songs",
                params={"name": "dense.mid"},
                content=_dense_song(show_s),
                headers={"Content-Type": "application/octet-stream"},
            )
            assert r.status_code == 200, r.text
            r = c.post(
                "/api/performances",
                json={
                    "robot": "khr1",
                    "mode": "dance",
                    "song": "dense.mid",
                    "preset": "expressive",
                },
            )
            pid = r.json()["id"]

            def show_p99(wait_done=True):
                r = c.post(f"/api/performances/{pid}/play", json={"driver": "sim"})
                assert r.status_code == 200, r.text
                while c.get("/api/show").json()["state"] == "playing":
                    time.sleep(0.1)
                st = c.get("/api/show").json()
                st["commands"] = st.get("sent")
                return st

            def stop_latencies():
                out = []
                for _ in range(stops):
                    r = c.post(f"/api/performances/{pid}/play", json={"driver": "sim"})
                    note(r.status_code)
                    time.sleep(0.3)
                    t0 = time.perf_counter()
                    r = c.post("/api/show/stop")
                    out.append(time.perf_counter() - t0)
                    note(r.status_code)
                    while c.get("/api/show").json()["state"] in ("playing",):
                        time.sleep(0.02)
                return out

            def tap_latencies():
                r = c.post(
                    "/api/listen", json={"robot": "khr1", "song": "dense.mid", "driver": "sim"}
                )
                assert r.status_code == 200, r.text
                while c.get("/api/listen").json()["state"] != "listening":
                    time.sleep(0.05)
                time.sleep(1.0)  # some of the song heard
                out = []
                for _ in range(taps):
                    t0 = time.perf_counter()
                    r = c.post("/api/listen/tap")
                    out.append(time.perf_counter() - t0)
                    note(r.status_code)
                    time.sleep(max(0.0, 0.5 - out[-1]))
                r = c.post("/api/listen/stop")
                note(r.status_code)
                return out

            mon = threading.Thread(target=monitor, daemon=True)
            mon.start()
            idle_show = show_p99()
            idle_stops = stop_latencies()
            idle_taps = tap_latencies()
            idle_peak = peak[0]
            workers = [
                threading.Thread(target=hammer, args=(k,), daemon=True) for k in range(clients)
            ]
            for w in workers:
                w.start()
            time.sleep(2.0)
            load_show = show_p99()
            load_stops = stop_latencies()
            load_taps = tap_latencies()
            halt.set()
            for w in workers:
                w.join(timeout=300)
        finally:
            halt.set()
            studio.close()
        return {
            "idle": (idle_show, idle_stops, idle_peak),
            "load": (load_show, load_stops, peak[0]),
            "taps": {"idle": idle_taps, "load": load_taps},
            "statuses": statuses,
        }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients", type=int, default=20)
    ap.add_argument("--stops", type=int, default=20)
    ap.add_argument("--taps", type=int, default=20, help="Tap presses while listening")
    ap.add_argument("--show", type=float, default=40.0, help="seconds of the measured show")
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    res = run(args.clients, args.stops, args.show, args.taps)
    print(
        f"studio under load: {args.clients} clients uploading and generating, sim driver, "
        f"{os.cpu_count()} cores\n"
    )
    print(
        "| machine | STOP p50 | STOP p99 | STOP max | show dispatch p50 | p99 | max | "
        "Tap answer p50 | Tap p99 | peak RSS (server + jobs) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    rows = [("idle", res["idle"], "idle"), (f"{args.clients} clients", res["load"], "load")]
    for what, (show, st, peak), key in rows:
        tp = res["taps"][key]
        print(
            f"| {what} | {pct(st, 0.5) * 1e3:.1f} ms | {pct(st, 0.99) * 1e3:.1f} ms | "
            f"{max(st) * 1e3:.1f} ms | {show.get('p50_ms', float('nan')):.3f} ms | "
            f"{show.get('p99_ms', float('nan')):.3f} ms | {show.get('max_ms', float('nan')):.3f} ms"
            f" | {pct(tp, 0.5) * 1e3:.1f} ms | {pct(tp, 0.99) * 1e3:.1f} ms | {peak:.0f} MB |"
        )
    print(
        f"\nshow: {res['idle'][0].get('commands')} commands, dispatch thread "
        f"{res['idle'][0].get('priority')}"
    )
    codes = res["statuses"]
    print(f"\nanswers: {dict(sorted(codes.items()))}")
    five = sum(v for k, v in codes.items() if k >= 500)
    stop_p99 = pct(res["load"][1], 0.99)
    d_idle = res["idle"][0].get("p99_ms", 0.0)
    d_load = res["load"][0].get("p99_ms", 0.0)
    ok = five == 0 and stop_p99 <= 0.1 and d_load - d_idle <= 1.0
    if args.check and not ok:
        print(
            f"TARGET MISSED: 5xx {five}, STOP p99 {stop_p99 * 1e3:.1f} ms, "
            f"dispatch p99 {d_idle:.3f} -> {d_load:.3f} ms"
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
