"""Live listening: where the robot's moves land against the music's beats, next to offline.

Each clip is streamed through ``melomotion listen``'s code path (:func:`melomotion.live.listen.
listen_file`, on the clip's own clock) into an SSC-32 driver whose wire is the SSC-32 emulator; the
emulator's decoded targets go through the servo model (each joint at its speed limit, after the
bytes' transmit time and the robot's latency) to give each move's landing. Reference beats: the
MIDI file's beat grid for renders (counted from a pickup's missing downbeat), the annotators'
beats for real clips. Per clip, after an 8 s warm-up (the whole clip when it is shorter, marked):

- live: mean absolute and p95 asynchrony of the landings to the nearest reference beat, the share
  of reference beats with a landing within 70 ms, and after a tempo change how many beats pass
  before the landings are within 60 ms again;
- offline, in the same run: the neural analyzer's tracked beats against the same reference
  (what a prepared performance lands on);
- CPU: the process CPU time per second of audio (one core = 1.0).

Renders with tempo changes: a corpus piece with its tempo raised by 10 % half-way (a set_tempo
event written into the MIDI file) and rendered with FluidSynth.

    python benchmarks/live_timing.py
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from _songs import to_midi
from audio_accuracy import pickup

SET = Path(__file__).resolve().parents[2] / "shared" / "reference" / "real_audio"
WARMUP_S = 8.0
PIECES = [  # (name, tempo change factor at half-way, or None)
    ("joplin/maple_leaf_rag", 1.10),
    ("haydn/opus1no1/movement3", 1.10),
    ("schubert/Lindenbaum", 1.10),
    ("ryansMammoth/AcrobatsHornpipe", 1.10),
    ("joplin/maple_leaf_rag", None),
    ("bach/bwv66.6", None),
    ("bundled:beethoven_5.mid", None),
]


def with_tempo_change(mid: Path, factor: float, out: Path) -> tuple[Path, float]:
    """``mid`` with every tempo from half-way on multiplied by ``factor``; (file, change s)."""
    import mido

    f = mido.MidiFile(str(mid))
    total = max(sum(m.time for m in t) for t in f.tracks)
    half = total // 2
    tempo = 500000
    for t in f.tracks:
        tick = 0
        for m in t:
            tick += m.time
            if m.type == "set_tempo" and tick <= half:
                tempo = m.tempo
    for t in f.tracks:
        tick, events = 0, []
        for m in t:
            tick += m.time
            events.append((tick, m))
        fixed = [
            (k, m.copy(tempo=int(m.tempo / factor)) if m.type == "set_tempo" and k > half else m)
            for k, m in events
        ]
        if t is f.tracks[0]:
            fixed.append((half, mido.MetaMessage("set_tempo", tempo=int(tempo / factor))))
            fixed.sort(key=lambda e: (e[0], e[1].type != "set_tempo"))
            # the end of the track stays last (a conductor track may end before half-way)
            fixed = [e for e in fixed if e[1].type != "end_of_track"]
            fixed.append((max(k for k, _m in fixed), mido.MetaMessage("end_of_track")))
        t.clear()
        last = 0
        for k, m in fixed:
            t.append(m.copy(time=k - last))
            last = k
    path = out / f"{mid.stem}_tempo{factor:g}.mid"
    f.save(str(path))
    from melomotion.music import read_song

    s = read_song(path)
    return path, s.tempo_map.tick_to_seconds(half)


def render(mid: Path, out: Path) -> Path:
    """The MIDI file as the show would play it (FluidSynth through melomotion's renderer, which
    stops at the song's end: a note left sounding does not render for ever)."""
    import soundfile as sf

    from melomotion.music.synth import song_audio

    data, sr, _how = song_audio(mid)
    wav = out / (mid.stem + ".wav")
    sf.write(str(wav), data, sr)
    return wav


def ref_beats(mid: Path, name: str):
    from melomotion.music import read_song

    ref = read_song(mid)
    tpb = ref.ticks_per_beat
    shift = int(round((-pickup(name) * tpb) % tpb))
    out = [
        ref.tempo_map.tick_to_seconds(shift + b * tpb)
        for b in range(int((ref.end_tick - shift) / tpb) + 1)
    ]
    return [t for t in out if t <= ref.duration_s]


class Wire:
    def __init__(self, emu):
        self.emu, self.replies, self.writes = emu, bytearray(), []

    def write(self, data):
        n = len(self.emu.received)
        self.replies += self.emu.feed(bytes(data))
        self.writes.append(self.emu.received[n:])
        return len(data)

    def read(self, n):
        out = bytes(self.replies[:n])
        del self.replies[:n]
        return out

    def flush(self):
        pass

    def close(self):
        pass


def landings(dance, robot, wire, drv) -> list[float]:
    """Each move's landing from the emulator's decoded targets through the servo model."""
    by_ch = {j.controllers["ssc32"].channel: j for j in robot.joints if "ssc32" in j.controllers}
    pose = dict(robot.home)
    lat = robot.show.latency_ms / 1000
    out = []
    cmd_writes = [w for w in wire.writes if w]  # the set-up writes decode to nothing
    moves = [c for c in dance.sent]
    for c, decoded in zip(moves, cmd_writes[: len(moves)], strict=False):
        travel = 0.0
        for ch, units in decoded:
            j = by_ch[ch]
            deg = j.controllers["ssc32"].to_degrees(units)
            travel = max(travel, abs(deg - pose[j.name]) / j.max_speed_dps)
            pose[j.name] = deg
        out.append(c.send + drv.transmit_time(len(c.data)) + lat + travel)
    return out


def asynchrony(times, ref, start, end):
    import numpy as np

    r = np.asarray(ref)
    e = [float(t - r[np.argmin(np.abs(r - t))]) for t in times if start <= t <= end]
    return e


def score(times, ref, start, change=None):
    import numpy as np

    end = ref[-1] + 0.1
    e = np.abs(asynchrony(times, ref, start, end))
    r = np.asarray([b for b in ref if start <= b <= end])
    tt = np.asarray(times)
    hit = sum(1 for b in r if len(tt) and np.min(np.abs(tt - b)) <= 0.07) / max(1, len(r))
    follow = None
    if change is not None:
        after = [b for b in ref if b >= change]
        follow = len(after)
        for k in range(len(after)):
            ok = all(len(tt) and np.min(np.abs(tt - b)) <= 0.06 for b in after[k : k + 8])
            if ok:
                follow = k
                break
    return {
        "mean_ms": float(np.mean(e) * 1e3) if len(e) else float("nan"),
        "p95_ms": float(np.percentile(e, 95) * 1e3) if len(e) else float("nan"),
        "hit": hit,
        "follow": follow,
    }


def run_clip(path: Path, ref, change=None):
    import resource

    from melomotion.drivers import get_driver
    from melomotion.drivers.emulators.protocols import SSC32Emulator
    from melomotion.live.listen import listen_file, read_clip
    from melomotion.music import beat_model
    from melomotion.robots import load_robot

    robot = load_robot("al5a")
    emu = SSC32Emulator(robot)
    wire = Wire(emu)
    drv = get_driver("ssc32")(robot, "/dev/emulated", baud=115200, serial=wire)
    drv.open()
    wire.writes.clear()
    y, sr = read_clip(path)
    dur = len(y) / sr
    c0 = resource.getrusage(resource.RUSAGE_SELF)
    t0 = time.perf_counter()
    dance = listen_file(path, drv, pace=0)
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_SELF)
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    land = landings(dance, robot, wire, drv)
    start = WARMUP_S if dur > WARMUP_S + 4 else 0.0
    live = score(land, ref, start, change)
    off = beat_model.track_beats(y, sr)
    offline = score(list(off.beats), ref, start, change)
    return {
        "duration_s": dur,
        "warmup": start,
        "live": live,
        "offline": offline,
        "moves": len(land),
        "cpu_per_s": cpu / dur,
        "x_real_time": dur / wall,
        "malformed": len(emu.malformed),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        for name, factor in PIECES:
            mid = to_midi(name, out)
            change = None
            if factor:
                mid, change = with_tempo_change(mid, factor, out)
            wav = render(mid, out)
            label = name.split(":")[-1] + (
                f" (tempo x{factor:g} at {change:.0f} s)" if factor else ""
            )
            rows.append((label, run_clip(wav, ref_beats(mid, name), change)))
            print(f"  {label}: done", file=sys.stderr, flush=True)
        sample = SET / "madmom" / "sample.wav"
        if sample.is_file():
            text = (SET / "madmom" / "sample.beats").read_text().splitlines()
            beats = [float(x.split()[0]) for x in text if x.strip() and not x.startswith("#")]
            rows.append(("sample (real, 2.8 s)", run_clip(sample, beats)))
    print(
        "| clip | warm-up | live: mean / p95 asynchrony (ms) | live: beats hit (70 ms) | "
        "tempo change followed after (beats) | offline: mean / p95 (ms) | offline: beats hit | "
        "CPU (cores) | x real time |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for label, r in rows:
        lv, of = r["live"], r["offline"]
        follow = "-" if lv["follow"] is None else str(lv["follow"])
        print(
            f"| {label} | {r['warmup']:.0f} s | {lv['mean_ms']:.1f} / {lv['p95_ms']:.1f} | "
            f"{lv['hit']:.2f} | {follow} | {of['mean_ms']:.1f} / {of['p95_ms']:.1f} | "
            f"{of['hit']:.2f} | {r['cpu_per_s']:.3f} | {r['x_real_time']:.0f} |"
        )
    renders = [r for label, r in rows if "real" not in label]
    if renders:
        print(
            f"\nrenders, mean over clips: live {statistics.mean(r['live']['mean_ms'] for r in renders):.1f} ms "
            f"(p95 {statistics.mean(r['live']['p95_ms'] for r in renders):.1f}), offline "
            f"{statistics.mean(r['offline']['mean_ms'] for r in renders):.1f} ms"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
