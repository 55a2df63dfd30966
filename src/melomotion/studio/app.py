"""The studio's HTTP API (FastAPI) and its single-page front end (``static/``, no build step).

Everything the studio writes lives under one data folder (``songs/``, ``scenarios/``,
``performances/``, ``cache/``); file names from clients are checked against a strict pattern, so a
name like ``../../etc/passwd`` is a 400, and every write is atomic. Bound to 127.0.0.1 by default;
on another host every request must carry the token printed at start-up (header ``X-Studio-Token``
or ``?token=``).

Like :mod:`melomotion.cli`, this module wires the stages together.
"""

import json
import re
import secrets
import threading
import uuid
from pathlib import Path
from typing import Any

from .._io import atomic_write, atomic_write_text
from ..errors import InputError, MelomotionError

NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_. -]{0,80}$")
MAX_UPLOAD = 20 * 1024 * 1024
STATIC = Path(__file__).parent / "static"
SIM_DIR = Path(__file__).resolve().parent.parent / "sim"


def safe_name(name: str, suffixes: tuple[str, ...] | None = None) -> str:
    """A client-given file name, or InputError: no path parts, no '..', a known suffix."""
    base = name.strip()
    if not NAME.match(base) or ".." in base or "/" in base or "\\" in base:
        raise InputError(None, f"bad file name {name!r}: letters, digits, '_', '-', '.', ' ' only")
    if suffixes and not base.lower().endswith(suffixes):
        raise InputError(None, f"bad file name {name!r}: expected {', '.join(suffixes)}")
    return base


def robot_model(name: str) -> dict:
    """The robot's MuJoCo model as a JSON tree of bodies, joints and geoms for the 3D view."""
    import xml.etree.ElementTree as ET

    path = SIM_DIR / name / "robot.xml"
    if not path.is_file():
        return {}
    root = ET.parse(path).getroot()
    defaults: dict[str, dict] = {}
    for d in root.iter("default"):
        cls = d.get("class")
        g = d.find("geom")
        if cls and g is not None:
            defaults[cls] = dict(g.attrib)

    def nums(s, n=None):
        v = [float(x) for x in (s or "").split()]
        return v if n is None or len(v) == n else v

    def body(el):
        out = {
            "name": el.get("name"),
            "pos": nums(el.get("pos", "0 0 0")),
            "quat": nums(el.get("quat", "1 0 0 0")),
            "joints": [],
            "geoms": [],
            "children": [],
        }
        for j in el.findall("joint"):
            out["joints"].append({"name": j.get("name"), "axis": nums(j.get("axis", "0 0 1"))})
        for g in el.findall("geom"):
            attrs = {**defaults.get(g.get("class", ""), {}), **g.attrib}
            out["geoms"].append(
                {k: attrs.get(k) for k in ("type", "size", "pos", "fromto", "rgba", "quat")}
            )
        for c in el.findall("body"):
            out["children"].append(body(c))
        return out

    world = root.find("worldbody")
    return {"bodies": [body(b) for b in world.findall("body")]}


class Studio:
    """The studio's state: its data folder and the one show that may be running."""

    def __init__(self, data_dir: str | Path):
        self.data = Path(data_dir).resolve()
        for sub in ("songs", "scenarios", "performances", "cache"):
            (self.data / sub).mkdir(parents=True, exist_ok=True)
        self.show_thread: threading.Thread | None = None
        self.show_stop = threading.Event()
        self.show_status: dict[str, Any] = {"state": "idle"}

    def path(self, sub: str, name: str) -> Path:
        p = (self.data / sub / name).resolve()
        if self.data / sub not in p.parents:
            raise InputError(None, f"bad file name {name!r}")
        return p


