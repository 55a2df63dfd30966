"""The studio's HTTP API (FastAPI) and its single-page front end (``static/``, no build step).

Security model (the studio drives real servos, so these are safety rules):

- **Every request is authenticated**, on loopback too: a per-run token, printed in the start-up
  URL; opening that URL sets it as a cookie (``HttpOnly``, ``SameSite=Strict``), and programs may
  send it as ``X-Studio-Token``. The page, its scripts and styles are public; ``/api`` is not.
- **Host and Origin are checked** against the address the studio serves (DNS rebinding and
  cross-site requests are refused), JSON is accepted only as ``application/json`` (no
  cross-origin "simple" requests), and every answer carries a content security policy with
  ``frame-ancestors 'none'``.
- **STOP and the show status never wait**: they run on the event loop and only set an event and
  read a dict; all CPU work (reading, analysing, generating, simulating, rendering) runs in
  child processes (:mod:`.jobs`), a few at a time, stopped when the client goes away or after a
  time limit; a show's dispatch runs in its own real-time thread and shares no GIL with them.
- **Costs are bounded before work starts** (:mod:`melomotion.limits`): uploads are streamed and
  stopped at the limit, JSON bodies are size- and depth-limited, songs and scenes have length
  limits; analyses are cached per song.
- **A serial port is a device** (``/dev/...``, a character device), never a pyserial URL; the
  list of this machine's ports is offered. Robots are the built-in ones by name, never a path.
- Every bad request is a 4xx with a one-line message, and no answer names a server path.

Everything the studio writes lives under one data folder (``songs/``, ``scenarios/``,
``performances/``, ``cache/``); file names are checked against a strict pattern and every write
is atomic. Like :mod:`melomotion.cli`, this module wires the stages together.
"""

import asyncio
import json
import os
import secrets
import threading
import uuid
from pathlib import Path
from typing import Any

from ..errors import InputError, MelomotionError
from ..limits import MAX_EDIT_BYTES, MAX_JSON_BYTES, MAX_JSON_DEPTH, MAX_UPLOAD_BYTES
from .work import builtin_robot, safe_name, under

MAX_UPLOAD = MAX_UPLOAD_BYTES
STATIC = Path(__file__).parent / "static"
SIM_DIR = Path(__file__).resolve().parent.parent / "sim"
COOKIE = "melomotion_token"
CSP = (
    "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; "
    "media-src 'self' blob:; connect-src 'self'; object-src 'none'; base-uri 'none'; "
    "form-action 'self'; frame-ancestors 'none'"
)
UNSAFE = ("POST", "PUT", "PATCH", "DELETE")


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
    """The studio's state: its data folder, its jobs and the one show that may be running."""

    def __init__(self, data_dir: str | Path, workers: int = 2):
        from .jobs import JobRunner

        self.data = Path(data_dir).resolve()
        for sub in ("songs", "scenarios", "performances", "cache"):
            (self.data / sub).mkdir(parents=True, exist_ok=True)
        self.jobs = JobRunner(workers=workers)
        self.show_thread: threading.Thread | None = None
        self.show_stop = threading.Event()  # replaced by a process-shared event per show
        self.show_status: dict[str, Any] = {"state": "idle"}
        self.drive = None  # the live-drive session (.drive.DriveSession), when one is open
        self.listen = None  # the Listen panel's session (.drive.ListenSession)

    def driving(self) -> bool:
        return self.drive is not None and not self.drive.closed

    def listening(self) -> bool:
        return self.listen is not None and not self.listen.closed

    def path(self, sub: str, name: str) -> Path:
        return under(self.data, sub, name)


def _depth_ok(doc, limit: int) -> bool:
    stack = [(doc, 0)]
    while stack:
        node, d = stack.pop()
        if d > limit:
            return False
        if isinstance(node, dict):
            stack.extend((v, d + 1) for v in node.values())
        elif isinstance(node, list):
            stack.extend((v, d + 1) for v in node)
    return True


