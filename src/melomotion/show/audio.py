"""The song as sound during a show: output sinks and the player whose position is the show's clock.

The samples come from :func:`melomotion.music.synth.song_audio` (FluidSynth renders of MIDI songs,
a built-in synthesiser, or the recording itself).

- :class:`Player`: plays samples through a *sink* and reports its position, which is the show's
  clock. :class:`SoundDeviceSink` plays on the sound card (sounddevice); :class:`FakeSink`
  consumes samples at real-time pace without a sound card (tests, CI). On a machine with no sound
  card, a null ALSA device (``pcm.!default { type null }`` in ``~/.asoundrc``) lets sounddevice
  run, unpaced.
"""

from __future__ import annotations

import threading
import time

from ..errors import MelomotionError

__all__ = ["AudioError", "FakeSink", "Player", "SoundDeviceSink"]


class AudioError(MelomotionError):
    """No audio output could be opened, or the song could not be rendered."""


class FakeSink:
    """Consumes audio at real-time pace in a thread, like a sound card, without one."""

    def __init__(self, block: int = 512):
        self.block = block
        self._thread = None
        self._stop = threading.Event()
        self.frames_out = 0

    def start(self, callback, sample_rate: int, channels: int) -> None:
        def run():
            t0 = time.perf_counter()
            k = 0
            while not self._stop.is_set():
                due = t0 + k * self.block / sample_rate
                delay = due - time.perf_counter()
                if delay > 0:
                    time.sleep(delay)
                if not callback(self.block, 0.0):
                    break
                self.frames_out += self.block
                k += 1

        self._thread = threading.Thread(target=run, daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1)


class SoundDeviceSink:
    """The sound card, through sounddevice (PortAudio: Debian ``libportaudio2``)."""

    def __init__(self, device=None, latency="low"):
        self.device = device
        self.latency = latency
        self._stream = None

    def start(self, callback, sample_rate: int, channels: int) -> None:
        try:
            import sounddevice as sd
        except (ImportError, OSError) as exc:
            raise AudioError(
                f"no audio output: {exc} (install libportaudio2 and sounddevice, or use --no-audio)"
            ) from None

        try:
            sd.query_devices(self.device, kind="output")
        except Exception:  # noqa: BLE001 - PortAudio: no default output device
            raise AudioError(
                "there is no audio output device on this machine (no sound card): play without "
                "sound with --no-audio, or on a simulated audio clock with --sink fake"
            ) from None

        def cb(outdata, frames, time_info, status):
            delay = max(0.0, time_info.outputBufferDacTime - time_info.currentTime)
            block = callback(frames, delay, outdata)
            if block is False:
                raise sd.CallbackStop

        try:
            self._stream = sd.OutputStream(
                samplerate=sample_rate,
                channels=channels,
                device=self.device,
                latency=self.latency,
                callback=cb,
                dtype="float32",
            )
            self._stream.start()
        except Exception as exc:  # noqa: BLE001 - PortAudio raises its own errors
            raise AudioError(f"cannot open the audio output: {exc} (use --no-audio)") from None

    def stop(self) -> None:
        if self._stream is not None:
            self._stream.stop()
            self._stream.close()


class Player:
    """Plays samples through a sink; :meth:`position` is the show clock (seconds of music heard).

    ``offset`` shifts the clock (``--audio-offset-ms``): positive when the sound reaches the
    audience later than the sink reports.
    """

    def __init__(self, samples, sample_rate: int, sink=None, *, offset: float = 0.0):
        self.samples = samples
        self.sr = sample_rate
        self.sink = sink or FakeSink()
        self.offset = offset
        self._frames = 0
        self._block_start = 0
        self._cb_time = None
        self._delay = 0.0
        self.done = threading.Event()
        self._lock = threading.Lock()

    def _callback(self, frames: int, delay: float, outdata=None):
        with self._lock:
            start = self._frames
            chunk = self.samples[start : start + frames]
            if outdata is not None:
                outdata[: len(chunk)] = chunk
                outdata[len(chunk) :] = 0
            self._frames = start + frames
            self._block_start = start
            self._cb_time = time.perf_counter()
            self._delay = delay
        if start + frames >= len(self.samples):
            self.done.set()
            return False
        return True

    def start(self) -> None:
        self._wall0 = time.perf_counter()
        self.sink.start(self._callback, self.sr, self.samples.shape[1])

    def pace(self) -> float | None:
        """How fast the sink consumed samples against the wall clock (1.0: real time). A null
        sound device takes samples as fast as they come (a pace of 10 or more): its clock is not
        the music's, and timing figures measured against it mean nothing."""
        start = getattr(self, "_wall0", None)
        with self._lock:
            heard = self._frames / self.sr
        wall = time.perf_counter() - start if start is not None else 0.0
        return heard / wall if wall > 0.5 else None

    def stop(self) -> None:
        self.sink.stop()
        self.done.set()

    def position(self) -> float | None:
        with self._lock:
            if self._cb_time is None:
                return None
            # frames handed to the sink before this block, plus the time since, minus the DAC delay
            return (
                self._block_start / self.sr
                + (time.perf_counter() - self._cb_time)
                - self._delay
                - self.offset
            )