def create_app(data_dir: str | Path, *, token: str | None = None):
    """The FastAPI app of a studio whose files live in ``data_dir``."""
    from fastapi import FastAPI, File, Request, UploadFile
    from fastapi.responses import FileResponse, JSONResponse, PlainTextResponse, Response
    from fastapi.staticfiles import StaticFiles

    studio = Studio(data_dir)
    app = FastAPI(title="melomotion studio", docs_url="/api/docs", openapi_url="/api/openapi.json")
    app.state.studio = studio

    @app.middleware("http")
    async def check_token(request: Request, call_next):
        if token is not None:
            given = request.headers.get("x-studio-token") or request.query_params.get("token")
            if not given or not secrets.compare_digest(given, token):
                return JSONResponse({"error": "missing or wrong studio token"}, status_code=401)
        return await call_next(request)

    @app.exception_handler(MelomotionError)
    async def melomotion_error(request: Request, exc: MelomotionError):
        status = 404 if "not found" in str(exc) else 400
        return JSONResponse({"error": str(exc)}, status_code=status)

    # ---- library ------------------------------------------------------------------------------
    @app.get("/api/robots")
    def robots():
        from ..robots import builtin_robots, load_robot

        out = []
        for name in builtin_robots():
            r = load_robot(name)
            out.append(
                {
                    "name": r.name,
                    "description": r.description,
                    "joints": [
                        {
                            "name": j.name,
                            "group": j.group,
                            "min": j.min,
                            "max": j.max,
                            "home": j.home,
                        }
                        for j in r.joints
                    ],
                }
            )
        return out

    @app.get("/api/robots/{name}/model")
    def model(name: str):
        from ..robots import load_robot

        load_robot(safe_name(name))
        return robot_model(name)

    @app.get("/api/robots/{name}/gestures")
    def gestures(name: str):
        from ..gestures import load_library
        from ..robots import load_robot

        r = load_robot(safe_name(name))
        lib = load_library(None, r)
        return [
            {
                "name": g.name,
                "category": g.category,
                "strokes": g.n_strokes,
                "description": g.description,
                "poses": g.poses(r.home),
            }
            for g in lib.gestures.values()
        ]

    # ---- scenarios ----------------------------------------------------------------------------
    @app.get("/api/scenarios")
    def scenarios():
        return sorted(p.stem for p in (studio.data / "scenarios").glob("*.yaml"))

    @app.get("/api/scenarios/{name}")
    def get_scenario(name: str):
        import yaml

        p = studio.path("scenarios", safe_name(name) + ".yaml")
        if not p.is_file():
            raise InputError(None, f"scenario {name!r} not found")
        return yaml.safe_load(p.read_text())

    @app.put("/api/scenarios/{name}")
    async def put_scenario(name: str, request: Request):
        import yaml

        from ..gestures import expand, load_library, scenario_from_dict
        from ..robots import load_robot

        fname = safe_name(name) + ".yaml"
        try:
            body = await request.json()
        except (json.JSONDecodeError, UnicodeDecodeError):
            raise InputError(None, "the scenario must be JSON: {robot, sequence}") from None
        if not isinstance(body, dict):
            raise InputError(None, "the scenario must be an object: {robot, sequence}")
        data = {"robot": body.get("robot"), "sequence": body.get("sequence")}
        robot = load_robot(str(data["robot"] or ""))
        sc = scenario_from_dict(data, source=fname)
        lib = load_library(None, robot)
        for i, use in enumerate(sc.sequence):
            if use.gesture not in lib.gestures:
                return JSONResponse(
                    {"error": f"unknown gesture {use.gesture!r}", "item": i}, status_code=422
                )
        expand(sc, lib, robot)
        atomic_write_text(studio.path("scenarios", fname), yaml.safe_dump(data, sort_keys=False))
        return {"saved": name}

    # ---- songs --------------------------------------------------------------------------------
    @app.get("/api/songs")
    def songs():
        return sorted(p.name for p in (studio.data / "songs").iterdir() if p.is_file())

    @app.post("/api/songs")
    async def upload(file: UploadFile = File(...)):  # noqa: B008 - FastAPI declares uploads so
        from ..music import AUDIO_SUFFIXES, MIDI_SUFFIXES, MUSE_SUFFIXES, read_song

        name = safe_name(file.filename or "", MIDI_SUFFIXES + MUSE_SUFFIXES + AUDIO_SUFFIXES)
        data = await file.read(MAX_UPLOAD + 1)
        if len(data) > MAX_UPLOAD:
            return JSONResponse(
                {"error": f"file too large (limit {MAX_UPLOAD // 2**20} MB)"}, status_code=413
            )
        target = studio.path("songs", name)
        tmp = studio.path("cache", f"upload-{uuid.uuid4().hex}{Path(name).suffix}")
        tmp.write_bytes(data)
        try:
            read_song(tmp)  # a song, or a clear 400
        except MelomotionError as exc:
            raise InputError(name, str(exc).split(": ", 1)[-1]) from None
        finally:
            tmp.unlink(missing_ok=True)
        atomic_write(target, lambda t: t.write_bytes(data))
        return {"name": name, **song_summary(studio, name)}

    @app.get("/api/songs/{name}/analysis")
    def analysis(name: str):
        return song_summary(studio, safe_name(name))

    @app.get("/api/songs/{name}/audio")
    def audio(name: str):
        p = song_wav(studio, safe_name(name))
        return FileResponse(p, media_type="audio/wav")

    # ---- performances -------------------------------------------------------------------------
    @app.post("/api/performances")
    async def generate(request: Request):
        body = await request.json()
        return make_performance(studio, body)

    @app.get("/api/performances/{pid}")
    def get_perf(pid: str):
        return json.loads(perf_path(studio, pid).read_text())

    @app.get("/api/performances/{pid}/csv")
    def get_csv(pid: str):
        from ..choreography import load_performance
        from ..render import write_export

        text = write_export(load_performance(perf_path(studio, pid)), None, fmt="csv")
        return PlainTextResponse(
            text,
            media_type="text/csv",
            headers={"Content-Disposition": f'attachment; filename="{pid}.csv"'},
        )

    @app.get("/api/performances/{pid}/mp4")
    def get_mp4(pid: str, renderer: str = "auto"):
        from ..choreography import load_performance
        from ..render.video import render_video

        perf = load_performance(perf_path(studio, pid))
        out = studio.path("cache", f"{pid}.mp4")
        if not out.is_file():
            song = perf.source.get("path")
            render_video(
                perf,
                out,
                audio=song if song and Path(song).is_file() else None,
                size=(480, 368),
                fps=24,
                renderer=renderer,
            )
        return FileResponse(out, media_type="video/mp4", filename=f"{pid}.mp4")

    # ---- perform ------------------------------------------------------------------------------
    @app.post("/api/performances/{pid}/play")
    async def play(pid: str, request: Request):
        body = await request.json()
        return start_show(studio, pid, body)

    @app.post("/api/show/stop")
    def stop():
        studio.show_stop.set()
        t = studio.show_thread
        if t is not None:
            t.join(timeout=5)
        return studio.show_status

    @app.get("/api/show")
    def show():
        return studio.show_status

    @app.get("/")
    def index():
        return FileResponse(STATIC / "index.html")

    @app.get("/favicon.ico")
    def favicon():
        return Response(status_code=204)

    app.mount("/static", StaticFiles(directory=STATIC), name="static")
    return app