async def read_limited(request, limit: int) -> bytes:
    """The request body, read as it streams in and refused (413) at ``limit`` bytes."""
    length = request.headers.get("content-length")
    if length is not None:
        try:
            if int(length) > limit:
                raise HTTPProblem(413, f"request too large (limit {limit // 1024} KiB)")
        except ValueError:
            raise HTTPProblem(400, "bad Content-Length") from None
    body = bytearray()
    async for chunk in request.stream():
        body += chunk
        if len(body) > limit:
            raise HTTPProblem(413, f"request too large (limit {limit // 1024} KiB)")
    return bytes(body)


async def read_json(request, limit: int = MAX_JSON_BYTES) -> Any:
    """A JSON request body: ``application/json`` only, size- and depth-limited, or a 4xx."""
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype != "application/json":
        raise HTTPProblem(415, "send JSON with Content-Type: application/json")
    raw = await read_limited(request, limit)
    try:
        doc = json.loads(raw)
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise HTTPProblem(400, "the body is not valid JSON") from None
    except RecursionError:
        raise HTTPProblem(400, "the JSON is nested too deeply") from None
    if not _depth_ok(doc, MAX_JSON_DEPTH):
        raise HTTPProblem(400, f"the JSON is nested more than {MAX_JSON_DEPTH} levels deep")
    return doc


class HTTPProblem(Exception):
    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status
        self.message = message


