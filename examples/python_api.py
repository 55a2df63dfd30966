"""Every stage of melomotion from Python, on the bundled K. 545 opening.

    python examples/python_api.py [OUT_DIR]

Reads the song, analyses it, lists its tracks, builds a dance (the mode API), saves and reloads the
performance, runs the servo model on the commanded trajectory, evaluates it, exports and plots it,
plays it on the simulated controller (no hardware, a simulated clock), and builds the thesis's
scenario and an improvisation for the KHR-1. Files go to OUT_DIR (default: a new temporary
directory); nothing else is written.
"""

from __future__ import annotations

import sys
import tempfile
from importlib import resources
from pathlib import Path

from melomotion.analysis import analyze
from melomotion.drivers import get_driver
from melomotion.evaluate import evaluate, flatten
from melomotion.gestures import expand, load_library, load_scenario
from melomotion.modes import DanceOptions, ImproviseOptions, ScenarioOptions, song_analysis
from melomotion.motion import simulate
from melomotion.music import read_song
from melomotion.music.tracks import track_summaries
from melomotion.performance import load_performance
from melomotion.render import plot_performance, write_export
from melomotion.robots import load_robot
from melomotion.show import SimulatedClock, run_show

HERE = Path(__file__).resolve().parent
SONG = Path(str(resources.files("melomotion").joinpath("data", "songs", "mozart_k545.mid")))


def main(out: Path) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    # 1. music: any song file becomes a Score (MIDI, MusE, or a recording)
    score = read_song(SONG)
    melody = track_summaries(score)["melody"]
    print(f"{SONG.name}: {len(score.tracks)} tracks, {score.duration_s:.1f} s, melody {melody}")

    # 2. analysis: beats, time markers, events, rests, phrases, loudness
    analysis = analyze(score)
    print(
        f"analysis: {len(analysis.beats)} beats, {len(analysis.events)} events, "
        f"{len(analysis.boundaries.phrases)} phrases"
    )

    # 3. choreography through the mode API: typed options that validate themselves
    al5a = load_robot("al5a")
    opts = DanceOptions(preset="expressive")
    perf = opts.build(song_analysis(SONG, opts), al5a)
    path = perf.save(out / "k545_al5a.json")
    perf = load_performance(path)  # the file is the contract between stages
    print(f"dance: {len(perf.cues)} cues for {perf.robot.name}, saved to {path.name}")

    # 4. motion: the servo model over the commanded trajectory
    traj = simulate(perf)
    print(f"simulate: {traj.q.shape[0]} frames of {traj.q.shape[1]} joints")

    # 5. evaluate: timing, expression and safety metrics (units in the names)
    metrics = flatten(evaluate(perf, analysis, trajectory=traj))
    for key in ("timing.cues_reached_share", "timing.landing_asynchrony_mean_ms"):
        if key in metrics:
            print(f"  {key} = {metrics[key]:.3f}")

    # 6. render: CSV in the controller's units, a plot
    write_export(perf, out / "k545_al5a.csv", units="asc16")
    plot_performance(perf, out / "k545_al5a.png", simulated=True)

    # 7. show: play on the simulated controller, on a simulated clock (exact, instant)
    log = run_show(
        perf, lambda: get_driver("sim")(perf.robot), clock=SimulatedClock(), realtime=False
    )
    print(f"play (sim): {log.sent} commands sent, {log.reason}")

    # 8. gestures: the thesis's scenario and an improvisation on the KHR-1
    khr1 = load_robot("khr1")
    lib = load_library(None, khr1)
    uses = expand(load_scenario(HERE / "scenarios" / "khr1_thesis.yaml"), lib, khr1)
    sopts = ScenarioOptions(factor=0.1)
    scene = sopts.build(uses, khr1, song_analysis(SONG, sopts))
    iopts = ImproviseOptions(seed=1)
    improv = iopts.build(song_analysis(SONG, iopts), khr1, lib)
    print(f"scenario: {len(scene.cues)} cues; improvise: {len(improv.cues)} cues")
    return {
        "cues": len(perf.cues),
        "sent": log.sent,
        "metrics": metrics,
        "files": sorted(p.name for p in out.iterdir()),
    }


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="melomotion-")))