def perf_path(studio: Studio, pid: str) -> Path:
    if not re.fullmatch(r"[a-f0-9]{12}", pid):
        raise InputError(None, f"bad performance id {pid!r}")
    p = studio.path("performances", f"{pid}.json")
    if not p.is_file():
        raise InputError(None, f"performance {pid} not found")
    return p


def song_summary(studio: Studio, name: str) -> dict:
    from ..analysis import analyze
    from ..music import read_song
    from ..music.tracks import track_summaries

    p = studio.path("songs", name)
    if not p.is_file():
        raise InputError(None, f"song {name!r} not found")
    score = read_song(p)
    a = analyze(score)
    d = a.to_dict()
    notes = [
        [n.start_s, n.duration_s, n.pitch, n.velocity] for t in a.score.tracks for n in t.notes
    ][:20000]
    return {
        "duration_s": d["duration_s"],
        "tempo": d["tempo"]["bpm"],
        "key": d["key"],
        "beats": [b["t"] for b in d["beats"]],
        "onsets": d["onsets"],
        "phrases": [[p_["start_s"], p_["end_s"]] for p_ in d["phrases"]],
        "rests": [[r["start_s"], r["end_s"]] for r in d["rests"]],
        "notes": notes,
        "track": d["track"],
        "tracks": {k: v for k, v in track_summaries(score).items() if k != "source"},
    }