def create_app(  # noqa: C901 - the routes are closures over the app state; each is small
    data_dir: str | Path,
    *,
    token: str | None = None,
    hosts: list[str] | None = None,
    workers: int = 2,
):
    """The FastAPI app of a studio whose files live in ``data_dir``.

    ``token``: the per-run secret every ``/api`` request must carry (a fresh one when not
    given, in ``app.state.token``). ``hosts``: the ``host:port`` names the studio answers to
    (its bind address; default the loopback names on any port, for tests).
    """
    from fastapi import FastAPI, Request
    from fastapi.exceptions import RequestValidationError
    from fastapi.responses import FileResponse, JSONResponse, Response
    from fastapi.staticfiles import StaticFiles
    from starlette.exceptions import HTTPException as StarletteHTTPException

    from . import work
    from .jobs import JobError

    token = token or secrets.token_urlsafe(24)
    token_b = token.encode()
    studio = Studio(data_dir, workers=workers)
    app = FastAPI(title="melomotion studio", docs_url=None, redoc_url=None, openapi_url=None)
    app.state.studio = studio
    app.state.token = token
    data = str(studio.data)

    def host_ok(host: str) -> bool:
        if hosts is not None:
            return host.lower() in {h.lower() for h in hosts}
        name = host.rsplit(":", 1)[0] if not host.startswith("[") else host.split("]")[0] + "]"
        return name.lower() in ("127.0.0.1", "localhost", "[::1]", "testserver")

    def authorised(request: Request) -> bool:
        given = request.headers.get("x-studio-token") or request.cookies.get(COOKIE) or ""
        return secrets.compare_digest(given.encode("utf-8", "replace"), token_b)

    def problem(status: int, message: str):
        return JSONResponse({"error": " ".join(str(message).split())}, status_code=status)

    @app.middleware("http")
    async def guard(request: Request, call_next):
        host = request.headers.get("host", "")
        if not host_ok(host):
            resp = problem(400, f"this studio does not answer to Host {host!r}")
        else:
            path = request.url.path
            origin = request.headers.get("origin")
            fetch_site = request.headers.get("sec-fetch-site", "")
            if request.method in UNSAFE and (
                (origin is not None and origin not in (f"http://{host}", f"https://{host}"))
                or fetch_site == "cross-site"
            ):
                resp = problem(403, "cross-origin requests are refused")
            elif path.startswith("/api/") and not authorised(request):
                resp = problem(
                    401,
                    "missing or wrong studio token: open the URL printed by 'melomotion studio'",
                )
            else:
                try:
                    resp = await call_next(request)
                except HTTPProblem as exc:
                    resp = problem(exc.status, exc.message)
        resp.headers["Content-Security-Policy"] = CSP
        resp.headers["X-Frame-Options"] = "DENY"
        resp.headers["X-Content-Type-Options"] = "nosniff"
        resp.headers["Referrer-Policy"] = "no-referrer"
        resp.headers["Cross-Origin-Resource-Policy"] = "same-origin"
        if request.url.path.startswith("/api/"):
            resp.headers["Cache-Control"] = "no-store"
        return resp

    @app.exception_handler(HTTPProblem)
    async def _problem(request: Request, exc: HTTPProblem):
        return problem(exc.status, exc.message)

    @app.exception_handler(JobError)
    async def _job(request: Request, exc: JobError):
        return problem(exc.status if exc.status != 499 else 400, exc.problem)

    @app.exception_handler(MelomotionError)
    async def _melomotion(request: Request, exc: MelomotionError):
        return problem(404 if "not found" in str(exc) else 400, str(exc))

    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError):
        first = exc.errors()[0] if exc.errors() else {}
        where = ".".join(str(x) for x in first.get("loc", ()))
        return problem(422, f"{where}: {first.get('msg', 'invalid request')}")

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException):
        return problem(exc.status_code, exc.detail)

    @app.exception_handler(Exception)
    async def _fault(request: Request, exc: Exception):  # pragma: no cover - a bug, said in a line
        return problem(500, f"internal error: {type(exc).__name__}")

    async def job(name: str, *args, request=None):
        return await studio.jobs.run(name, *args, request=request)

    def json_bytes(b: bytes):
        return Response(b, media_type="application/json")

    # ---- library ------------------------------------------------------------------------------
    @app.get("/api/robots")
    async def robots():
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
                            "max_speed_dps": j.max_speed_dps,
                        }
                        for j in r.joints
                    ],
                }
            )
        return out

    @app.get("/api/robots/{name}/model")
    async def model(name: str):
        builtin_robot(name)
        return robot_model(name)

    @app.get("/api/robots/{name}/gestures")
    async def gestures(name: str):
        from ..gestures import load_library

        r = builtin_robot(name)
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

    @app.get("/api/ports")
    async def ports():
        from ..drivers import list_ports

        return list_ports()

    # ---- scenarios ----------------------------------------------------------------------------
    @app.get("/api/scenarios")
    async def scenarios():
        return sorted(p.stem for p in (studio.data / "scenarios").glob("*.yaml"))

    @app.get("/api/scenarios/{name}")
    async def get_scenario(name: str, request: Request):
        return json_bytes(await job("load_scenario_file", data, name, request=request))

    @app.put("/api/scenarios/{name}")
    async def put_scenario(name: str, request: Request):
        body = await read_json(request)
        safe_name(name)
        return json_bytes(await job("save_scenario", data, name, body, request=request))

    # ---- songs --------------------------------------------------------------------------------
    @app.get("/api/songs")
    async def songs():
        mine = sorted(p.name for p in (studio.data / "songs").iterdir() if p.is_file())
        return mine + [b for b in work.bundled_songs() if b not in mine]

    @app.post("/api/songs")
    async def upload(request: Request, name: str = ""):
        from ..music import AUDIO_SUFFIXES, MIDI_SUFFIXES, MUSE_SUFFIXES

        fname = safe_name(name, MIDI_SUFFIXES + MUSE_SUFFIXES + AUDIO_SUFFIXES)
        ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if ctype != "application/octet-stream":
            raise HTTPProblem(415, "send the song's bytes as application/octet-stream")
        tmp = studio.path("cache", f"upload-{uuid.uuid4().hex}{Path(fname).suffix}")
        try:
            raw = await read_limited(request, MAX_UPLOAD)
            await asyncio.to_thread(tmp.write_bytes, raw)
            return json_bytes(await job("check_upload", data, str(tmp), fname, request=request))
        finally:
            tmp.unlink(missing_ok=True)

    @app.get("/api/songs/{name}/analysis")
    async def analysis(name: str, request: Request):
        return json_bytes(await job("summary", data, name, request=request))

    @app.get("/api/songs/{name}/audio")
    async def audio(name: str, request: Request):
        p = await job("song_wav", data, name, request=request)
        return FileResponse(p, media_type="audio/wav")

    # ---- performances -------------------------------------------------------------------------
    @app.post("/api/performances")
    async def generate(request: Request):
        body = await read_json(request)
        return json_bytes(await job("generate", data, body, request=request))

    @app.get("/api/performances/{pid}")
    async def get_perf(pid: str):
        return FileResponse(work.perf_file(data, pid), media_type="application/json")

    @app.get("/api/performances/{pid}/csv")
    async def get_csv(pid: str, request: Request):
        text = await job("perf_csv", data, pid, request=request)
        return Response(
            text,
            media_type="text/csv",
            headers={"Content-Disposition": f'attachment; filename="{pid}.csv"'},
        )

    @app.get("/api/performances/{pid}/mp4")
    async def get_mp4(pid: str, request: Request, renderer: str = "auto"):
        out = await job("perf_mp4", data, pid, renderer, request=request)
        return FileResponse(out, media_type="video/mp4", filename=f"{pid}.mp4")

    @app.get("/api/performances/{pid}/preview")
    async def get_preview(pid: str, request: Request):
        return json_bytes(await job("perf_preview", data, pid, request=request))

    @app.put("/api/performances/{pid}")
    async def put_perf(pid: str, request: Request):
        body = await read_json(request, MAX_EDIT_BYTES)
        work.perf_file(data, pid)
        return json_bytes(await job("save_edit", data, pid, body, request=request))

    @app.post("/api/performances/{pid}/regenerate")
    async def regenerate(pid: str, request: Request):
        body = await read_json(request, MAX_EDIT_BYTES)
        work.perf_file(data, pid)
        return json_bytes(await job("regenerate", data, pid, body, request=request))

    @app.get("/api/options")
    async def options():
        return json_bytes(work.options())

    @app.get("/api/songs/{name}/waveform")
    async def waveform(name: str, request: Request, buckets: int = 4000):
        return json_bytes(await job("waveform", data, name, buckets, request=request))

    # ---- live drive ---------------------------------------------------------------------------
    @app.post("/api/drive")
    async def drive_start(request: Request):
        body = await read_json(request)
        return await asyncio.to_thread(start_drive, studio, body)

    @app.post("/api/drive/pose")
    async def drive_pose(request: Request):
        body = await read_json(request)
        if not studio.driving():
            raise HTTPProblem(409, "no drive session: connect first")
        pose = body.get("pose") if isinstance(body, dict) else None
        return await asyncio.to_thread(studio.drive.move, pose)

    @app.get("/api/drive")
    async def drive_status():
        if studio.drive is None:
            return {"state": "idle"}
        return await asyncio.to_thread(studio.drive.report)

    @app.post("/api/listen")
    async def listen_start(request: Request):
        body = await read_json(request)
        wav = None
        source = body.get("input", "song") if isinstance(body, dict) else "song"
        if source not in ("song", "device"):
            raise InputError(None, f"input is 'song' or 'device', not {source!r:.60}")
        if source == "song":
            wav = await job("song_wav", data, body.get("song") if isinstance(body, dict) else None)
        return await asyncio.to_thread(start_listen, studio, body, wav)

    @app.get("/api/inputs")
    async def inputs():
        """The sound-card inputs the Listen panel can hear (``melomotion inputs``): ``audio``,
        and ``said``, why there is none where there is none."""
        from ..live.listen import list_inputs

        try:
            found = await asyncio.to_thread(list_inputs)
        except InputError as exc:
            return {"audio": [], "said": str(exc)}
        return {"audio": found, "said": "" if found else "no audio inputs found"}

    @app.get("/api/listen")
    async def listen_status():
        if studio.listen is None:
            return {"state": "idle"}
        return studio.listen.report()

    @app.post("/api/listen/tap")
    async def listen_tap():
        if not studio.listening():
            raise HTTPProblem(409, "not listening: start the Listen panel first")
        return studio.listen.tap()

    @app.post("/api/listen/stop")
    async def listen_stop():
        if studio.listen is None:
            return {"state": "idle"}
        return await asyncio.to_thread(studio.listen.close)

    @app.post("/api/drive/stop")
    async def drive_stop():
        if studio.drive is None:
            return {"state": "idle"}
        return await asyncio.to_thread(studio.drive.close)

    # ---- perform ------------------------------------------------------------------------------
    @app.post("/api/performances/{pid}/play")
    async def play(pid: str, request: Request):
        body = await read_json(request)
        return start_show(studio, pid, body)

    @app.post("/api/show/stop")
    async def stop():
        # STOP never waits: it sets the event the show thread checks between commands (every
        # 50 ms at most); the thread homes the robot and closes the port
        studio.show_stop.set()
        if studio.drive is not None:  # STOP ends live drive too: home slowly, close
            threading.Thread(target=studio.drive.close, daemon=True).start()
        if studio.listen is not None:  # and listening
            studio.listen.stop_event.set()
        st = dict(studio.show_status)
        if st.get("state") == "playing":
            st["state"] = "stopping"
        return st

    @app.get("/api/show")
    async def show():
        return studio.show_status

    # ---- the page -----------------------------------------------------------------------------
    @app.get("/")
    async def index(request: Request, token: str | None = None):
        resp = FileResponse(STATIC / "index.html")
        if token is not None:
            if not secrets.compare_digest(token.encode("utf-8", "replace"), token_b):
                return problem(401, "wrong studio token")
            resp.set_cookie(COOKIE, token, httponly=True, samesite="strict", path="/")
        return resp

    @app.get("/favicon.ico")
    async def favicon():
        return Response(status_code=204)

    app.mount("/static", StaticFiles(directory=STATIC), name="static")
    return app


