"""The studio's jobs: pure functions of the data folder and a request, run in child processes
(:mod:`.jobs`). Each returns JSON bytes (or a file path) and raises :class:`MelomotionError` on bad
input. Like :mod:`melomotion.cli`, this module wires the stages together.
"""

from __future__ import annotations

import json
import math
import re
import uuid
from pathlib import Path

from .._io import atomic_write, atomic_write_text, sha256_file
from ..errors import InputError
from ..limits import MAX_STUDIO_NOTES

MAX_EDIT_CUES = 200_000

NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_. -]{0,80}$")


def safe_name(name: str, suffixes: tuple[str, ...] | None = None) -> str:
    """A client-given file name, or InputError: no path parts, no '..', a known suffix."""
    base = str(name).strip()
    if not NAME.match(base) or ".." in base or "/" in base or "\\" in base:
        raise InputError(None, f"bad file name {name!r}: letters, digits, '_', '-', '.', ' ' only")
    if suffixes and not base.lower().endswith(suffixes):
        raise InputError(None, f"bad file name {name!r}: expected {', '.join(suffixes)}")
    return base


def under(data: Path, sub: str, name: str) -> Path:
    p = (data / sub / name).resolve()
    if (data / sub).resolve() not in p.parents:
        raise InputError(None, f"bad file name {name!r}")
    return p


def builtin_robot(name) -> object:
    """A built-in robot by name; the studio never loads a robot file from a client's path."""
    from ..robots import builtin_robots, load_robot

    if not isinstance(name, str) or name not in builtin_robots():
        raise InputError(None, f"unknown robot {name!r}; robots: {', '.join(builtin_robots())}")
    return load_robot(name)


def song_path(data: Path, name) -> Path:
    if not isinstance(name, str) or not name:
        raise InputError(None, "choose a song first")
    p = under(data, "songs", safe_name(name))
    if not p.is_file():
        bundled = _bundled().get(name)
        if bundled is None:
            raise InputError(None, f"song {name!r} not found")
        return bundled
    return p


def _bundled() -> dict[str, Path]:
    from importlib import resources

    folder = Path(str(resources.files("melomotion").joinpath("data", "songs")))
    return {p.name: p for p in sorted(folder.glob("*.mid"))}


def bundled_songs() -> list[str]:
    return sorted(_bundled())


def _read(p: Path):
    from ..music import read_song

    score = read_song(p)
    n = sum(len(t.notes) for t in score.tracks)
    if n > MAX_STUDIO_NOTES:
        raise InputError(
            p.name,
            f"{n:,} notes; the studio takes songs of up to {MAX_STUDIO_NOTES:,} notes "
            "(the command line takes more)",
        )
    return score


def _sha(p: Path) -> str:
    return sha256_file(p)[:16]


def check_upload(data: str, tmp: str, name: str) -> bytes:
    """A streamed upload: a song (or a one-line error), within the studio's limits; then it
    takes its name atomically and its analysis is cached."""
    data_p = Path(data)
    tmp_p = Path(tmp)
    target = under(data_p, "songs", name)
    try:
        _read(tmp_p)
    except InputError as exc:
        raise InputError(name, str(exc).split(": ", 1)[-1]) from None
    atomic_write(target, lambda t: t.write_bytes(tmp_p.read_bytes()))
    return summary(data, name)


def summary(data: str, name: str) -> bytes:
    """The song panel's facts (analysis, tracks), cached per song content."""
    from ..analysis import analyze
    from ..music.tracks import track_summaries

    data_p = Path(data)
    p = song_path(data_p, name)
    cache = under(data_p, "cache", f"{safe_name(name)}.{_sha(p)}.analysis2.json")
    if cache.is_file():
        return cache.read_bytes()
    score = _read(p)
    a = analyze(score)
    d = a.to_dict()
    notes = [
        [n.start_s, n.duration_s, n.pitch, n.velocity] for t in a.score.tracks for n in t.notes
    ][:20000]
    out = {
        "name": name,
        "duration_s": d["duration_s"],
        "tempo": d["tempo"]["bpm"],
        "key": d["key"],
        "beats": [b["t"] for b in d["beats"]],
        "onsets": d["onsets"],
        "phrases": [[p_["start_s"], p_["end_s"]] for p_ in d["phrases"]],
        "rests": [[r["start_s"], r["end_s"]] for r in d["rests"]],
        "notes": notes,
        "melody": [[n.start_s, n.duration_s, n.pitch, n.velocity] for n in a.track.notes][:20000],
        "downbeats": downbeats(score, d),
        "track": d["track"],
        "tracks": {k: v for k, v in track_summaries(score).items() if k != "source"},
    }
    text = json.dumps(out).encode()
    atomic_write(cache, lambda t: t.write_bytes(text))
    return text


