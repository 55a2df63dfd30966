"""Batch runs over a folder of songs: every song through one mode, its performance written and its
metrics measured; a summary CSV; failures listed with their one-line reasons while the rest go on.

Work runs in local processes (``jobs``) or on a Dask cluster (``dask_address``, extra ``batch``).
Like :mod:`melomotion.cli`, this module wires the stages together.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ._io import atomic_write_text
from .errors import InputError, MelomotionError
from .music import SONG_SUFFIXES  # one table of song file kinds, shared with the readers

MODES = ("dance", "improvise")


@dataclass(frozen=True, slots=True)
class Job:
    song: str
    out_dir: str
    robot: str
    mode: str
    preset: str = "thesis"
    seed: int = 0
    options: tuple = ()  # more of the mode's options (melomotion.modes), as pairs


@dataclass(frozen=True, slots=True)
class Result:
    song: str
    ok: bool
    performance: str | None = None
    metrics: dict | None = None
    error: str | None = None
    seconds: float = 0.0


def find_songs(folder: str | os.PathLike) -> list[Path]:
    d = Path(folder)
    if not d.is_dir():
        raise InputError(d, "is not a folder of songs")
    return sorted(p for p in d.iterdir() if p.is_file() and p.suffix.lower() in SONG_SUFFIXES)


def run_job(job: Job) -> Result:
    """One song: read, analyse, choreograph, save, evaluate. Never raises for a bad song."""
    import time

    t0 = time.perf_counter()
    try:
        from .evaluate import evaluate, flatten
        from .gestures import load_library
        from .modes import options_for, song_analysis
        from .robots import load_robot

        robot = load_robot(job.robot)
        values = {"preset": job.preset, **dict(job.options)}
        if job.mode == "improvise":
            values["seed"] = job.seed
        opts = options_for(job.mode, values)
        analysis = song_analysis(job.song, opts)
        if job.mode == "dance":
            perf = opts.build(analysis, robot)
        else:
            perf = opts.build(analysis, robot, load_library(None, robot))
        out = Path(job.out_dir) / (Path(job.song).stem + ".json")
        perf.save(out)
        m = flatten(evaluate(perf, analysis))
        return Result(job.song, True, str(out), m, None, time.perf_counter() - t0)
    except MelomotionError as exc:
        return Result(job.song, False, error=str(exc), seconds=time.perf_counter() - t0)
    except Exception as exc:  # noqa: BLE001 - one song's fault must not stop the batch
        return Result(
            job.song, False, error=f"{type(exc).__name__}: {exc}", seconds=time.perf_counter() - t0
        )


def run_batch(
    folder: str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    robot: str,
    mode: str = "dance",
    preset: str = "thesis",
    jobs: int = 1,
    dask_address: str | None = None,
    progress: Callable[[Result, int, int], None] | None = None,
    options: dict | None = None,
) -> list[Result]:
    """Run every song in ``folder``; write ``summary.csv`` and ``failures.txt`` in ``out_dir``.

    ``options``: more of the mode's options (:mod:`melomotion.modes`), the same for
    every song, checked once before any song is read.
    """
    from .modes import options_for

    if mode not in MODES:
        raise InputError(None, f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    if jobs < 1:
        raise InputError(None, f"jobs must be at least 1, got {jobs}")
    options_for(mode, {"preset": preset, **(options or {})})  # one error, not one per song
    from .robots import load_robot

    load_robot(robot)  # a bad robot is one error, not one per song
    songs = find_songs(folder)
    if not songs:
        raise InputError(folder, "contains no songs (.mid, .med, .wav, .flac, .ogg, .mp3)")
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(out, f"cannot create the output folder: {exc.strerror or exc}") from None
    extra = tuple(sorted((options or {}).items()))
    work = [Job(str(s), str(out), robot, mode, preset, 0, extra) for s in songs]
    results: list[Result] = []

    def done(r: Result) -> None:
        results.append(r)
        if progress is not None:
            progress(r, len(results), len(work))

    if dask_address:
        try:
            from dask.distributed import Client, as_completed
        except ImportError:
            raise InputError(None, "--dask needs dask: pip install 'melomotion[batch]'") from None
        with Client(dask_address) as client:
            futures = client.map(run_job, work, pure=False)
            for fut in as_completed(futures):
                done(fut.result())
    elif jobs == 1:
        for j in work:
            done(run_job(j))
    else:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed

        ctx = mp.get_context("fork" if hasattr(os, "fork") else "spawn")
        with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
            futures = [pool.submit(run_job, j) for j in work]
            for fut in as_completed(futures):
                done(fut.result())
    results.sort(key=lambda r: r.song)
    write_summary(results, out)
    return results


def write_summary(results: list[Result], out: Path) -> None:
    names: list[str] = []
    for r in results:
        for k in r.metrics or {}:
            if k not in names:
                names.append(k)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["song", "ok", "seconds", *names, "error"])
    for r in results:
        w.writerow(
            [
                Path(r.song).name,
                int(r.ok),
                f"{r.seconds:.3f}",
                *[
                    f"{(r.metrics or {}).get(k, ''):.6g}"
                    if (r.metrics or {}).get(k) is not None
                    else ""
                    for k in names
                ],
                r.error or "",
            ]
        )
    atomic_write_text(out / "summary.csv", buf.getvalue())
    failures = [f"{Path(r.song).name}: {r.error}" for r in results if not r.ok]
    atomic_write_text(out / "failures.txt", "\n".join(failures) + ("\n" if failures else ""))