def start_show(studio: Studio, pid: str, body: dict) -> dict:
    """Start a show in a process of its own (its dispatch shares no thread and no GIL with the
    server or its jobs): plan, open, dispatch under the real-time scheduler, home. Ports are
    devices. A watcher thread copies the show's progress into ``studio.show_status``."""
    from .jobs import _context
    from .work import load_show

    if not isinstance(body, dict):
        raise InputError(None, "expected a JSON object: {driver, port, baud}")
    if studio.show_thread is not None and studio.show_thread.is_alive():
        raise InputError(None, "a show is already running; stop it first")
    _exclusive(studio, "a show", keep="show")
    perf = load_show(str(studio.data), pid)
    cls, port, baud = _driver_and_port(body)
    name = cls.name
    cls(perf.robot, port, baud=baud)  # a missing calibration is a 400 now, not a failed show
    ctx = _context()
    stop = ctx.Event()
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(
        target=_show_entry,
        args=(str(studio.data), pid, name, port, baud, stop, child),
        daemon=True,
    )
    studio.show_stop = stop
    studio.show_status = {"state": "playing", "performance": pid, "driver": name, "sent": 0}
    proc.start()
    child.close()

    def watch():
        final = None
        try:
            while True:
                try:
                    msg = parent.recv()
                except (EOFError, OSError):
                    break
                if msg.get("state") == "playing":
                    studio.show_status.update(sent=msg.get("sent", 0))
                else:
                    final = msg
        finally:
            proc.join(timeout=10)
            studio.show_status = {
                "performance": pid,
                "driver": name,
                **(final or {"state": "failed", "reason": "the show process ended early"}),
            }

    studio.show_thread = threading.Thread(target=watch, daemon=True, name="melomotion-show")
    studio.show_thread.start()
    return dict(studio.show_status)


