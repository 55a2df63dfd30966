"""The listener's memory over a long listening, against keeping everything it heard.

An installation listens all day, and ``melomotion listen`` once kept every frame's loudness,
flux, pitch and activation, every onset and every move: 0.65 MB a minute, 39 MB an hour.
:class:`melomotion.live.listen.Recent` keeps the last two minutes of frames and the last 1,024
onsets, pitches, predicted beats and moves. This script hears the bundled Mozart K. 545
(rendered with FluidSynth) over and over for ``--minutes``, a tenth of a second at a time as
a sound card gives it, to an SSC-32 (its emulator decoding each write and forgetting it, as a
controller does), twice in the same run: as shipped, and with
nothing dropped (the baseline), and reports the memory the listener holds (``tracemalloc``:
all that was allocated since it started and is still alive) at each checkpoint.

    python benchmarks/listen_memory.py [--minutes 30] [--check]

``--check`` fails (exit 1) where the listener holds more than ``TARGET_MB`` at the end.
"""

from __future__ import annotations

import argparse
import gc
import subprocess
import sys
import tempfile
import tracemalloc
from importlib import resources
from pathlib import Path

SONG = Path(str(resources.files("melomotion").joinpath("data", "songs", "mozart_k545.mid")))
FONTS = ("/usr/share/sounds/sf2/TimGM6mb.sf2", "/usr/share/sounds/sf2/FluidR3_GM.sf2")
CHECKPOINTS = (1, 10, 30, 60, 120)
TARGET_MB = 8.0  # held at any length: two minutes of frames and 1,024 events come to about 4


def song(tmp: Path):
    """The bundled song rendered, mono at the listener's rate."""
    import numpy as np
    import soundfile as sf
    from scipy.signal import resample_poly

    from melomotion.music import beat_model as bm

    font = next((f for f in FONTS if Path(f).is_file()), None)
    if font is None:
        raise SystemExit("listen_memory: no soundfont (apt-get install timgm6mb-soundfont)")
    wav = tmp / "song.wav"
    cmd = ["fluidsynth", "-ni", "-q", "-r", "44100", "-F", str(wav), font, str(SONG)]
    subprocess.run(cmd, check=True)
    y, sr = sf.read(str(wav), dtype="float32", always_2d=True)
    return resample_poly(y.mean(1), bm.SR, sr).astype(np.float32)


def held(y, minutes: float, bounded: bool) -> dict[float, float]:
    """MB the listener holds at each checkpoint up to ``minutes`` of listening."""
    from melomotion.drivers import get_driver
    from melomotion.drivers.emulators import EmulatorPort
    from melomotion.drivers.emulators.protocols import SSC32Emulator
    from melomotion.live import listen
    from melomotion.robots import load_robot

    class Forgetful(EmulatorPort):
        """The controller's emulator decodes each write, then forgets it (as a servo does)."""

        def written(self, data, received, settings):
            self.emu.received.clear()
            self.emu.settings.clear()

    keep = (listen.RECALL_FRAMES, listen.RECALL_EVENTS)
    if not bounded:
        listen.RECALL_FRAMES = listen.RECALL_EVENTS = 10**12
    try:
        robot = load_robot("al5a")
        drv = get_driver("ssc32")(robot, "/dev/emulated", serial=Forgetful(SSC32Emulator(robot)))
        drv.open()
        gc.collect()
        tracemalloc.start()
        dance = listen.LiveDance(robot, drv)
        block = listen.bm.SR // 10
        out, k = {}, 0
        marks = [m for m in CHECKPOINTS if m <= minutes]
        while marks:
            a = (k * block) % (len(y) - block)
            k += 1
            dance.feed(y[a : a + block], k / 10)
            if k / 10 >= marks[0] * 60:
                gc.collect()
                out[marks.pop(0)] = tracemalloc.get_traced_memory()[0] / 2**20
        tracemalloc.stop()
        return out
    finally:
        listen.RECALL_FRAMES, listen.RECALL_EVENTS = keep


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--check", action="store_true", help=f"fail over {TARGET_MB:g} MB held")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        y = song(Path(tmp))
    held(y, 1, bounded=True)  # the model's weights and the first calls' caches, not counted
    before = held(y, args.minutes, bounded=False)
    now = held(y, args.minutes, bounded=True)
    print("| listening | everything kept (before): MB | the last minutes kept (now): MB |")
    print("|---|---|---|")
    for m in before:
        print(f"| {m:g} min | {before[m]:.1f} | {now[m]:.1f} |")
    if args.check and max(now.values()) > TARGET_MB:
        print(f"missed: {max(now.values()):.1f} MB held (target {TARGET_MB:g} MB)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