def downbeats(score, d: dict) -> list[float]:
    """Bar starts (s): the recording's tracked downbeats, or the score's time signatures (4/4
    from tick 0 when it has none), up to the end of the song."""
    rec = d.get("recording") or {}
    if rec.get("downbeats"):
        return [float(t) for t in rec["downbeats"]]
    from ..music import TimeSignature

    sigs = [ts for ts in score.time_signatures if ts.numerator > 0 and ts.denominator > 0]
    if not sigs or sigs[0].tick > 0:
        sigs = [TimeSignature(0, 4, 4), *sigs]
    end = max((n.start_tick for t in score.tracks for n in t.notes), default=0)
    out: list[float] = []
    for i, ts in enumerate(sigs):
        bar = max(1, score.ticks_per_beat * 4 * ts.numerator // ts.denominator)
        stop = sigs[i + 1].tick if i + 1 < len(sigs) else end + 1
        out += [score.tempo_map.tick_to_seconds(k) for k in range(ts.tick, stop, bar)]
        if len(out) > 50_000:
            break
    return [round(t, 4) for t in out[:50_000]]


def generate(data: str, body: dict) -> bytes:
    """A performance from a request: ``{robot, mode, song, scenario}`` and any of the mode's
    options by their API names (:mod:`melomotion.modes`: preset, track, tempo,
    beat_track, idle, seed, factor, spacing, blend, overlap); saved under ``performances/``; its
    preview trajectory (the commanded one, as ``simulate`` gives it) in the answer."""
    from ..gestures import expand, load_library, scenario_from_dict
    from ..modes import MODES, option_names, options_for, song_analysis

    if not isinstance(body, dict):
        raise InputError(None, "expected a JSON object")
    data_p = Path(data)
    robot = builtin_robot(body.get("robot"))
    mode = body.get("mode", "dance")
    if mode not in MODES:
        raise InputError(None, f"mode must be dance, scenario or improvise, got {mode!r}")
    opts = options_for(mode, {k: body.get(k) for k in option_names(mode) if k in body})
    song = body.get("song")
    a = song_analysis(song_path(data_p, song), opts, max_notes=MAX_STUDIO_NOTES) if song else None
    if mode == "dance":
        if a is None:
            raise InputError(None, "dance needs a song")
        perf = opts.build(a, robot)
    elif mode == "improvise":
        if a is None:
            raise InputError(None, "improvise needs a song")
        perf = opts.build(a, robot, load_library(None, robot))
    else:
        sc_body = body.get("scenario") or {}
        if not isinstance(sc_body, dict):
            raise InputError(None, "scenario must be an object: {sequence: [...]}")
        sc = scenario_from_dict(
            {"robot": robot.name, "sequence": sc_body.get("sequence")}, source="scenario"
        )
        uses = expand(sc, load_library(None, robot), robot)
        perf = opts.build(uses, robot, a)
    pid = uuid.uuid4().hex[:12]
    src = dict(perf.source)
    if src.get("path"):
        src["path"] = Path(src["path"]).name  # no server paths in what clients see
    from ..performance import Performance

    params = {**perf.parameters, "studio": {"song": song, "request": _request_of(body, mode)}}
    perf = Performance(perf.robot, perf.mode, perf.preset, perf.cues, src, params)
    perf.save(under(data_p, "performances", f"{pid}.json"))
    return json.dumps(preview(perf, pid)).encode()


def _request_of(body: dict, mode: str) -> dict:
    """What a regeneration needs of the request that made a performance (no server paths)."""
    from ..modes import option_names

    keep = {k: body[k] for k in ("robot", "mode", "song", "scenario") if k in body}
    keep.update({k: body[k] for k in option_names(mode) if body.get(k) is not None})
    return keep


def preview(perf, pid: str) -> dict:
    """What the studio shows of a performance: its cues, and the commanded trajectory (as
    ``simulate`` gives it, 30 frames a second) with each cue's landing (late ones flagged)."""
    from ..motion import simulate

    traj = simulate(perf, rate=30.0)
    studio = perf.parameters.get("studio") or {}
    late = [
        {
            "cue": c.cue,
            "lateness_ms": None if c.lateness is None else round(c.lateness * 1e3, 1),
            "status": c.status,
        }
        for c in traj.plan.cues
        if c.status in ("late", "merged")
    ]
    return {
        "id": pid,
        "robot": perf.robot.name,
        "mode": perf.mode,
        "preset": perf.preset,
        "cues": len(perf.cues),
        "cue_list": [c.to_dict() for c in perf.cues],
        "duration_s": perf.duration_s,
        "joints": traj.joints,
        "t": [round(float(x), 4) for x in traj.t],
        "q": [[round(float(v), 3) for v in row] for row in traj.q],
        "plan": traj.plan.summary(),
        "late": late,
        "song": studio.get("song"),
        "edited": bool(perf.parameters.get("edited")),
        "locks": perf.parameters.get("locks") or [],
    }


def perf_preview(data: str, pid: str) -> bytes:
    """The preview of a saved performance (the editor reopens it after a reload)."""
    from ..performance import load_performance

    return json.dumps(preview(load_performance(perf_file(data, pid)), pid)).encode()


def _locks(value) -> list[list[float]]:
    if value is None:
        return []
    if not isinstance(value, list) or len(value) > 1000:
        raise InputError(None, "locks must be a list of [start, end] pairs (seconds)")
    out = []
    for i, pair in enumerate(value):
        if (
            not isinstance(pair, list | tuple)
            or len(pair) != 2
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in pair)
            or not all(math.isfinite(v) for v in pair)
            or not 0 <= pair[0] < pair[1]
        ):
            raise InputError(None, f"lock {i}: expected [start, end] seconds with start < end")
        out.append([float(pair[0]), float(pair[1])])
    return out