def _exclusive(studio: Studio, doing: str, *, keep: str) -> None:
    """Refuse ``doing`` while something else moves the robot: a show, live drive or listening
    (``keep``: the kind being started, which replaces a session of its own kind)."""
    if keep != "show" and studio.show_thread is not None and studio.show_thread.is_alive():
        raise InputError(None, f"a show is playing; stop it before {doing}")
    if keep != "drive" and studio.driving():
        raise InputError(None, f"live drive is on; disconnect it before {doing}")
    if keep != "listen" and studio.listening():
        raise InputError(None, f"the robot is listening; stop it before {doing}")


def _driver_and_port(body: dict):
    """The driver class, port and baud a request names, checked (shows and live drive)."""
    from ..drivers import check_port, get_driver

    name = body.get("driver", "sim")
    if not isinstance(name, str):
        raise InputError(None, f"driver must be a name, got {name!r}")
    cls = get_driver(name)
    port = body.get("port") or None
    baud = body.get("baud") or None
    if baud is not None and (
        isinstance(baud, bool) or not isinstance(baud, int) or not 300 <= baud <= 10_000_000
    ):
        raise InputError(None, f"baud must be a whole number 300..10000000, got {baud!r}")
    if cls.name != "sim":
        if not isinstance(port, str) or (
            not port.startswith("/dev/")
            and not (os.name == "nt" and port.upper().startswith("COM"))
        ):
            raise InputError(
                None, "port must be a serial device such as /dev/ttyUSB0 (see the list of ports)"
            )
        check_port(port)
    else:
        port = None
    return cls, port, baud


