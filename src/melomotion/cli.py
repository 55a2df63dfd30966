"""The ``melomotion`` command: thin wiring from arguments to the pipeline's stages.

Exit codes: 0 success, 2 bad input or usage (one line on stderr, no traceback, no partial output),
1 an unexpected fault (one line; set ``MELOMOTION_DEBUG=1`` for the traceback). Stage modules and
heavy libraries are imported inside the commands that need them, so the command starts fast.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated

import typer

app = typer.Typer(
    name="melomotion",
    help="Make robots perform to music: read a song, analyse it, choreograph a robot, "
    "export and plot the performance.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

# the value each option takes, as --help shows it (typer prints Python types: <bool>, <list[str]>)
_HELP_TYPES = {"str": "TEXT", "int": "INTEGER", "float": "NUMBER", "Path": "PATH"}


def _help_type(self, ctx) -> str | None:
    if getattr(self, "is_flag", False):
        return None  # a switch takes no value
    if self.metavar:
        return self.metavar
    label = _typer_display_type(self, ctx) or ""
    inner = label.strip("<>")
    if inner.startswith("list[") and inner.endswith("]"):
        item = inner[5:-1]
        return f"{_HELP_TYPES.get(item, item.upper())} ..."
    return _HELP_TYPES.get(inner, inner.upper() if inner.isidentifier() else inner)


try:  # typer >= 0.20 (its own click); older typers print click's types already
    from typer.core import TyperArgument, TyperOption

    _typer_display_type = TyperOption.display_type_rich
    TyperOption.display_type_rich = _help_type  # type: ignore[method-assign]
    TyperArgument.display_type_rich = _help_type  # type: ignore[method-assign]
except (ImportError, AttributeError):  # pragma: no cover
    pass


def _version(value: bool) -> None:
    if value:
        from . import __version__

        sys.stdout.write(f"melomotion {__version__}\n")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Show the version.")
    ] = False,
) -> None:
    """Make robots perform to music."""


SongArg = Annotated[
    Path,
    typer.Argument(
        help="Song file: MIDI (.mid), MusE project (.med) or a recording (.wav .flac .ogg .mp3)."
    ),
]
PerfArg = Annotated[Path, typer.Argument(help="Performance file written by 'melomotion dance'.")]
TrackOpt = Annotated[
    int | None,
    typer.Option(
        "--track",
        help="Melody track, 0-based over the tracks that have notes "
        "(default: automatic, never a drum track).",
    ),
]
GesturePresetOpt = Annotated[
    str,
    typer.Option(
        "--preset", help="How the music modulates the strokes: expressive (default) or thesis."
    ),
]
FactorOpt = Annotated[float, typer.Option("--factor", help="Weight of the music's displacement.")]
BlendOpt = Annotated[
    str, typer.Option("--blend", help="Transitions between gestures: none or sigmoid.")
]
OverlapOpt = Annotated[
    float, typer.Option("--overlap", help="Seconds the blend starts before a recovery.")
]
LibraryOpt = Annotated[Path | None, typer.Option("--library", "-l", help="Gesture library file.")]
TempoOpt = Annotated[
    float | None, typer.Option("--tempo", help="Play at this tempo (bpm) instead of the file's.")
]
AnalyzerOpt = Annotated[
    str | None,
    typer.Option(
        "--analyzer",
        help="How a recording is transcribed: neural (default when installed: Basic Pitch, "
        "Apache-2.0; BeatNet weights, CC BY 4.0) or dsp (librosa). MIDI and MusE ignore it.",
    ),
]


def _score(song: Path, tempo: float | None, analyzer: str | None = None):
    from .modes import SongOptions
    from .music import read_song

    # the one rule for a tempo and an analyzer, as every mode checks them
    SongOptions(tempo=tempo, analyzer=analyzer).validate()
    score = read_song(song, analyzer=analyzer)
    if tempo is not None:
        score = score.with_tempo(tempo)
    return score


def _analysis(song: Path, tempo: float | None, track: int | None, analyzer: str | None = None):
    from .analysis import analyze

    return analyze(_score(song, tempo, analyzer), track=track)


def _telling(err):
    """What ``melomotion listen`` says as it happens, from the log's records: the beat lost (and
    why) and found, a rest in a silence, a count-in, and once, after ``QUIET_AFTER_S`` s of
    input whose loudest frame is under ``QUIET_INPUT_DB``
    (:func:`~melomotion.live.listen.quiet_input`), that the input is quiet; each line with its
    time on the log's clock. Until now it said nothing between "listening" and the summary at
    the end, however long the show."""
    from .live.listen import SILENCE_DB, quiet_input

    state = {"seconds": 0, "loudest": -1e9, "said": False}

    def tell(record: dict) -> None:
        kind, t = record.get("kind"), record.get("t", 0.0)
        if kind == "level":
            state["seconds"] += 1
            state["loudest"] = max(state["loudest"], record["peak_db"])
            if not state["said"] and quiet_input(state["seconds"], state["loudest"]):
                state["said"] = True
                err.print(
                    f"{t:8.1f} s  warning: the input is quiet so far (its loudest "
                    f"{state['loudest']:.0f} dBFS): raise the sound card's input gain; "
                    f"under {SILENCE_DB:.0f} dBFS it is heard as silence",
                    markup=False,
                )
        elif kind in ("beat_lost", "rest", "count_in") and "message" in record:
            err.print(f"{t:8.1f} s  {kind.replace('_', ' ')}: {record['message']}", markup=False)
        elif kind == "beat_found":
            err.print(f"{t:8.1f} s  beat found: the robot dances on it again", markup=False)

    return tell


def _console(stderr: bool = False):
    from rich.console import Console

    stream = sys.stderr if stderr else sys.stdout
    # a pipe or a file gets full-width tables instead of rich's 80-column default
    width = None if stream.isatty() else 160
    return Console(stderr=stderr, highlight=False, soft_wrap=False, width=width)


@app.command()
def demo(
    out_dir: Annotated[
        Path, typer.Option("--out-dir", "-d", help="Where to write the files.")
    ] = Path("melomotion-demo"),
    robot: Annotated[str, typer.Option("--robot", "-r", help="Robot name or YAML file.")] = "al5a",
) -> None:
    """Dance the bundled Mozart K. 545 opening on a robot; write a performance and a plot.

    Example: melomotion demo --out-dir /tmp/demo
    """
    from importlib import resources

    from .choreography import dance
    from .errors import OutputError
    from .render import plot_performance
    from .robots import load_robot

    song = Path(str(resources.files("melomotion").joinpath("data", "songs", "mozart_k545.mid")))
    bot = load_robot(robot)
    perf = dance(_analysis(song, None, None), bot, preset="expressive")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(out_dir, f"cannot create directory: {exc.strerror or exc}") from None
    perf_path = perf.save(out_dir / "performance.json")
    plot_path = plot_performance(perf, out_dir / "performance.png")
    out = _console()
    out.print(
        f"song         {song.name} ({perf.source['duration_s']:.1f} s, "
        f"track {perf.source['track']} '{perf.source['track_name']}')"
    )
    out.print(f"robot        {bot.name}, {len(perf.cues)} cues")
    out.print(f"performance  {perf_path}")
    out.print(f"plot         {plot_path}")


@app.command()
def analyze(
    song: SongArg,
    json_out: Annotated[bool, typer.Option("--json", help="Print JSON for programs.")] = False,
    track: TrackOpt = None,
    tempo: TempoOpt = None,
    analyzer: AnalyzerOpt = None,
    rows: Annotated[
        int, typer.Option("--rows", help="Table rows to show per section (0: all).")
    ] = 12,
) -> None:
    """Show a song's tempo, beats, time markers, timed events, phrases and rests.

    Example: melomotion analyze song.mid --json > analysis.json
    """
    a = _analysis(song, tempo, track, analyzer)
    if json_out:
        import json

        sys.stdout.write(json.dumps(a.to_dict(), indent=1) + "\n")
        return
    _print_analysis(a, rows)


@app.command()
def tracks(
    song: SongArg,
    json_out: Annotated[bool, typer.Option("--json", help="Print JSON for programs.")] = False,
) -> None:
    """List a song's tracks: index (what --track and --tracks take), name, channel, instrument,
    drums, note count, pitch range, median pitch, and which one becomes the melody and why.

    Example: melomotion tracks song.mid
    """
    from rich.table import Table

    from .music import read_song
    from .music.tracks import note_name, track_summaries

    info = track_summaries(read_song(song))
    if json_out:
        import json

        sys.stdout.write(json.dumps(info, indent=1) + "\n")
        return
    out = _console()
    t = Table(title=f"{song}: {len(info['tracks'])} tracks with notes", title_justify="left")
    for col in ("track", "name", "channel", "instrument", "notes", "range", "median", "melody"):
        t.add_column(col, justify="right" if col in ("track", "channel", "notes") else "left")
    for r in info["tracks"]:
        t.add_row(
            str(r["index"]),
            r["name"] or "-",
            "-" if r["channel"] is None else str(r["channel"]),
            r["instrument"],
            str(r["notes"]),
            f"{note_name(r['lowest'])}..{note_name(r['highest'])}",
            note_name(round(r["median_pitch"])),
            "<- melody" if r["melody"] else "",
        )
    out.print(t)
    m = info["melody"]
    out.print(f"melody: track {m['track']} ({m['reason']}); choose another with --track N")


def _print_analysis(a, rows: int) -> None:
    from rich.table import Table

    out = _console()
    tm = a.tempo_map
    n_event_beats = sum(1 for b in a.beats if b.notes)
    summary = Table.grid(padding=(0, 2))
    summary.add_row("song", str(a.source))
    summary.add_row(
        "melody track",
        f"{a.track.index} '{a.track.name}' ({len(a.track.notes)} notes, "
        f"{len(a.score.tracks)} track{'s' if len(a.score.tracks) != 1 else ''} with notes)",
    )
    tempo = f"{tm.bpm_at(0):.2f} bpm" + (" (set by --tempo)" if a.score.tempo_overridden else "")
    if len(tm.changes) > 1:
        tempo += f", {len(tm.changes) - 1} changes"
    summary.add_row("tempo", tempo)
    summary.add_row("ticks per beat", str(a.ticks_per_beat))
    summary.add_row("duration", f"{a.duration_s:.2f} s")
    summary.add_row("beats", f"{len(a.beats)} ({n_event_beats} with notes)")
    summary.add_row("key", a.key.name if a.key else "-")
    rec = a.score.audio
    if rec:
        conf = rec.get("tempo_confidence")
        line = f"{rec.get('analyzer', '?')}: {len(rec.get('beats', []))} beats tracked, " + (
            f"{rec.get('tempo_bpm', 0):.1f} bpm"
        )
        if conf is not None:
            half, double = rec["tempo_alternatives"]
            line += f" (octave confidence {conf:.2f}; else {half:.0f} or {double:.0f} bpm)"
        if rec.get("meter"):
            line += f", {rec['meter']} beats a bar, {len(rec.get('downbeats', []))} downbeats"
        summary.add_row("recording", line)
    out.print(summary)

    def limit(seq):
        seq = list(seq)
        return (seq if rows <= 0 else seq[:rows]), max(0, len(seq) - rows) if rows > 0 else 0

    ev, more = limit(a.events)
    t = Table(title="Time markers and timed events", title_justify="left")
    for col in ("beat", "t (s)", "tick", "pitch", "vel", "len", "max pitch", "Pos", "Acc"):
        t.add_column(col, justify="right")
    for e in ev:
        t.add_row(
            str(e.beat),
            f"{e.t:.4f}",
            str(e.tick),
            str(e.pitch),
            str(e.velocity),
            str(e.note.duration_ticks),
            str(e.max_pitch),
            f"{e.pos:.2f}",
            f"{e.acc:.3f}",
        )
    out.print(t)
    if more:
        out.print(f"  ... {more} more events (--rows 0 shows all)")

    seg, more = limit(a.segments)
    t = Table(title="Melodic surfaces and rests", title_justify="left")
    for col in ("kind", "start (s)", "end (s)", "beats", "contour (pitch)", "energy"):
        t.add_column(col, justify="right")
    for s in seg:
        if hasattr(s, "contour"):
            t.add_row(
                "surface",
                f"{s.start_s:.3f}",
                f"{s.end_s:.3f}",
                str(s.n_beats),
                " ".join(str(c.amplitude) for c in s.contour[:8])
                + (" ..." if len(s.contour) > 8 else ""),
                " ".join(f"{c.energy:.0f}" for c in s.contour[:4])
                + (" ..." if len(s.contour) > 4 else ""),
            )
        else:
            t.add_row(
                "rest", f"{s.start_s:.3f}", f"{s.end_s:.3f}", str(s.n_beats), "", f"{s.energy:.0f}"
            )
    out.print(t)
    if more:
        out.print(f"  ... {more} more segments")

    ph, more = limit(a.boundaries.phrases)
    t = Table(title="Phrases (LBDM boundaries)", title_justify="left")
    for col in ("phrase", "start (s)", "end (s)", "notes", "boundary strength"):
        t.add_column(col, justify="right")
    for i, p in enumerate(ph):
        strength = (
            a.boundaries.strengths[p.last_note]
            if p.last_note < len(a.boundaries.strengths)
            else None
        )
        t.add_row(
            str(i),
            f"{p.start_s:.3f}",
            f"{p.end_s:.3f}",
            str(p.last_note - p.first_note + 1),
            "-" if strength is None else f"{strength:.2f}",
        )
    out.print(t)
    if more:
        out.print(f"  ... {more} more phrases")


@app.command()
def robots(
    name: Annotated[str | None, typer.Argument(help="Show one robot (name or YAML file).")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
) -> None:
    """List the built-in robots with their joints and limits.

    Example: melomotion robots khr1
    """
    from rich.table import Table

    from .robots import builtin_robots, load_robot

    bots = [load_robot(name)] if name else [load_robot(n) for n in builtin_robots()]
    if json_out:
        import json

        sys.stdout.write(json.dumps([b.model_dump(mode="json") for b in bots], indent=1) + "\n")
        return
    out = _console()
    for bot in bots:
        t = Table(title=f"{bot.name}: {bot.description}", title_justify="left")
        for col in (
            "joint",
            "group",
            "home",
            "min",
            "max",
            "directions",
            "max deg/s",
            "dance",
            "controllers",
        ):
            t.add_column(
                col, justify="right" if col in ("home", "min", "max", "max deg/s") else "left"
            )
        for j in bot.joints:
            ctrls = " ".join(
                f"{c}:{cal.channel}" + (f"@{cal.board}" if cal.board else "")
                for c, cal in j.controllers.items()
            )
            t.add_row(
                j.name,
                j.group,
                f"{j.home:g}",
                f"{j.min:.2f}",
                f"{j.max:.2f}",
                j.directions,
                f"{j.max_speed_dps:g}",
                "yes" if j.dance else "",
                ctrls,
            )
        out.print(t)


def _analysed(song, opts):
    """The song read and analysed (:func:`melomotion.modes.song_analysis`), then frozen out of
    the garbage collector's view: a command is one short process in which the song and its
    analysis live until exit, and each later full collection (several while a long song's
    cues are built) would otherwise walk all of their objects again (``gc.freeze``)."""
    import gc

    from .modes import song_analysis

    analysis = song_analysis(song, opts)
    gc.freeze()
    return analysis


@app.command(name="dance")
def dance_cmd(
    song: SongArg,
    robot: Annotated[str, typer.Option("--robot", "-r", help="Robot name or YAML file.")],
    output: Annotated[Path, typer.Option("--output", "-o", help="Performance file to write.")],
    preset: Annotated[
        str, typer.Option("--preset", help="expressive (default) or thesis.")
    ] = "expressive",
    tempo: TempoOpt = None,
    track: TrackOpt = None,
    analyzer: AnalyzerOpt = None,
    tracks: Annotated[
        str | None,
        typer.Option(
            "--tracks",
            help="Roles of tracks, e.g. melody=1,beat=2 "
            "(expressive: the beat track drives head and base).",
        ),
    ] = None,
    idle: Annotated[
        str, typer.Option("--idle", help="Motion when no note plays: breathing or none.")
    ] = "none",
) -> None:
    """Generate a dance from a song and write a performance file.

    Example: melomotion dance song.mid --robot al5a -o perf.json
    The thesis's Free mode: melomotion dance song.mid -r al5a --preset thesis --tempo 120 -o p.json
    """
    from ._io import check_writable
    from .errors import InputError
    from .modes import DanceOptions
    from .robots import load_robot

    check_writable(output, song)
    roles = {}
    for part in (tracks or "").split(","):
        if not part.strip():
            continue
        key, sep, val = part.partition("=")
        if not sep or key.strip() not in ("melody", "beat") or not val.strip().isdigit():
            raise InputError(None, f"--tracks takes melody=N,beat=M, got {tracks!r}")
        roles[key.strip()] = int(val)
    opts = DanceOptions(
        tempo=tempo,
        analyzer=analyzer,
        track=roles.get("melody", track),
        preset=preset,
        beat_track=roles.get("beat"),
        idle=idle,
    ).validate()
    bot = load_robot(robot)
    perf = opts.build(_analysed(song, opts), bot)
    perf.save(output)
    _console(stderr=True).print(
        f"wrote {output}: {len(perf.cues)} cues for {bot.name} ({perf.preset}), "
        f"{perf.duration_s:.1f} s"
    )


@app.command()
def gestures(
    robot: Annotated[str, typer.Option("--robot", "-r", help="Robot name or YAML file.")] = "khr1",
    library: Annotated[
        Path | None,
        typer.Option(
            "--library", "-l", help="Gesture library file (default: the robot's built-in library)."
        ),
    ] = None,
) -> None:
    """List a robot's gestures with their category and stroke count.

    Example: melomotion gestures --robot al5a
    """
    from rich.table import Table

    from .gestures import collisions, load_library
    from .robots import load_robot

    bot = load_robot(robot)
    lib = load_library(library, bot)
    t = Table(title=f"Gestures for {bot.name} ({lib.source or 'built in'})", title_justify="left")
    for col in ("gesture", "category", "strokes", "holds", "joints", "description"):
        t.add_column(col)
    for g in lib.gestures.values():
        holds = sum(1 for s in g.strokes if s.is_hold)
        bad = sorted({c for p in g.poses(bot.home) for c in collisions(bot, p)})
        desc = g.description + (f" [collision: {'; '.join(bad)}]" if bad else "")
        t.add_row(
            g.name,
            g.category,
            str(g.n_strokes),
            str(holds) if holds else "",
            str(len(g.joints)),
            desc,
        )
    _console().print(t)


@app.command(name="scenario")
def scenario_cmd(
    scenario_file: Annotated[Path, typer.Argument(help="Scenario YAML file.")],
    song: Annotated[
        Path | None,
        typer.Argument(
            help="Song whose timing and dynamics drive the "
            "scene (omit for the evenly spaced baseline)."
        ),
    ] = None,
    robot: Annotated[
        str | None,
        typer.Option(
            "--robot", "-r", help="Robot name or YAML file (default: the scenario's robot)."
        ),
    ] = None,
    output: Annotated[
        Path, typer.Option("--output", "-o", help="Performance file to write.")
    ] = Path("scenario.json"),
    factor: FactorOpt = 0.1,
    spacing: Annotated[
        float, typer.Option("--spacing", help="Seconds between strokes without a song.")
    ] = 0.5,
    blend: BlendOpt = "none",
    overlap: OverlapOpt = 0.25,
    library: LibraryOpt = None,
    preset: GesturePresetOpt = "expressive",
    tempo: TempoOpt = None,
    track: TrackOpt = None,
    analyzer: AnalyzerOpt = None,
    fit: Annotated[
        bool,
        typer.Option(
            "--fit",
            help="End the scene with the song: leave out the gestures that would start after it.",
        ),
    ] = False,
) -> None:
    """Perform a scenario of gestures with a song's timing and dynamics (thesis Scenario mode).

    Example: melomotion scenario examples/scenarios/khr1_thesis.yaml song.mid -r khr1 -o perf.json
    Without SONG: the mechanical baseline, every stroke --spacing seconds apart.
    """
    from ._io import check_writable
    from .errors import InputError
    from .gestures import expand, load_scenario
    from .gestures.scenario import scenario_library
    from .modes import ScenarioOptions
    from .robots import load_robot

    check_writable(output, scenario_file, song)
    opts = ScenarioOptions(
        tempo=tempo,
        track=track,
        analyzer=analyzer,
        preset=preset,
        factor=factor,
        blend=blend,
        overlap=overlap,
        spacing=spacing,
    ).validate()
    sc = load_scenario(scenario_file)
    name = robot or sc.robot
    if not name:
        raise InputError(scenario_file, "names no robot; pass --robot")
    bot = load_robot(name)
    uses = expand(sc, scenario_library(sc, bot, library), bot)
    analysis = _analysed(song, opts) if song is not None else None
    perf = opts.build(uses, bot, analysis, source=str(scenario_file))
    if analysis is not None:
        end = analysis.duration_s
        late = [c for c in perf.cues if c.t > end + 1e-6]
        first_late = min((c.cause["use"] for c in late if "use" in c.cause), default=None)
        if late and fit and first_late is not None:
            if first_late == 0:
                raise InputError(
                    song, f"lasts {end:.1f} s: too short for the scene's first gesture"
                )
            uses = uses[:first_late]
            perf = opts.build(uses, bot, analysis, source=str(scenario_file))
        elif late:
            _console(stderr=True).print(
                f"[yellow]note:[/] the scene lasts {perf.duration_s:.1f} s and the song "
                f"{end:.1f} s: {len(late)} of {len(perf.cues)} cues come after the song ends "
                "(--fit ends the scene with the song)"
            )
    perf.save(output)
    _console(stderr=True).print(
        f"wrote {output}: {len(uses)} gestures, {len(perf.cues)} cues for "
        f"{bot.name}, {perf.duration_s:.1f} s"
    )


@app.command()
def improvise(
    song: SongArg,
    robot: Annotated[str, typer.Option("--robot", "-r", help="Robot name or YAML file.")] = "khr1",
    output: Annotated[
        Path, typer.Option("--output", "-o", help="Performance file to write.")
    ] = Path("improvise.json"),
    library: LibraryOpt = None,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the gesture choice.")] = 0,
    factor: FactorOpt = 0.1,
    blend: BlendOpt = "none",
    overlap: OverlapOpt = 0.25,
    preset: GesturePresetOpt = "expressive",
    tempo: TempoOpt = None,
    track: TrackOpt = None,
    analyzer: AnalyzerOpt = None,
) -> None:
    """Let the robot choose gestures from the melody (thesis Gesture mode).

    Example: melomotion improvise song.mid --robot khr1 --seed 3 -o perf.json
    """
    from ._io import check_writable
    from .gestures import load_library
    from .modes import ImproviseOptions
    from .robots import load_robot

    check_writable(output, song)
    opts = ImproviseOptions(
        tempo=tempo,
        track=track,
        analyzer=analyzer,
        preset=preset,
        factor=factor,
        blend=blend,
        overlap=overlap,
        seed=seed,
    ).validate()
    bot = load_robot(robot)
    lib = load_library(library, bot)
    perf = opts.build(_analysed(song, opts), bot, lib)
    perf.save(output)
    _console(stderr=True).print(
        f"wrote {output}: {len(perf.parameters['gestures'])} gestures, "
        f"{len(perf.cues)} cues for {bot.name}"
    )


@app.command()
def export(
    performance: PerfArg,
    fmt: Annotated[str, typer.Option("--format", "-f", help="csv or json.")] = "csv",
    units: Annotated[
        str,
        typer.Option(
            "--units",
            "-u",
            help="degrees, or a controller the robot calibrates (asc16, ssc32, rcb1).",
        ),
    ] = "degrees",
    output: Annotated[
        Path | None,
        typer.Option("--output", "-o", help="File to write (default: standard output)."),
    ] = None,
) -> None:
    """Export a performance as a table: one row per cue, t then one column per joint.

    Example: melomotion export perf.json --format csv --units asc16 -o perf.csv
    """
    from ._io import check_writable
    from .errors import InputError
    from .performance import load_performance
    from .render import write_export

    if fmt not in ("csv", "json"):
        raise InputError(None, f"--format must be csv or json, got {fmt!r}")
    if output is not None:
        check_writable(output, performance)
    text = write_export(load_performance(performance), output, fmt=fmt, units=units)
    if output is None:
        sys.stdout.write(text)


@app.command()
def plot(
    performance: PerfArg,
    output: Annotated[
        Path, typer.Option("--output", "-o", help="Image to write (.png, .svg, .pdf).")
    ],
    seconds: Annotated[
        float | None, typer.Option("--seconds", help="Plot only the first N seconds.")
    ] = None,
    simulated: Annotated[
        bool, typer.Option("--simulated", help="Draw the servo model's trajectory too.")
    ] = False,
    scenario_fig: Annotated[
        bool,
        typer.Option(
            "--scenario", help="The thesis's scenario figures (Fig. 5.21, 5.22) for one joint."
        ),
    ] = False,
    joint: Annotated[str | None, typer.Option("--joint", help="Joint for --scenario.")] = None,
) -> None:
    """Plot joint angles against time with the note onsets marked (thesis Fig. 5.18).

    Example: melomotion plot perf.json -o perf.png --simulated
    """
    from ._io import check_writable
    from .performance import load_performance
    from .render import plot_performance, plot_scenario

    check_writable(output, performance)
    perf = load_performance(performance)
    if scenario_fig:
        plot_scenario(perf, output, joint=joint)
    else:
        plot_performance(perf, output, t_max=seconds, simulated=simulated)
    _console(stderr=True).print(f"wrote {output}")


WORST_ROWS = 10  # rows of `simulate --report` without --all
UNPACED = 1.5  # an audio sink taking samples faster than this (x real time) is not paced


@app.command()
def simulate(
    performance: PerfArg,
    rate: Annotated[
        float, typer.Option("--rate", help="Samples per second of the trajectory.")
    ] = 100.0,
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="Trajectory CSV to write.")
    ] = None,
    report: Annotated[
        bool,
        typer.Option("--report", help="The worst joint moves: not reached first, then the latest."),
    ] = False,
    all_rows: Annotated[
        bool, typer.Option("--all", help="With --report: every joint move, in cue order.")
    ] = False,
    physics: Annotated[
        bool,
        typer.Option(
            "--physics", help="Also run the MuJoCo model: self-collisions and joint-limit contacts."
        ),
    ] = False,
    lead: Annotated[
        str, typer.Option("--lead", help="robot (as the show sends), land or none.")
    ] = "robot",
    driver: Annotated[
        str,
        typer.Option(
            "--driver",
            help="The controller the show will play on: its commands (speeds, or ramps on the "
            "asc16 and rcb1), rounding and wire, as play sends them (default: sim, ideal).",
        ),
    ] = "sim",
) -> None:
    """Predict what the servos do with a performance (servo model, optionally physics): the
    commanded trajectory that play sends, followed by the servo model.

    Example: melomotion simulate perf.json --driver asc16 --report -o trajectory.csv
    """
    from ._io import atomic_write_text, check_writable
    from .errors import InputError
    from .motion import simulate as run
    from .performance import load_performance

    if output is not None:
        check_writable(output, performance)
    if not 1 <= rate <= 1000:
        raise InputError(None, f"--rate must be 1..1000 Hz, got {rate:g}")
    if lead not in ("robot", "land", "none"):
        raise InputError(None, f"--lead must be robot, land or none, got {lead!r}")
    perf = load_performance(performance)
    traj = run(perf, rate=rate, lead=lead, caps=_capabilities(driver, perf.robot))
    rep = traj.report
    out = _console()
    if output is not None:
        lines = ["t," + ",".join(traj.joints)]
        lines += [
            f"{t:.4f}," + ",".join(f"{v:.4f}" for v in row)
            for t, row in zip(traj.t, traj.q, strict=True)
        ]
        atomic_write_text(output, "\n".join(lines) + "\n")
        out.print(f"wrote {output}: {len(traj.t)} samples at {rate:g} Hz")
    if report or all_rows:
        from rich.table import Table

        rows = list(rep.reaches)
        if not all_rows:  # the worst first: moves that never arrived, then the latest arrivals
            rows.sort(key=lambda r: (r.reached, -(r.arrival if r.arrival is not None else 0.0)))
            rows = rows[:WORST_ROWS]
        title = (
            "Joint moves"
            if all_rows
            else f"The {len(rows)} worst of {len(rep.reaches)} joint moves"
        )
        t = Table(
            title=title,
            title_justify="left",
            caption="arrival: when the joint is on its target, from the cue's time "
            "(+ late, - early; the show sends each move ahead so that it lands on time)"
            + ("" if all_rows else "; --all lists every move"),
            caption_justify="left",
        )
        for col in ("cue", "t (s)", "joint", "target", "reached", "arrival (ms)", "short by (deg)"):
            t.add_column(col, justify="right")
        for r in rows:
            t.add_row(
                str(r.cue),
                f"{r.t:.3f}",
                r.joint,
                f"{r.target:.2f}",
                "yes" if r.reached else "no",
                "-" if r.arrival is None else f"{r.arrival * 1e3:+.0f}",
                "" if r.reached else f"{r.error:.1f}",
            )
        out.print(t)
    cues = rep.per_cue()
    reached = sum(cues.values())
    out.print(
        f"cues reached: {reached} of {len(cues)} ({rep.reached_share:.0%} of joint moves), "
        f"worst lateness {rep.worst_lateness * 1e3:.0f} ms"
    )
    ps = traj.plan.summary()
    out.print(
        f"plan ({driver}): {ps['setpoints']} set-points, {ps['late']} cues land late "
        f"(worst {ps['worst_lateness_ms']:.0f} ms), {ps['merged']} merged into the next"
    )
    if physics:
        from .sim import run_physics

        ph = run_physics(perf, trajectory=traj)
        for c in ph.collisions:
            out.print(
                f"collision at {c.t:.3f} s: {c.body1} / {c.body2} (cue {c.cue}, "
                f"{c.depth * 1e3:.1f} mm)"
            )
        for t_, j, cue in ph.limit_contacts:
            out.print(f"joint limit at {t_:.3f} s: {j} (cue {cue})")
        worst = max(ph.tracking_max_deg.values(), default=0.0)
        out.print(
            f"physics: {len(ph.collisions)} self-collisions, {len(ph.limit_contacts)} limit "
            f"contacts, warnings {ph.warnings or 'none'}, tracking within {worst:.1f} degrees"
        )
        if ph.collisions:
            raise typer.Exit(1)


@app.command()
def render(
    performance: PerfArg,
    output: Annotated[Path, typer.Option("--output", "-o", help="MP4 file to write.")],
    audio: Annotated[
        Path | None,
        typer.Option("--audio", help="Song for the sound track (default: the performance's song)."),
    ] = None,
    no_audio: Annotated[bool, typer.Option("--no-audio", help="A silent video.")] = False,
    size: Annotated[str, typer.Option("--size", help="WIDTHxHEIGHT, multiples of 16.")] = "640x480",
    fps: Annotated[float, typer.Option("--fps", help="Frames per second.")] = 30.0,
    renderer: Annotated[str, typer.Option("--renderer", help="auto, mujoco or 2d.")] = "auto",
) -> None:
    """Render a video of the performance with its music (MuJoCo offscreen, or a 2D stick figure).

    Example: melomotion render perf.json -o show.mp4 --size 640x480 --fps 30
    """
    from ._io import check_writable
    from .errors import InputError
    from .performance import load_performance
    from .render.video import render_video

    check_writable(output, performance, audio)
    try:
        w, h = (int(x) for x in size.lower().split("x"))
    except ValueError:
        raise InputError(None, f"--size must look like 640x480, got {size!r}") from None
    perf = load_performance(performance)
    song = None
    if not no_audio:
        song = audio or (Path(perf.source["path"]) if perf.source.get("path") else None)
        if song is not None and not song.is_file():
            raise InputError(song, "song file not found (pass --audio FILE or --no-audio)")
    from rich.progress import Progress

    with Progress(console=_console(stderr=True), transient=True) as bar:
        task = bar.add_task("rendering", total=None)
        info = render_video(
            perf,
            output,
            audio=song,
            size=(w, h),
            fps=fps,
            renderer=renderer,
            progress=lambda k, n: bar.update(task, completed=k, total=n),
        )
    _console(stderr=True).print(
        f"wrote {output}: {info['frames']} frames, {info['seconds']:.2f} s, "
        f"{info['renderer']} renderer, "
        + (
            f"sound brought to -16 LUFS ({info['audio_gain_db']:+.1f} dB)"
            if info["audio"]
            else "no sound"
        )
    )


def _metrics_for(performance: Path, song: Path | None, track: int | None, by_ear: bool = True):
    from .analysis import analyze
    from .errors import InputError
    from .evaluate import evaluate
    from .music import read_song
    from .performance import load_performance

    perf = load_performance(performance)
    src = song or (Path(perf.source["path"]) if perf.source.get("path") else None)
    if src is None:
        raise InputError(performance, "names no song; pass SONG")
    # a recording is transcribed as it was for the dance (the analyzer is in the performance)
    score = read_song(src, analyzer=perf.source.get("analyzer"))
    audio = None
    if perf.source.get("tempo_bpm"):
        score = score.with_tempo(perf.source["tempo_bpm"])
    if by_ear:  # the song as it sounds in the show: what the motion is measured against
        from .music.synth import score_audio, song_audio

        if perf.source.get("tempo_bpm") and score.audio is None:
            samples, sr, _how = score_audio(score)
        else:
            samples, sr, _how = song_audio(src)
        audio = (samples, sr)
    t = track if track is not None else perf.source.get("track")
    return perf, evaluate(perf, analyze(score, track=t), audio=audio)


def _print_metrics(columns: list[tuple[str, dict]]) -> None:
    from rich.table import Table

    from .evaluate import GROUPS, about, flatten

    flat = [(name, flatten(res)) for name, res in columns]
    t = Table(title="Metrics", title_justify="left")
    t.add_column("metric")
    t.add_column("unit")
    for name, _ in flat:
        t.add_column(name, justify="right")
    t.add_column("meaning")
    for group in GROUPS:
        keys = [k for k in flat[0][1] if k.startswith(group + ".")]
        for k in keys:
            unit, meaning = about(k)
            t.add_row(k, unit, *[_fmt_metric(f.get(k)) for _, f in flat], meaning)
    _console().print(t)


def _fmt_metric(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, int):
        return str(v)
    return f"{v:.4g}"


@app.command(name="evaluate")
def evaluate_cmd(
    performance: PerfArg,
    song: Annotated[
        Path | None, typer.Argument(help="The song (default: the performance's).")
    ] = None,
    json_out: Annotated[
        bool, typer.Option("--json", help="Print JSON grouped by question.")
    ] = False,
    track: TrackOpt = None,
    no_audio: Annotated[
        bool,
        typer.Option(
            "--no-audio", help="Skip the measure by ear (it synthesises the song's sound)."
        ),
    ] = False,
) -> None:
    """Measure a performance: timing, expression, safety (on the simulated trajectory).

    The expression by ear compares the motion's energy with the sound a listener hears: the
    song synthesised as the show plays it, or the recording.

    Example: melomotion evaluate perf.json song.mid --json
    """
    perf, res = _metrics_for(performance, song, track, by_ear=not no_audio)
    if json_out:
        import json

        from .evaluate import METRICS

        about = {k: {"unit": u, "meaning": m} for k, (u, m) in METRICS.items()}
        sys.stdout.write(json.dumps({**res, "about": about}, indent=1) + "\n")
        return
    _print_metrics([(performance.name, res)])


@app.command()
def compare(
    files: Annotated[
        list[Path], typer.Argument(help="Performances, then the song: A.json B.json ... SONG")
    ],
    json_out: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
    track: TrackOpt = None,
    no_audio: Annotated[bool, typer.Option("--no-audio", help="Skip the measure by ear.")] = False,
) -> None:
    """Compare performances of one song side by side.

    Example: melomotion compare thesis.json shuffled.json song.mid
    """
    from .errors import InputError

    if len(files) < 3:
        raise InputError(None, "compare needs at least two performances and the song")
    *perfs, song = files
    loaded = [(p.name, *_metrics_for(p, song, track, by_ear=not no_audio)) for p in perfs]
    results = [(name, res) for name, _perf, res in loaded]
    robots = {perf.robot.name for _n, perf, _r in loaded}
    if len(robots) > 1:
        who = ", ".join(f"{n}: {perf.robot.name}" for n, perf, _r in loaded)
        _console(stderr=True).print(
            f"[yellow]note:[/] the performances are for different robots ({who}); the "
            "figures compare how each robot follows the song, not one dance against another"
        )
    songs = {perf.source.get("sha256") for _n, perf, _r in loaded} - {None}
    if len(songs) > 1:
        _console(stderr=True).print(
            "[yellow]note:[/] the performances were made from different songs; all are measured "
            f"against {song.name}"
        )
    if json_out:
        import json

        sys.stdout.write(json.dumps({name: r for name, r in results}, indent=1) + "\n")
        return
    _print_metrics(results)


@app.command()
def batch(
    folder: Annotated[Path, typer.Argument(help="Folder of songs.")],
    robot: Annotated[str, typer.Option("--robot", "-r", help="Robot name or YAML file.")],
    output: Annotated[
        Path, typer.Option("--output", "-o", help="Folder for performances and summary.csv.")
    ],
    mode: Annotated[str, typer.Option("--mode", help="dance or improvise.")] = "dance",
    preset: Annotated[str, typer.Option("--preset", help="Mapping preset.")] = "expressive",
    jobs: Annotated[int, typer.Option("--jobs", "-j", help="Local worker processes.")] = 1,
    dask: Annotated[str | None, typer.Option("--dask", help="Dask scheduler address.")] = None,
    option: Annotated[
        list[str],
        typer.Option(
            "--option",
            "-O",
            help="Any of the mode's options, KEY=VALUE by their names: tempo, track, "
            "beat_track, idle, seed, factor, blend, overlap.",
        ),
    ] = [],  # noqa: B006
) -> None:
    """Run a mode over every song in a folder; write performances, summary.csv and failures.txt.

    Example: melomotion batch songs/ --robot al5a --mode dance --jobs 2 -O idle=breathing -o out/
    """
    from rich.progress import Progress

    from .batch import run_batch

    err = _console(stderr=True)
    with Progress(console=err, transient=True) as bar:
        task = bar.add_task("songs", total=None)
        results = run_batch(
            folder,
            output,
            robot=robot,
            mode=mode,
            preset=preset,
            jobs=jobs,
            dask_address=dask,
            progress=lambda r, k, n: bar.update(task, completed=k, total=n),
            options=_driver_options(option, "--option"),
        )
    bad = [r for r in results if not r.ok]
    for r in bad:
        err.print(f"failed: {r.error}", markup=False)
    err.print(
        f"{len(results) - len(bad)} of {len(results)} songs done; "
        f"summary in {output / 'summary.csv'}"
    )


def _driver_options(values: list[str], flag: str = "--driver-option") -> dict:
    """``KEY=VALUE`` settings: true/false, whole numbers and numbers become themselves."""
    from .errors import InputError

    out: dict = {}
    for item in values:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise InputError(None, f"{flag} takes KEY=VALUE, got {item!r}")
        low = raw.lower()
        if low in ("true", "yes", "on"):
            out[key] = True
        elif low in ("false", "no", "off"):
            out[key] = False
        else:
            try:
                out[key] = int(raw)
            except ValueError:
                try:
                    out[key] = float(raw)
                except ValueError:
                    out[key] = raw
    return out


@app.command()
def shape(
    performance: PerfArg,
    output: Annotated[Path, typer.Option("--output", "-o", help="Performance file to write.")],
    exaggerate: Annotated[
        float | None, typer.Option("--exaggerate", help="Gain of the lower bands (> 1 larger).")
    ] = None,
    calm: Annotated[
        float | None, typer.Option("--calm", help="Gain of the finest band (< 1 smoother).")
    ] = None,
    smooth: Annotated[
        str | None, typer.Option("--smooth", help="Kochanek-Bartels between cues: tcb=T,C,B.")
    ] = None,
    timewarp: Annotated[
        float | None, typer.Option("--timewarp", help="Multiply every cue time by F.")
    ] = None,
) -> None:
    """Shape a performance: exaggerate, calm, smooth between cues, timewarp.

    Example: melomotion shape perf.json --exaggerate 1.3 --smooth tcb=0,0,0 -o shaped.json
    """
    from ._io import check_writable
    from .errors import InputError
    from .motion.shaping import shape as run
    from .performance import load_performance

    check_writable(output, performance)
    tcb = None
    if smooth is not None:
        try:
            key, _, vals = smooth.partition("=")
            if key != "tcb":
                raise ValueError
            tcb = tuple(float(x) for x in vals.split(","))
            if len(tcb) != 3:
                raise ValueError
        except ValueError:
            raise InputError(None, f"--smooth takes tcb=T,C,B, got {smooth!r}") from None
    out = run(
        load_performance(performance),
        exaggerate=exaggerate,
        calm=calm,
        smooth=tcb,
        timewarp=timewarp,
    )
    out.save(output)
    _console(stderr=True).print(f"wrote {output}: {len(out.cues)} cues")


@app.command()
def inputs() -> None:
    """List this machine's audio inputs (what listen --device and --channel take) and MIDI
    inputs (listen --midi-in, --tap-midi, --msc-in).

    Example: melomotion inputs
    """
    from .live.listen import list_inputs
    from .live.midi import list_midi_inputs

    out = _console()
    _listing(
        out,
        "audio inputs",
        list_inputs,
        ("--device", "name", "channels", "rate (Hz)", "host", "default"),
        lambda d: (
            str(d["index"]),
            d["name"],
            f"1-{d['channels']}",
            str(d["rate"]),
            d["host"],
            "yes" if d["default"] else "",
        ),
        "no audio inputs found: is the sound card or audio interface plugged in?",
    )
    _listing(
        out,
        "MIDI inputs",
        list_midi_inputs,
        ("--midi-in / --tap-midi / --msc-in",),
        lambda name: (name,),
        "no MIDI inputs found: is the keyboard or interface plugged in?",
    )


def _listing(out, what: str, fetch, columns, row, none: str) -> None:
    """One listing of ``melomotion inputs``: a table of what ``fetch()`` finds (``row`` makes
    each one's cells), ``none`` where it finds nothing, or why it cannot look."""
    from rich.table import Table

    from .errors import InputError

    try:
        found = fetch()
    except InputError as exc:
        out.print(f"{what}: {exc}")
        return
    if not found:
        out.print(none)
        return
    t = Table(title=f"{what[0].upper()}{what[1:]} ({len(found)})", title_justify="left")
    for col in columns:
        t.add_column(col)
    for item in found:
        t.add_row(*row(item))
    out.print(t)


@app.command()
def drivers(
    ports: Annotated[
        bool, typer.Option("--ports", help="List this machine's serial ports instead.")
    ] = False,
) -> None:
    """List the servo-controller drivers and their settings, or the serial ports (--ports).

    Example: melomotion drivers --ports
    """
    from rich.table import Table

    from .drivers import DRIVERS, get_driver, list_ports

    if ports:
        found = list_ports()
        t = Table(title=f"Serial ports ({len(found)})", title_justify="left")
        for col in ("device", "description", "hardware id"):
            t.add_column(col)
        for p in found:
            t.add_row(p["device"], p["description"], p["hwid"])
        _console().print(t)
        if not found:
            _console().print("no serial ports found: is the controller plugged in and powered?")
        return

    t = Table(title="Drivers", title_justify="left")
    for col in ("driver", "default baud", "speed control", "robot calibration key", "what"):
        t.add_column(col)
    for name in DRIVERS:
        cls = get_driver(name)
        t.add_row(
            name,
            str(cls.default_baud),
            "yes" if cls.speed_control else "ramps of set-points",
            cls.controller if name != "sim" else "(all joints)",
            cls.description,
        )
    _console().print(t)
    _console().print(
        "Driver options (-O KEY=VALUE): maestro protocol=compact|pololu crc=true "
        "device=12 probe=false; ssc32/dynamixel probe=false; rcb1 ack=false"
    )


@app.command()
def play(
    performance: PerfArg,
    driver: Annotated[
        str, typer.Option("--driver", "-d", help="sim, asc16, ssc32, maestro, rcb1 or dynamixel.")
    ] = "sim",
    port: Annotated[
        str | None,
        typer.Option(
            "--port",
            "-p",
            help="Serial device, e.g. /dev/ttyUSB0 (melomotion drivers --ports lists them).",
        ),
    ] = None,
    port_url: Annotated[
        str | None,
        typer.Option(
            "--port-url",
            help="A pyserial URL instead of a device (loop://, "
            "socket://...; for tests and bridges).",
        ),
    ] = None,
    baud: Annotated[
        int | None, typer.Option("--baud", help="Baud rate (default: the driver's).")
    ] = None,
    audio: Annotated[
        Path | None, typer.Option("--audio", help="Audio file to play (default: the song).")
    ] = None,
    no_audio: Annotated[bool, typer.Option("--no-audio", help="Play without sound.")] = False,
    audio_offset_ms: Annotated[
        float, typer.Option("--audio-offset-ms", help="Shift motion against the sound.")
    ] = 0.0,
    dry_run: Annotated[
        bool,
        typer.Option("--dry-run", help="Plan and print the per-cue plan; send nothing."),
    ] = False,
    json_out: Annotated[
        bool, typer.Option("--json", help="With --dry-run: the plan as JSON on stdout.")
    ] = False,
    sink: Annotated[
        str, typer.Option("--sink", help="Audio output: sounddevice or fake (no sound card).")
    ] = "sounddevice",
    driver_option: Annotated[
        list[str], typer.Option("--driver-option", "-O", help="Driver setting KEY=VALUE.")
    ] = [],  # noqa: B006
) -> None:
    """Play a performance on a servo controller in sync with the song.

    Every move is sent as simulate predicts it (the commanded trajectory): to the end, as one
    command with its speed or, on controllers without speed commands, as a ramp of set-points.

    Example: melomotion play perf.json --driver ssc32 --port /dev/ttyUSB0 --baud 115200
    """
    from .drivers import check_port, get_driver
    from .errors import InputError
    from .performance import load_performance
    from .show import ShowError, plan_show, run_show

    perf = load_performance(performance)
    cls = get_driver(driver)
    opts = _driver_options(driver_option)
    if baud is not None and not 300 <= baud <= 10_000_000:
        raise InputError(None, f"--baud must be 300..10000000, got {baud}")
    if port and port_url:
        raise InputError(None, "give --port (a device) or --port-url, not both")
    needs_port = cls.name != "sim" and not dry_run
    if needs_port and not (port or port_url):
        raise InputError(
            None,
            f"driver {driver} needs --port (a serial device; see 'melomotion drivers --ports')",
        )
    if port and needs_port:
        check_port(port)  # before any audio is rendered: a wrong port fails at once

    def make():
        try:
            return cls(perf.robot, port_url or port, baud=baud, allow_url=bool(port_url), **opts)
        except TypeError as exc:
            raise InputError(None, f"driver {driver}: {exc}") from None

    src = None
    if not no_audio and not dry_run:  # the song to play, checked before the show is planned
        from .music.synth import audio_path

        src = audio or (Path(perf.source["path"]) if perf.source.get("path") else None)
        if src is None:
            raise InputError(performance, "names no song to play; pass --audio FILE or --no-audio")
        src = audio_path(src)
    err = _console(stderr=True)
    plan = plan_show(perf, make)
    summary = plan.commands.summary()
    if dry_run and json_out:
        import json

        doc = {
            "driver": plan.driver,
            "baud": plan.baud,
            "commands": len(plan.dispatches),
            "bytes": plan.bytes,
            "preroll_s": plan.preroll,
            "wire_busy": plan.utilisation(),
            "summary": summary,
            "passages": [
                {"start": p.start, "end": p.end, "merged": p.merged, "reason": p.reason}
                for p in plan.passages
            ],
            "cues": [c.to_dict() for c in plan.cue_plans],
        }
        sys.stdout.write(json.dumps(doc, indent=1) + "\n")
        return
    err.print(
        f"plan: {len(plan.dispatches)} commands ({plan.cues_in} cues), {plan.bytes} bytes at "
        f"{plan.baud} baud, wire busy {plan.utilisation():.0%}, pre-roll {plan.preroll:.3f} s"
    )
    err.print(
        f"cues: {summary['cues'] - summary['late'] - summary['merged']} on time, "
        f"{summary['late']} late (worst {summary['worst_lateness_ms']:.0f} ms), "
        f"{summary['merged']} merged into the next"
    )
    for p in plan.passages:
        why = "the wire cannot carry them" if p.reason == "bandwidth" else "no time to move"
        err.print(f"thinned {p.start:.2f}-{p.end:.2f} s: {p.merged} cues merged ({why})")
    if dry_run:
        _print_cue_plan(_console(), plan, perf)
        return
    player = None
    if not no_audio:
        from .music.synth import song_audio
        from .show.audio import FakeSink, Player, SoundDeviceSink

        samples, sr, how = song_audio(src)
        err.print(f"audio: {src} ({how}, {len(samples) / sr:.1f} s)")
        out = FakeSink() if sink == "fake" else SoundDeviceSink()
        player = Player(samples, sr, out, offset=audio_offset_ms / 1000)
    live = _show_progress(err, pose=cls.name == "sim")
    try:
        log = run_show(perf, make, player=player, progress=live, plan=plan)
    except ShowError as exc:
        err.print(f"melomotion: {exc}", markup=False)
        raise typer.Exit(exc.code) from None
    if err.is_terminal:
        err.print()
    st = log.stats()
    pace = player.pace() if player is not None else None
    if pace is not None and pace > UNPACED:
        err.print(
            f"done: {log.sent} commands. The audio output is not paced: it took the song at "
            f"{pace:.0f}x real time (a null sound device?), so the show ran on a clock that is "
            "not the music's and its dispatch timing is not meaningful; use a sound card, or "
            "--sink fake to rehearse on a simulated audio clock"
        )
        return
    err.print(
        f"done: {log.sent} commands, dispatch error p50 {st['p50_ms']:.2f} ms, "
        f"p99 {st['p99_ms']:.2f} ms, max {st['max_ms']:.2f} ms; {summary['late']} cues landed "
        f"late (worst {summary['worst_lateness_ms']:.0f} ms)"
    )


def _print_cue_plan(out, plan, perf) -> None:
    from rich.table import Table

    t = Table(
        title="Per-cue plan (times in s; lateness: landing minus note, ms)", title_justify="left"
    )
    for col in ("cue", "note", "depart", "land", "late ms", "status", "joints"):
        t.add_column(col, justify="left" if col in ("status", "joints") else "right")
    for c in plan.cue_plans:
        cue = perf.cues[c.cue]
        status = c.status + (f" into {c.merged_into}" if c.merged_into is not None else "")
        if c.escalated:
            status += " (at the joints' limits)"
        t.add_row(
            str(c.cue),
            f"{c.t:.3f}",
            "-" if c.status == "merged" else f"{c.depart:.3f}",
            "-" if c.land is None else f"{c.land:.3f}",
            "-" if c.lateness is None else f"{max(c.lateness, 0.0) * 1e3:.0f}",
            status,
            ", ".join(cue.targets),
        )
    out.print(t)


def _capabilities(driver: str, robot):
    """What the named driver can be told, for planning without a port (simulate, evaluate)."""
    from .drivers import get_driver

    cls = get_driver(driver)
    try:
        return cls(robot, serial=object()).capabilities()
    except Exception as exc:  # noqa: BLE001 - a driver the robot has no calibration for
        from .errors import InputError

        raise InputError(None, f"--driver {driver}: {exc}") from None


def _show_progress(console, *, pose: bool = False):
    """A progress line: time, command count, worst dispatch error, and (sim) the pose. On a
    terminal it rewrites itself 5 times a second; elsewhere one line a second."""
    import time as _time

    state = {"last": 0.0}
    every = 0.2 if console.is_terminal else 1.0

    def update(log, k):
        now = _time.monotonic()
        if now - state["last"] < every and k + 1 < len(log.plan.dispatches):
            return
        state["last"] = now
        worst = max((abs(e) for e in log.errors), default=0.0) * 1e3
        d = log.plan.dispatches[k]
        line = (
            f"{d.t:8.2f} s  command {k + 1}/{len(log.plan.dispatches)}  worst error {worst:.2f} ms"
        )
        if pose:
            line += "  " + " ".join(f"{n} {v:+.1f}" for n, v in d.positions.items())
        if console.is_terminal:
            console.print("\r" + line, end="", markup=False)
        elif pose:
            console.print(line, markup=False)

    return update


def _listen_checks(
    midi_in, midi_file, cues, osc, msc_in, seconds, baud, port, port_url, driver, input_file, device
):
    """``listen``'s arguments checked before anything opens: (driver class, OSC address)."""
    from .drivers import check_port, get_driver
    from .errors import InputError

    given = {
        "--input-file": input_file,
        "--device": device,
        "--midi-in": midi_in,
        "--midi-file": midi_file,
        "--cues": cues,
    }
    sources = [name for name, x in given.items() if x is not None]
    if not sources:
        raise InputError(
            None,
            "give one of --input-file FILE, --device NAME, --midi-in PORT, --midi-file FILE "
            "or --cues FILE",
        )
    if len(sources) > 1:
        raise InputError(None, f"give one source to listen to, not {' and '.join(sources)}")
    if msc_in and cues is None:
        raise InputError(None, "--msc-in fires cues: give --cues FILE too")
    if osc and cues is None and input_file is None and device is None:
        raise InputError(
            None,
            "--osc hears a desk: give --cues FILE too (it fires cues), or --input-file or "
            "--device (it taps the beat)",
        )
    if cues is not None and not (osc or msc_in):
        raise InputError(None, "--cues needs --osc HOST:PORT or --msc-in PORT to hear the desk")
    if seconds is not None and not 0 < seconds <= 24 * 3600:
        raise InputError(None, f"--seconds must be > 0 and at most a day, got {seconds:g}")
    if baud is not None and not 300 <= baud <= 10_000_000:
        raise InputError(None, f"--baud must be 300..10000000, got {baud}")
    if port and port_url:
        raise InputError(None, "give --port (a device) or --port-url, not both")
    cls = get_driver(driver)
    if cls.name != "sim" and not (port or port_url):
        raise InputError(None, f"driver {driver} needs --port (see 'melomotion drivers --ports')")
    if port:
        check_port(port)
    osc_addr = None
    if osc is not None:
        host, sep, num = osc.rpartition(":")
        if not sep or not host or not num.isdigit() or not 0 < int(num) < 65536:
            raise InputError(None, f"--osc takes HOST:PORT, e.g. 127.0.0.1:9000, got {osc!r}")
        osc_addr = (host, int(num))
    return cls, osc_addr


def _osc_desks(osc_addr, osc_allow) -> list[str] | None:
    """``--osc-allow``'s addresses checked: ``None`` (this machine only) or the desks' IPs. OSC
    has no login and a GO moves the robot, so a port open to the network needs them."""
    import ipaddress

    from .errors import InputError

    if osc_allow is not None and osc_addr is None:
        raise InputError(None, "--osc-allow says whose OSC is heard: give --osc HOST:PORT too")
    if osc_allow is None:
        host = osc_addr[0] if osc_addr else "127.0.0.1"
        try:
            local = host == "localhost" or ipaddress.ip_address(host).is_loopback
        except ValueError:
            local = False
        if not local:
            raise InputError(
                None,
                f"--osc {host} is open to the network and OSC has no login: give --osc-allow "
                "with the desks' IP addresses",
            )
        return None
    desks = [a.strip() for a in osc_allow.split(",") if a.strip()]
    for a in desks:
        try:
            ipaddress.ip_address(a)
        except ValueError:
            raise InputError(None, f"--osc-allow takes IP addresses, got {a!r:.60}") from None
    if not desks or len(desks) > 64:
        raise InputError(None, "--osc-allow takes 1 to 64 IP addresses")
    return desks


def _desk(control, osc, osc_addr, desks, err, commands: str):
    """``--osc``: the OSC server driving ``control`` (a cue list's, or the listener's), bound
    before anything moves (a port in use is a one-line error), its address said."""
    from .errors import InputError
    from .live.show_control import serve_osc

    try:
        server = serve_osc(control, *osc_addr, allow=desks)
    except OSError as exc:
        raise InputError(None, f"cannot listen for OSC on {osc}: {exc.strerror or exc}") from None
    err.print(
        f"OSC: {commands}, /stop, /home on "
        f"{server.server_address[0]}:{server.server_address[1]}, heard from "
        + (", ".join(desks) if desks else "this machine only")
    )
    return server


def _tap_keys(taps, stop, err) -> None:
    """``listen --tap``: put in the queue ``taps`` the ``time.monotonic()`` of each line read
    from the terminal (each Enter a beat tapped), from a daemon thread, until ``stop`` or the
    input ends."""
    import sys
    import threading
    import time

    def read():
        for _line in sys.stdin:
            if stop.is_set():
                return
            taps.put(time.monotonic())

    threading.Thread(target=read, daemon=True).start()
    err.print("tap: press Enter on the beat as the music plays, a few times; tap again to correct")


@app.command()
def listen(  # noqa: C901 - one command wiring four live sources; each branch is a few lines
    robot: Annotated[str, typer.Option("--robot", "-r", help="Robot name or YAML file.")],
    driver: Annotated[
        str, typer.Option("--driver", "-d", help="sim, asc16, ssc32, maestro, rcb1 or dynamixel.")
    ] = "sim",
    port: Annotated[
        str | None, typer.Option("--port", "-p", help="Serial device, e.g. /dev/ttyUSB0.")
    ] = None,
    port_url: Annotated[
        str | None, typer.Option("--port-url", help="A pyserial URL instead of a device.")
    ] = None,
    baud: Annotated[
        int | None, typer.Option("--baud", help="Baud rate (default: the driver's).")
    ] = None,
    input_file: Annotated[
        Path | None,
        typer.Option(
            "--input-file",
            help="Listen to a recording streamed at real-time pace (rehearsal, tests).",
        ),
    ] = None,
    device: Annotated[
        str | None,
        typer.Option(
            "--device",
            help="Listen to a sound-card input (name or number; `melomotion inputs` lists them): "
            "a mixing desk's feed or a close microphone (a distant one in a hall misses beats).",
        ),
    ] = None,
    channel: Annotated[
        int | None,
        typer.Option(
            "--channel",
            help="Input channel, from 1 (a sound card: default 1; --input-file: default all "
            "channels mixed).",
        ),
    ] = None,
    pace: Annotated[
        float,
        typer.Option("--pace", help="With --input-file: x real time (0: as fast as it computes)."),
    ] = 1.0,
    tempo: Annotated[
        float | None,
        typer.Option(
            "--tempo",
            help="With --input-file or --device: the music's beat, roughly (bpm); the robot "
            "dances at that level (a jig's dotted quarter, not two eighths), within 30 % of it.",
        ),
    ] = None,
    tap: Annotated[
        bool,
        typer.Option(
            "--tap",
            help="With --input-file or --device: tap the beat with Enter as the music plays; "
            "from the second tap the robot takes the tempo and the phase tapped.",
        ),
    ] = False,
    tap_midi: Annotated[
        str | None,
        typer.Option(
            "--tap-midi",
            help="With --input-file or --device: a MIDI input (a pad, a foot switch) whose "
            "note-ons and pedal presses tap the beat, as --tap's Enter.",
        ),
    ] = None,
    idle: Annotated[
        str,
        typer.Option(
            "--idle",
            help="With --input-file or --device: at rest in a silence, still at home (none) or "
            "breathing, as the offline modes' --idle.",
        ),
    ] = "none",
    auto_gain: Annotated[
        bool,
        typer.Option(
            "--auto-gain",
            help="With --input-file or --device: hear the input at one level whatever the sound "
            "card's gain (the beat network hears a quieter input differently).",
        ),
    ] = False,
    count_in: Annotated[
        int,
        typer.Option(
            "--count-in",
            help="With --tap, --tap-midi or --osc: the beats tapped in a silence before the "
            "music (a band's count-in, 2-8); the robot's move lands on the next one, as the "
            "music comes in.",
        ),
    ] = 0,
    midi_in: Annotated[
        str | None,
        typer.Option("--midi-in", help="MIDI input port (mido/rtmidi): notes drive the robot."),
    ] = None,
    follow: Annotated[
        Path | None,
        typer.Option(
            "--follow",
            help="With --midi-in: play this performance to the port's MIDI clock, start, stop "
            "and song position (a DAW's tempo and transport).",
        ),
    ] = None,
    bpm: Annotated[
        float | None,
        typer.Option(
            "--bpm",
            help="With --follow: the tempo the performance was made at (default: its song's "
            "tempo map, kept in the performance).",
        ),
    ] = None,
    midi_file: Annotated[
        Path | None,
        typer.Option(
            "--midi-file",
            help="Rehearse: stream a MIDI file's notes at real-time pace, as --midi-in would "
            "(with --follow: its clock, at its own tempo map, as a DAW playing it sends).",
        ),
    ] = None,
    cues: Annotated[
        Path | None,
        typer.Option("--cues", help="Cue list (YAML: cues: [{number, performance}]) to fire."),
    ] = None,
    osc: Annotated[
        str | None,
        typer.Option(
            "--osc",
            help="Hear a desk's OSC on HOST:PORT: with --cues it fires cues (/melomotion/go N); "
            "with --input-file or --device it taps the beat (/melomotion/tap) or stops (/stop).",
        ),
    ] = None,
    osc_allow: Annotated[
        str | None,
        typer.Option(
            "--osc-allow",
            help="With --osc: the desks' IP addresses (comma-separated) whose OSC is heard "
            "(default: this machine only).",
        ),
    ] = None,
    msc_in: Annotated[
        str | None,
        typer.Option("--msc-in", help="With --cues: MIDI input port for MIDI Show Control."),
    ] = None,
    msc_device: Annotated[
        int, typer.Option("--msc-device", help="MSC device ID to answer (127: every message).")
    ] = 127,
    log_file: Annotated[
        Path | None,
        typer.Option(
            "--log",
            help="JSON lines: the clock, each note, onset, pitch and beat heard, each command.",
        ),
    ] = None,
    seconds: Annotated[
        float | None, typer.Option("--seconds", help="Stop after this long (default: Ctrl-C).")
    ] = None,
) -> None:
    """Perform live: the robot dances to music as it is heard (a sound-card input, or a recording
    streamed at real-time pace), plays the notes of a MIDI input as they come, or lets a
    show-control desk (OSC, MIDI Show Control) fire prepared performances by cue number.

    Examples: melomotion listen --robot al5a --input-file song.wav --log live.jsonl
    melomotion listen --robot al5a --input-file jig.wav --tempo 116
    melomotion listen --robot al5a --device 2 --tap   (press Enter on the beat, a few times)
    melomotion listen --robot al5a --device 2 --tap --count-in 4   (four beats, then the band)
    melomotion listen --robot al5a --device 2 --idle breathing   (it breathes between songs)
    melomotion listen --robot al5a --device 2 --osc 127.0.0.1:9000   (a desk's /melomotion/tap)
    melomotion listen --robot al5a --device 2 --tap-midi "FS-1"   (a foot switch taps the beat)
    melomotion listen --robot al5a --driver ssc32 --port /dev/ttyUSB0 --device 2 --channel 1
    melomotion listen --robot al5a --driver ssc32 --port /dev/ttyUSB0 --midi-in "KeyStep"
    melomotion listen --robot khr1 --cues show.yaml --osc 127.0.0.1:9000 --log show.jsonl
    melomotion listen --robot khr1 --cues show.yaml --osc 0.0.0.0:53000 --osc-allow 10.0.0.20
    Ctrl-C (or /melomotion/stop, MSC STOP) homes the robot slowly.
    """
    import queue
    import threading
    import time

    from ._io import check_writable
    from .errors import InputError
    from .live import CueList, LiveLog, QueuePort, ShowControl, run_midi
    from .robots import load_robot

    cls, osc_addr = _listen_checks(
        midi_in,
        midi_file,
        cues,
        osc,
        msc_in,
        seconds,
        baud,
        port,
        port_url,
        driver,
        input_file,
        device,
    )
    if channel is not None and not (input_file or device):
        raise InputError(
            None, "--channel picks an audio input's channel: give --device or --input-file"
        )
    if channel is not None and channel < 1:
        raise InputError(None, f"an input channel is counted from 1, not {channel}")
    if tempo is not None:
        from .live.listen import check_tempo

        if not (input_file or device):
            raise InputError(
                None, "--tempo is the tempo to listen for: give --device or --input-file"
            )
        check_tempo(tempo)
    if tap and not (input_file or device):
        raise InputError(None, "--tap taps the beat of music heard: give --device or --input-file")
    if tap_midi is not None and not (input_file or device):
        raise InputError(
            None, "--tap-midi taps the beat of music heard: give --device or --input-file"
        )
    if auto_gain and not (input_file or device):
        raise InputError(
            None, "--auto-gain sets the level of music heard: give --device or --input-file"
        )
    if idle != "none":
        from .live.listen import check_idle

        check_idle(idle)
        if not (input_file or device):
            raise InputError(
                None,
                "--idle is what the robot does in music's silences: give --device or --input-file",
            )
    if count_in:
        from .live.listen import check_count_in

        check_count_in(count_in)
        if not (input_file or device):
            raise InputError(
                None, "--count-in counts in music to be heard: give --device or --input-file"
            )
        if not (tap or tap_midi is not None or osc):
            raise InputError(
                None, "--count-in is tapped: give --tap, --tap-midi or --osc to tap it with"
            )
    if (tap or tap_midi is not None) and input_file and pace == 0:
        raise InputError(None, "--tap needs the music at real-time pace, not --pace 0")
    desks = _osc_desks(osc_addr, osc_allow) if (osc_addr or osc_allow) else None
    if not 0 <= pace <= 100:
        raise InputError(None, f"--pace must be 0..100, got {pace:g}")
    if log_file is not None:
        check_writable(log_file)
    perf_follow, follow_bpm = None, None
    if follow is not None:
        from .performance import load_performance

        if midi_in is None and midi_file is None:
            raise InputError(
                None,
                "--follow plays to a DAW's clock: give --midi-in PORT too (or --midi-file F to "
                "rehearse to F's tempo)",
            )
        from .live.clock_follow import song_tempo

        perf_follow = load_performance(follow)
        try:
            tempo, assumed = song_tempo(perf_follow, bpm)
        except InputError as exc:  # --bpm, or the performance's own tempo map
            if bpm is not None:
                raise InputError(None, f"--bpm: {exc.problem}") from None
            raise InputError(follow, exc.problem) from None
        if assumed:
            _console(stderr=True).print(
                f"{follow}: the performance does not say its song's tempo (made before "
                f"performances kept it): followed as made at {tempo[0][1]:g} bpm; give --bpm",
                markup=False,
            )
        follow_bpm = bpm
    cue_list = CueList.load(cues) if cues is not None else None
    bot = cue_list.performances[next(iter(cue_list.performances))].robot if cue_list else None
    bot = bot or (perf_follow.robot if perf_follow is not None else None) or load_robot(robot)
    if cue_list is not None and bot.name != load_robot(robot).name:
        raise InputError(cues, f"its performances are for robot {bot.name!r}, not {robot!r}")

    def make():
        return cls(bot, port_url or port, baud=baud, allow_url=bool(port_url))

    midi_port = None
    if midi_in is not None or msc_in is not None or tap_midi is not None:
        name = midi_in or msc_in or tap_midi
        try:
            import mido

            from .live.midi import quiet_stderr

            with quiet_stderr():  # ALSA's own line where there is no sequencer: ours says it
                midi_port = mido.open_input(name)
        except ImportError:
            raise InputError(
                None, "live MIDI needs mido and python-rtmidi: pip install 'melomotion[live]'"
            ) from None
        except Exception as exc:  # noqa: BLE001 - rtmidi raises its own kinds; one line
            from .live.midi import midi_inputs_said

            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            said = midi_inputs_said()
            raise InputError(
                None, f"cannot open MIDI input {name!r}: {first}" + (f" ({said})" if said else "")
            ) from None
    # a missing input or a bad file is a one-line error before anything moves or is written
    if device is not None:
        from .live.listen import check_input

        check_input(device, channel or 1)
    elif input_file is not None:
        from .live.listen import read_clip

        read_clip(input_file, channel)
    elif midi_file is not None:
        from .music import read_song

        read_song(midi_file)
    err = _console(stderr=True)
    log = LiveLog(log_file, keep=False, tell=_telling(err))
    stop = threading.Event()
    workers: list = []  # what runs in its own thread
    threads: list[threading.Thread] = []
    failures: list[BaseException] = []
    heard: dict = {}  # what listening heard, for the summary
    control = None
    server = None
    try:
        if cue_list is not None:
            control = ShowControl(cue_list, make, log=log)
            err.print(
                f"cue list: {len(cue_list.performances)} cues "
                f"({', '.join(cue_list.performances)}), planned"
            )
            if osc_addr is not None:
                server = _desk(control, osc, osc_addr, desks, err, "/melomotion/go N, /resume N")
                workers.append(server.serve_forever)
            if midi_port is not None:
                from .live.show_control import run_msc

                workers.append(lambda: run_msc(control, midi_port, device=msc_device, stop=stop))
                err.print(f"MSC: device {msc_device} on {msc_in}")
        elif input_file is not None or device is not None:
            from .live.listen import listen_device, listen_file

            taps = queue.SimpleQueue() if (tap or osc_addr or tap_midi) else None
            if osc_addr is not None:  # a desk taps the beat (and stops), before anything moves
                from .live.show_control import ListenControl

                desk = ListenControl(taps, stop, log=log)
                server = _desk(desk, osc, osc_addr, desks, err, "/melomotion/tap (a beat)")
                workers.append(server.serve_forever)
            drv = make()
            drv.open()
            if tap:
                _tap_keys(taps, stop, err)
            if midi_port is not None:  # --tap-midi: a pad or a foot switch taps the beat
                from .live.midi import run_taps

                workers.append(lambda: run_taps(midi_port, taps, stop))
                err.print(f"tap: each note or pedal press on MIDI input {tap_midi} is a beat")
            if input_file is not None:

                def hear():
                    try:
                        heard["dance"] = listen_file(
                            input_file,
                            drv,
                            log=log,
                            pace=pace,
                            stop=stop,
                            channel=channel,
                            tempo=tempo,
                            taps=taps,
                            count_in=count_in,
                            idle=idle,
                            auto_gain=auto_gain,
                        )
                    finally:
                        stop.set()
            else:

                def hear():
                    try:
                        heard["dance"] = listen_device(
                            drv,
                            device=device,
                            channel=channel or 1,
                            log=log,
                            stop=stop,
                            tempo=tempo,
                            taps=taps,
                            count_in=count_in,
                            idle=idle,
                            auto_gain=auto_gain,
                        )
                    finally:
                        stop.set()

            workers.append(hear)
            err.print(f"listening: {input_file or device} -> {drv.name}; Ctrl-C homes the robot")
        else:
            drv = make()
            drv.open()
            if midi_file is not None:
                port_ = QueuePort()

                def feed():
                    import mido

                    try:
                        if follow is not None:  # the file's clock, as a DAW playing it sends
                            from .live.clock_follow import daw_clock
                            from .music import read_song

                            t0 = time.perf_counter()
                            for t, msg in daw_clock(read_song(midi_file)):
                                if stop.wait(max(t0 + t - time.perf_counter(), 0.0)):
                                    break
                                port_.send(msg)
                            return
                        for msg in mido.MidiFile(str(midi_file)).play():
                            if stop.is_set():
                                break
                            port_.send(msg)
                    finally:
                        port_.close()

                workers.append(feed)
                source = port_
            else:
                source = midi_port

            if follow is not None:
                from .live import ClockFollower, follow_clock

                follower = ClockFollower(perf_follow, drv, bpm=follow_bpm, log=log)

                def drive():
                    try:
                        follow_clock(source, follower, stop=stop)
                    finally:
                        stop.set()
            else:

                def drive():
                    try:
                        run_midi(source, drv, log=log, stop=stop)
                    finally:
                        stop.set()

            workers.append(drive)
            err.print(f"listening: {midi_in or midi_file} -> {drv.name}; Ctrl-C homes the robot")

        def guarded(fn):
            def run():
                try:
                    fn()
                except BaseException as exc:  # noqa: BLE001 - re-raised in the main thread
                    failures.append(exc)
                    stop.set()

            return run

        threads = [threading.Thread(target=guarded(fn), daemon=True) for fn in workers]
        for w in threads:
            w.start()
        deadline = time.monotonic() + seconds if seconds is not None else None
        while not stop.is_set() and (deadline is None or time.monotonic() < deadline):
            time.sleep(0.05)
    except KeyboardInterrupt:
        err.print("interrupted (Ctrl-C): the robot goes home")
    finally:
        stop.set()
        if server is not None:
            server.shutdown()
        for w in threads:
            w.join(timeout=5)
        if control is not None:
            control.close()
        elif cue_list is None and "drv" in locals():
            drv.close(home=True)
        log.close()
        if midi_port is not None:
            midi_port.close()
    if failures:
        raise failures[0]
    d = heard.get("dance")
    if d is not None:
        import math

        from .live.listen import LEVEL_REF_DB, QUIET_INPUT_DB, SILENCE_DB

        err.print(
            f"heard: {len(d.onsets)} onsets ({len(d.melody)} with a pitch), {len(d.sent)} moves "
            f"on predicted beats, {d.sways} sways while the beat was lost, "
            + (f"{d.breaths} breaths at rest, " if d.idle == "breathing" else "")
            + f"last tempo {d.bpm:.0f} bpm"
        )
        level = d.stream.last_level_db
        loudest = 20 * math.log10(max(d.loudest, 1e-12))
        if level is not None:
            err.print(
                f"input level {level:.0f} dBFS (its loudest 0.8 s of the last 8 s; its loudest "
                f"frame {loudest:.0f})"
                + (f"; heard at {LEVEL_REF_DB:g} (--auto-gain)" if d.auto_gain else "")
            )
        if loudest < QUIET_INPUT_DB:
            err.print(
                f"warning: the input is quiet (its loudest {loudest:.0f} dBFS): raise the sound "
                f"card's input gain; under {SILENCE_DB:.0f} dBFS it is heard as silence"
            )
        if d.dropped_s > 0:
            err.print(
                f"warning: the sound card dropped {d.dropped_s:.2f} s of input (the machine was "
                "busy); it was heard as silence, so the beat stayed on time"
            )
    err.print("done: the robot is home")


@app.command()
def studio(
    port: Annotated[int, typer.Option("--port", help="TCP port (0: any free one).")] = 8765,
    host: Annotated[
        str,
        typer.Option("--host", help="Address to bind (default: this machine only)."),
    ] = "127.0.0.1",
    data: Annotated[
        Path, typer.Option("--data", help="Folder for songs, scenarios, performances.")
    ] = Path("melomotion-studio"),
    open_browser: Annotated[bool, typer.Option("--open", help="Open the browser.")] = False,
    workers: Annotated[
        int, typer.Option("--workers", help="Jobs (analysis, generation) that run at once.")
    ] = 2,
) -> None:
    """Start the studio web app: build scenarios, load songs, generate, watch and perform.

    Every request needs the per-run token in the printed URL (open that URL; it is kept as a
    cookie). Example: melomotion studio --port 8765 --open
    """
    import secrets
    import socket

    from .errors import InputError

    try:
        import uvicorn

        from .studio.app import create_app
    except ImportError:
        raise InputError(None, "the studio needs: pip install 'melomotion[studio]'") from None
    if not 0 <= port <= 65535:
        raise InputError(None, f"--port must be 0..65535, got {port}")
    if not 1 <= workers <= 16:
        raise InputError(None, f"--workers must be 1..16, got {workers}")
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        if exc.errno == 98:
            raise InputError(
                None,
                f"port {port} on {host} is taken (another studio?); use --port 0 for a free one",
            ) from None
        raise InputError(None, f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    sock.listen(64)
    port = sock.getsockname()[1]
    token = secrets.token_urlsafe(24)
    names = {f"{host}:{port}"}
    if host in ("127.0.0.1", "::1", "localhost"):
        names |= {f"127.0.0.1:{port}", f"localhost:{port}", f"[::1]:{port}"}
    shown = f"[{host}]" if ":" in host else host
    url = f"http://{shown}:{port}/?token={token}"
    app_ = create_app(data, token=token, hosts=sorted(names), workers=workers)
    config = uvicorn.Config(app_, log_level="warning")
    server = uvicorn.Server(config)
    err = _console(stderr=True)

    async def announce():
        import asyncio

        while not server.started:
            await asyncio.sleep(0.02)
        err.print(f"studio: {url}  (data in {data})", markup=False)
        if open_browser:
            import webbrowser

            if not webbrowser.open(url):
                err.print("--open: no browser found here; open the URL above yourself")

    async def serve():
        import asyncio

        task = asyncio.create_task(announce())
        await server.serve(sockets=[sock])
        task.cancel()

    import asyncio

    asyncio.run(serve())


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return (and, as a script, exit with) the exit code."""
    try:  # typer >= 0.2x carries its own copy of click
        from typer import _click as click
    except ImportError:  # pragma: no cover - older typer uses the click package
        import click

    from .errors import MelomotionError

    exits = (typer.Exit, getattr(click.exceptions, "Exit", typer.Exit))
    aborts = (typer.Abort, getattr(click.exceptions, "Abort", typer.Abort))
    no_args = getattr(click.exceptions, "NoArgsIsHelpError", None) or typer.Exit
    args = sys.argv[1:] if argv is None else argv
    code = 0
    try:
        rv = app(args=args, prog_name="melomotion", standalone_mode=False)
        code = rv if isinstance(rv, int) else 0
    except exits as exc:
        code = exc.exit_code
    except aborts:
        sys.stderr.write("melomotion: aborted\n")
        code = 130
    except no_args:  # bare 'melomotion': the help was shown
        code = 0
    except click.exceptions.ClickException as exc:  # usage errors: bad option, missing argument
        ctx = getattr(exc, "ctx", None)
        where = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
        sys.stderr.write(f"melomotion: error: {exc.format_message()}{where}\n")
        code = 2
    except MelomotionError as exc:
        sys.stderr.write(f"melomotion: error: {exc}\n")
        code = 2
    except KeyboardInterrupt:
        sys.stderr.write("melomotion: interrupted\n")
        code = 130
    except BrokenPipeError:  # output piped into `head` and closed early
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - keep the interpreter's flush quiet
        code = 0
    except Exception as exc:  # a fault of ours: one line, traceback on request
        if os.environ.get("MELOMOTION_DEBUG"):
            raise
        sys.stderr.write(
            f"melomotion: internal error: {type(exc).__name__}: {exc} "
            "(set MELOMOTION_DEBUG=1 for the traceback)\n"
        )
        code = 1
    finally:
        import gc

        gc.unfreeze()  # what a command froze (_analysed) is collectable again in-process
    if argv is None:
        sys.exit(code)
    return code


if __name__ == "__main__":
    main()