def _edited(data: str, pid: str, cues, locks=None):
    """The saved performance ``pid`` with these cues (validated: joints, limits, order)."""
    from ..performance import load_performance, performance_from_dict

    old = load_performance(perf_file(data, pid))
    if not isinstance(cues, list):
        raise InputError(None, "expected {cues: [...]}, the performance's cues")
    if len(cues) > MAX_EDIT_CUES:
        raise InputError(None, f"{len(cues):,} cues; the studio edits up to {MAX_EDIT_CUES:,}")
    doc = old.to_dict()
    doc["cues"] = cues
    params = dict(doc["parameters"])
    params["edited"] = params.get("edited") or any(
        isinstance(c, dict) and (c.get("cause") or {}).get("kind") == "edited" for c in cues
    )
    if locks is not None:
        params["locks"] = locks
    doc["parameters"] = params
    return performance_from_dict(doc, source=f"performance {pid}")


def save_edit(data: str, pid: str, body: dict) -> bytes:
    """Save the editor's cues over performance ``pid``; its new preview in the answer."""
    if not isinstance(body, dict):
        raise InputError(None, "expected a JSON object: {cues: [...]}")
    perf = _edited(data, pid, body.get("cues"), _locks(body.get("locks")))
    perf.save(perf_file(data, pid))
    return json.dumps(preview(perf, pid)).encode()


