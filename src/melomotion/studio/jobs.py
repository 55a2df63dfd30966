"""The studio's CPU work, run in child processes so that STOP and a running show never wait.

Every analysis, generation, upload check and rendering runs in a process of its own, forked from a
clean fork server that has the stage modules loaded, so it starts in milliseconds and shares no
thread and no GIL with the server's event loop or with a show's dispatch thread. At most
``workers`` jobs run at once (the others wait their turn); a job whose client goes away, or that
runs longer than :data:`melomotion.limits.JOB_TIMEOUT_S`, is terminated. A job's result comes back
as bytes (JSON already encoded in the child, so the server only copies them).
"""

from __future__ import annotations

import asyncio
import multiprocessing as mp
import time
import traceback
from typing import Any

from ..errors import InputError
from ..limits import JOB_TIMEOUT_S

_CTX = None
JOB_MEMORY_MB = 4096  # a job's address space at most


def _context():
    global _CTX
    if _CTX is None:
        method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
        _CTX = mp.get_context(method)
        if method == "forkserver":
            # the stage modules are loaded once in the fork server: each job starts warm
            _CTX.set_forkserver_preload(
                [
                    "melomotion.studio.work",
                    "melomotion.analysis",
                    "melomotion.choreography",
                    "melomotion.motion",
                    "melomotion.music.tracks",
                    "melomotion.show",
                ]
            )
    return _CTX


def _entry(conn, name: str, args: tuple) -> None:
    """In the child: run ``work.<name>(*args)`` and send ``("ok", bytes)`` or an error."""
    from ..errors import MelomotionError
    from . import work

    limit_memory(JOB_MEMORY_MB)
    try:
        out = getattr(work, name)(*args)
        conn.send(("ok", out))
    except MelomotionError as exc:
        conn.send(("input", str(exc)))
    except MemoryError:
        conn.send(("input", "the job needed more memory than the studio allows"))
    except Exception as exc:  # noqa: BLE001 - reported as one line; the server keeps serving
        conn.send(("fault", f"{type(exc).__name__}: {exc}", traceback.format_exc(limit=3)))
    finally:
        conn.close()


class JobError(InputError):
    """A job that could not give a result: bad input (400), too slow (503), or a fault (500)."""

    def __init__(self, problem: str, status: int = 400):
        super().__init__(None, problem)
        self.status = status


class JobRunner:
    """Runs studio jobs in child processes, ``workers`` at a time."""

    def __init__(self, workers: int = 2, timeout: float = JOB_TIMEOUT_S, memory_mb: int = 2048):
        self.workers = max(1, workers)
        self.timeout = timeout
        self.memory_mb = memory_mb
        self._sem: asyncio.Semaphore | None = None
        self.running = 0
        self.done = 0
        self.killed = 0

    def _semaphore(self) -> asyncio.Semaphore:
        if self._sem is None:
            self._sem = asyncio.Semaphore(self.workers)
        return self._sem

    async def run(self, name: str, *args: Any, request=None, timeout: float | None = None):
        """Run ``work.<name>(*args)`` in a child process and return its result.

        Raises :class:`JobError` with status 400 (the input is bad), 503 (the job took longer
        than its time limit, or the client went away) or 500 (a fault in the job).
        """
        limit = self.timeout if timeout is None else timeout
        async with self._semaphore():
            if request is not None and await request.is_disconnected():
                raise JobError("the client went away before the job started", 499)
            ctx = _context()
            parent, child = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=_entry, args=(child, name, args), daemon=True)
            proc.start()
            child.close()
            self.running += 1
            start = time.monotonic()
            try:
                while True:
                    if parent.poll():
                        try:
                            msg = parent.recv()
                        except EOFError:
                            msg = ("fault", "the job ended without a result")
                        break
                    if not proc.is_alive() and not parent.poll():
                        msg = ("fault", f"the job ended without a result (exit {proc.exitcode})")
                        break
                    if time.monotonic() - start > limit:
                        self._kill(proc)
                        raise JobError(f"the job took longer than {limit:g} s and was stopped", 503)
                    if request is not None and await request.is_disconnected():
                        self._kill(proc)
                        raise JobError("the client went away; the job was stopped", 499)
                    await asyncio.sleep(0.01)
            finally:
                self.running -= 1
                parent.close()
                proc.join(timeout=1)
                if proc.is_alive():
                    self._kill(proc)
            self.done += 1
        if msg[0] == "ok":
            return msg[1]
        if msg[0] == "input":
            raise JobError(msg[1].split("\n")[0], 404 if "not found" in msg[1] else 400)
        raise JobError(msg[1].split("\n")[0], 500)

    def _kill(self, proc) -> None:
        self.killed += 1
        proc.terminate()
        proc.join(timeout=1)
        if proc.is_alive():  # pragma: no cover - terminate is enough for our own workers
            proc.kill()
            proc.join(timeout=1)


def limit_memory(mb: int) -> None:
    """Cap the calling process's address space (a job's), where the OS allows it."""
    try:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (mb * 2**20, mb * 2**20))
    except (ImportError, ValueError, OSError):  # pragma: no cover - not on every platform
        pass


__all__ = ["JobError", "JobRunner", "limit_memory"]