def song_wav(studio: Studio, name: str) -> Path:
    from ..render.video import _write_wav
    from ..show.audio import song_audio

    src = studio.path("songs", name)
    if not src.is_file():
        raise InputError(None, f"song {name!r} not found")
    out = studio.path("cache", f"{name}.wav")
    if not out.is_file() or out.stat().st_mtime < src.stat().st_mtime:
        samples, sr, _ = song_audio(src)
        atomic_write(out, lambda t: _write_wav(t, samples, sr, len(samples) / sr))
    return out


def make_performance(studio: Studio, body: dict) -> dict:
    from ..analysis import analyze
    from ..choreography import dance, improvise, scenario
    from ..gestures import expand, load_library, scenario_from_dict
    from ..motion import simulate
    from ..music import read_song
    from ..robots import load_robot

    if not isinstance(body, dict):
        raise InputError(None, "expected a JSON object")
    robot = load_robot(str(body.get("robot", "")))
    mode = body.get("mode", "dance")
    song = body.get("song")
    a = None
    if song:
        p = studio.path("songs", safe_name(str(song)))
        if not p.is_file():
            raise InputError(None, f"song {song!r} not found")
        a = analyze(read_song(p))
    preset = str(body.get("preset", "expressive"))
    if mode == "dance":
        if a is None:
            raise InputError(None, "dance needs a song")
        perf = dance(a, robot, preset=preset)
    elif mode == "improvise":
        if a is None:
            raise InputError(None, "improvise needs a song")
        perf = improvise(
            a, robot, load_library(None, robot), seed=int(body.get("seed", 0)), preset=preset
        )
    elif mode == "scenario":
        sc_body = body.get("scenario") or {}
        sc = scenario_from_dict(
            {"robot": robot.name, "sequence": sc_body.get("sequence")}, source="scenario"
        )
        uses = expand(sc, load_library(None, robot), robot)
        perf = scenario(
            uses,
            robot,
            a,
            factor=float(body.get("factor", 0.1)),
            blend=str(body.get("blend", "none")),
            preset=preset,
        )
    else:
        raise InputError(None, f"mode must be dance, scenario or improvise, got {mode!r}")
    pid = uuid.uuid4().hex[:12]
    perf.save(studio.path("performances", f"{pid}.json"))
    traj = simulate(perf, rate=30.0)
    return {
        "id": pid,
        "robot": robot.name,
        "mode": perf.mode,
        "preset": perf.preset,
        "cues": len(perf.cues),
        "duration_s": perf.duration_s,
        "joints": traj.joints,
        "t": [round(float(x), 4) for x in traj.t],
        "q": [[round(float(v), 3) for v in row] for row in traj.q],
        "song": song,
    }


def start_show(studio: Studio, pid: str, body: dict) -> dict:
    from ..choreography import load_performance
    from ..drivers import get_driver
    from ..show import ShowError, run_show

    if studio.show_thread is not None and studio.show_thread.is_alive():
        raise InputError(None, "a show is already running; stop it first")
    perf = load_performance(perf_path(studio, pid))
    name = str(body.get("driver", "sim"))
    cls = get_driver(name)
    port = body.get("port") or None
    baud = body.get("baud") or None

    def make():
        return cls(perf.robot, port, baud=baud)

    make()  # a missing calibration is a 400 now, not a failed thread later
    studio.show_stop.clear()
    studio.show_status = {"state": "playing", "performance": pid, "driver": name, "sent": 0}

    def progress(log, k):
        studio.show_status["sent"] = log.sent

    def run():
        try:
            log = run_show(perf, make, progress=progress, stop=studio.show_stop)
            studio.show_status = {
                "state": "done",
                "performance": pid,
                "sent": log.sent,
                **log.stats(),
            }
        except ShowError as exc:
            studio.show_status = {"state": "stopped", "performance": pid, "reason": str(exc)}
        except Exception as exc:  # noqa: BLE001 - report, never kill the server
            studio.show_status = {"state": "failed", "performance": pid, "reason": str(exc)}

    studio.show_thread = threading.Thread(target=run, daemon=True)
    studio.show_thread.start()
    return studio.show_status