def regenerate(data: str, pid: str, body: dict) -> bytes:
    """Generate again with the options given (the studio's current ones), keeping the cues of
    performance ``pid`` that lie inside the locked regions (``locks``: [[start, end], ...] s)
    exactly as they are; saved over ``pid``."""
    from ..performance import Performance

    if not isinstance(body, dict):
        raise InputError(None, "expected a JSON object: {locks, cues, options...}")
    locks = _locks(body.get("locks"))
    cur = _edited(data, pid, body["cues"], locks) if "cues" in body else None
    if cur is None:
        from ..performance import load_performance

        cur = load_performance(perf_file(data, pid))
    req = {k: v for k, v in body.items() if k not in ("locks", "cues")}
    fresh = json.loads(generate(data, req))
    new = load_show(data, fresh["id"])
    perf_file(data, fresh["id"]).unlink()
    if new.robot.name != cur.robot.name:
        raise InputError(None, "regenerate with the same robot (the locked cues are its poses)")

    def locked(t: float) -> bool:
        return any(a <= t <= b for a, b in locks)

    cues = sorted(
        [c for c in new.cues if not locked(c.t)] + [c for c in cur.cues if locked(c.t)],
        key=lambda c: c.t,
    )
    params = {**new.parameters, "locks": locks, "edited": bool(cur.parameters.get("edited"))}
    perf = Performance(new.robot, new.mode, new.preset, tuple(cues), new.source, params)
    perf.save(perf_file(data, pid))
    return json.dumps(preview(perf, pid)).encode()


def waveform(data: str, name: str, buckets: int) -> bytes:
    """The song's waveform for the editor's music lane: ``buckets`` (min, max) pairs over the
    audio a listener hears (the recording, or the MIDI/MusE song as synthesised)."""
    import numpy as np
    import soundfile as sf

    if isinstance(buckets, bool) or not isinstance(buckets, int) or not 10 <= buckets <= 40000:
        raise InputError(None, f"buckets must be a whole number 10..40000, got {buckets!r}")
    data_p = Path(data)
    src = song_path(data_p, name)
    cache = under(data_p, "cache", f"{safe_name(name)}.{_sha(src)}.wave{buckets}.json")
    if cache.is_file():
        return cache.read_bytes()
    wav = song_wav(data, name)
    y, sr = sf.read(wav, dtype="float32", always_2d=True)
    y = y.mean(axis=1)
    n = len(y)
    edges = np.linspace(0, n, buckets + 1).astype(int)
    lo = np.zeros(buckets, np.float32)
    hi = np.zeros(buckets, np.float32)
    for i in range(buckets):
        seg = y[edges[i] : max(edges[i + 1], edges[i] + 1)]
        if len(seg):
            lo[i], hi[i] = float(seg.min()), float(seg.max())
    peak = float(max(np.abs(lo).max(initial=0), np.abs(hi).max(initial=0))) or 1.0
    out = {
        "name": name,
        "duration_s": n / sr,
        "buckets": buckets,
        "min": [round(float(v) / peak, 3) for v in lo],
        "max": [round(float(v) / peak, 3) for v in hi],
    }
    text = json.dumps(out).encode()
    atomic_write(cache, lambda t: t.write_bytes(text))
    return text


def options() -> bytes:
    """Every mode's generation options by their API names, with their defaults (the studio's
    option fields, the same names and defaults as the command line's)."""
    from dataclasses import MISSING, fields

    from ..modes import OPTIONS

    out = {}
    for mode, cls in OPTIONS.items():
        out[mode] = {f.name: (None if f.default is MISSING else f.default) for f in fields(cls)}
    return json.dumps(out).encode()


def check_scenario(body: dict, fname: str) -> dict:
    from ..gestures import expand, load_library, scenario_from_dict

    if not isinstance(body, dict):
        raise InputError(None, "the scenario must be an object: {robot, sequence}")
    data = {"robot": body.get("robot"), "sequence": body.get("sequence")}
    robot = builtin_robot(data["robot"])
    sc = scenario_from_dict(data, source=fname)
    lib = load_library(None, robot)
    for i, use in enumerate(sc.sequence):
        if use.gesture not in lib.gestures:
            raise InputError(None, f"unknown gesture {use.gesture!r} (item {i})")
    expand(sc, lib, robot)
    return data