def start_drive(studio: Studio, body: dict) -> dict:
    """Open a live-drive session (:mod:`.drive`) on the robot and controller the body names."""
    from .drive import DriveSession

    if not isinstance(body, dict):
        raise InputError(None, "expected a JSON object: {robot, driver, port, baud}")
    _exclusive(studio, "driving live", keep="drive")
    robot = builtin_robot(body.get("robot"))
    cls, port, baud = _driver_and_port(body)
    if studio.drive is not None:
        studio.drive.close()
    studio.drive = DriveSession(robot, cls, port, baud)
    return studio.drive.report()


def start_listen(studio: Studio, body: dict, wav: str | None) -> dict:
    """Start the Listen panel's session: ``{robot, song, driver, port, baud}`` hears the song
    (``wav``, its audio); ``{robot, input: "device", device, channel, driver, port, baud}`` a
    sound-card input (a name or number, ``null``: the default; the channel counted from 1),
    checked before the robot is opened; either with ``tempo``, the music's beat roughly (bpm, as
    ``melomotion listen --tempo``), ``count_in``, the beats the Tap button counts in a silence
    before the music (``listen --count-in``), ``idle``, ``"none"`` or ``"breathing"`` at rest
    (``listen --idle``), and ``auto_gain``, ``true`` to hear the input at one level whatever its
    own (``listen --auto-gain``)."""
    from ..live.listen import check_count_in, check_idle, check_input, check_tempo
    from .drive import ListenSession

    if not isinstance(body, dict):
        raise InputError(None, "expected a JSON object: {robot, song, driver, port, baud}")
    source = body.get("input", "song")
    if source not in ("song", "device"):
        raise InputError(None, f"input is 'song' or 'device', not {source!r:.60}")
    _exclusive(studio, "listening", keep="listen")
    robot = builtin_robot(body.get("robot"))
    cls, port, baud = _driver_and_port(body)
    device, channel = None, 1
    if source == "device":
        device, channel, _rate = check_input(body.get("device"), body.get("channel", 1))
    tempo = body.get("tempo")
    tempo = None if tempo is None else check_tempo(tempo)
    count_in = check_count_in(body.get("count_in", 0))
    idle = check_idle(body.get("idle", "none"))
    auto_gain = body.get("auto_gain", False)
    if not isinstance(auto_gain, bool):
        raise InputError(None, f"auto_gain is true or false, not {auto_gain!r:.60}")
    if studio.listen is not None:
        studio.listen.close()
    studio.listen = ListenSession(
        robot, cls, port, baud, wav, device, channel, tempo, count_in, idle, auto_gain
    )
    return studio.listen.report()


def _show_entry(data, pid, name, port, baud, stop, conn) -> None:
    from .work import play_show

    play_show(data, pid, name, port, baud, stop, conn)