def save_scenario(data: str, name: str, body: dict) -> bytes:
    import yaml

    fname = safe_name(name) + ".yaml"
    doc = check_scenario(body, fname)
    atomic_write_text(under(Path(data), "scenarios", fname), yaml.safe_dump(doc, sort_keys=False))
    return json.dumps({"saved": name}).encode()


def load_scenario_file(data: str, name: str) -> bytes:
    """A saved scenario, read through the checked YAML loader (no aliases, size-capped)."""
    from .._yaml import load_yaml_with_lines

    p = under(Path(data), "scenarios", safe_name(name) + ".yaml")
    if not p.is_file():
        raise InputError(None, f"scenario {name!r} not found")
    doc, _ = load_yaml_with_lines(p)
    return json.dumps(doc).encode()


def song_wav(data: str, name: str) -> str:
    from ..music.synth import song_audio
    from ..render.video import _write_wav

    data_p = Path(data)
    src = song_path(data_p, name)
    out = under(data_p, "cache", f"{safe_name(name)}.{_sha(src)}.wav")
    if not out.is_file():
        samples, sr, _ = song_audio(src)
        atomic_write(out, lambda t: _write_wav(t, samples, sr, len(samples) / sr))
    return str(out)


def perf_file(data: str, pid: str) -> Path:
    if not isinstance(pid, str) or not re.fullmatch(r"[a-f0-9]{12}", pid):
        raise InputError(None, f"bad performance id {pid!r}")
    p = under(Path(data), "performances", f"{pid}.json")
    if not p.is_file():
        raise InputError(None, f"performance {pid} not found")
    return p


def perf_csv(data: str, pid: str) -> bytes:
    from ..performance import load_performance
    from ..render import write_export

    return write_export(load_performance(perf_file(data, pid)), None, fmt="csv").encode()


def perf_mp4(data: str, pid: str, renderer: str) -> str:
    from ..performance import load_performance
    from ..render.video import render_video

    if renderer not in ("auto", "mujoco", "2d"):
        raise InputError(None, f"renderer must be auto, mujoco or 2d, got {renderer!r}")
    data_p = Path(data)
    perf = load_performance(perf_file(data, pid))
    out = under(data_p, "cache", f"{pid}.mp4")
    if not out.is_file():
        song = perf.source.get("path")
        audio = None
        if song:
            try:
                audio = song_path(data_p, Path(song).name)
            except InputError:
                audio = None
        render_video(perf, out, audio=audio, size=(480, 368), fps=24, renderer=renderer)
    return str(out)


def load_show(data: str, pid: str):
    """A saved performance: the one to play (a show runs in the server's show process), or one
    to read back (a regeneration's fresh take)."""
    from ..performance import load_performance

    return load_performance(perf_file(data, pid))


def play_show(data: str, pid: str, driver: str, port, baud, stop, conn) -> None:
    """A show in a process of its own (the studio's show process): plan, open, dispatch under
    the real-time scheduler, home; progress and the outcome go back through ``conn``. ``stop``
    (a process-shared event) ends it the way Ctrl-C does: the robot goes home slowly."""
    from ..drivers import get_driver
    from ..show import ShowError, plan_show, run_show

    try:
        perf = load_show(data, pid)
        cls = get_driver(driver)

        def make():
            return cls(perf.robot, port, baud=baud)

        plan = plan_show(perf, make)
        last = [0.0]

        def progress(log, k):
            import time

            now = time.monotonic()
            if now - last[0] >= 0.1 or k + 1 == len(plan.dispatches):
                last[0] = now
                conn.send({"state": "playing", "sent": log.sent})

        log = run_show(perf, make, progress=progress, stop=stop, plan=plan)
        conn.send({"state": "done", "sent": log.sent, "priority": log.priority, **log.stats()})
    except ShowError as exc:
        conn.send({"state": "stopped", "reason": str(exc)})
    except Exception as exc:  # noqa: BLE001 - reported to the studio, one line
        conn.send({"state": "failed", "reason": f"{type(exc).__name__}: {exc}".splitlines()[0]})
    finally:
        conn.close()
