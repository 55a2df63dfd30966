"""Standard MIDI File reader and writer.

=====================  ==========================================================
:func:`read_midi`      ``.mid`` / ``.midi`` (and RIFF ``.rmi``) -> :class:`Score`
:func:`write_midi`     :class:`Score` -> type 1 ``.mid`` (through mido)
=====================  ==========================================================

The reader is a small SMF parser written for this project (format: the MIDI 1.0 Detailed
Specification, "Standard MIDI Files 1.0", MMA 1996). It reads SMF type 0 and 1, any ticks per beat
and SMPTE divisions, any number of tempo changes, running status, note-on with velocity 0 as a
note-off, and overlapping notes of the same pitch (paired first-in, first-out). It does not build a
message object per event, which is why it is used instead of ``mido.MidiFile`` for reading: mido's
parse alone takes about 70 % of the time ``pretty_midi.PrettyMIDI`` needs for a whole file
(see ``benchmarks/pipeline_speed.py``), and the whole read -> analyze -> dance path must be faster.
mido writes files and serves the tests as an independent reference.

A file track that uses several channels becomes one :class:`~melomotion.music.score.Track` per
channel, in channel order, so the parts of a type 0 file stay apart; channel 10 is flagged as drums.
Notes still sounding when their track ends are closed at the track's end.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import InputError
from .score import DRUM_CHANNEL, RawTrack, Score, TempoMap, TimeSignature, build_score

# bytes of data after each channel status nibble (0x8n..0xEn)
_DATA_LEN = {0x80: 2, 0x90: 2, 0xA0: 2, 0xB0: 2, 0xC0: 1, 0xD0: 1, 0xE0: 2}
_META_TEMPO = 0x51
_META_TIME_SIGNATURE = 0x58
_META_TRACK_NAME = 0x03
_META_END_OF_TRACK = 0x2F
MAX_MIDI_BYTES = 64 * 2**20


class _Malformed(Exception):
    pass


def read_midi(path: str | os.PathLike, *, max_notes: int | None = None) -> Score:
    """Read a Standard MIDI File.

    Parameters
    ----------
    path : str or path-like
        The file.
    max_notes : int, optional
        Refuse a file with more notes (default :data:`melomotion.limits.MAX_NOTES`); the parse
        stops as soon as the count passes it.

    Returns
    -------
    Score

    Raises
    ------
    InputError
        If the file is missing, empty, not a MIDI file, truncated, malformed, of SMF type 2, has a
        tempo of 0, or has no notes.

    Examples
    --------
    >>> score = read_midi("song.mid")  # doctest: +SKIP
    >>> score.tracks[0].notes[0].start_s  # doctest: +SKIP
    0.0
    """
    from .._io import read_capped

    p = Path(path)
    data = read_capped(p, MAX_MIDI_BYTES, "a MIDI file")
    score = parse_midi_bytes(data, source=str(p), max_notes=max_notes)
    if not score.tracks:
        raise InputError(p, "MIDI file contains no notes")
    return score


def parse_midi_bytes(
    data: bytes, *, source: str | None = None, max_notes: int | None = None
) -> Score:
    """Parse the bytes of a Standard MIDI File (see :func:`read_midi`)."""
    from ..limits import MAX_NOTES

    max_notes = MAX_NOTES if max_notes is None else max_notes
    budget = [max_notes]
    if not data:
        raise InputError(source, "file is empty")
    if data[:4] == b"RIFF" and data[8:12] == b"RMID":
        data = _unwrap_rmid(data, source)
    if data[:4] != b"MThd":
        raise InputError(source, "not a MIDI file (no 'MThd' header)")
    if len(data) < 14:
        raise InputError(source, "truncated MIDI header")
    hlen = int.from_bytes(data[4:8], "big")
    if hlen < 6:
        raise InputError(source, f"MIDI header too short ({hlen} bytes, need 6)")
    fmt = int.from_bytes(data[8:10], "big")
    ntracks = int.from_bytes(data[10:12], "big")
    division = int.from_bytes(data[12:14], "big")
    if fmt == 2:
        raise InputError(source, "SMF type 2 (independent sequences) is not supported")
    if fmt not in (0, 1):
        raise InputError(source, f"unknown SMF format {fmt} (expected 0 or 1)")
    smpte = bool(division & 0x8000)
    if smpte:
        fps = 256 - (division >> 8)
        fps = 30 if fps == 29 else fps  # 29.97 drop-frame counts 30 frames a second
        tpf = division & 0xFF
        if fps not in (24, 25, 30) or tpf == 0:
            raise InputError(source, f"invalid SMPTE time division 0x{division:04X}")
        ticks_per_beat = fps * tpf  # one "beat" = one second, tempo fixed below
    else:
        ticks_per_beat = division
        if ticks_per_beat == 0:
            raise InputError(source, "ticks per beat is 0 in the MIDI header")

    pos = 8 + hlen
    tempos: list[tuple[int, int]] = []
    time_sigs: list[TimeSignature] = []
    raw_tracks: list[RawTrack] = []
    found = 0
    n = len(data)
    while found < ntracks:
        if pos + 8 > n:
            raise InputError(
                source, f"truncated: header declares {ntracks} tracks, file holds {found}"
            )
        cid = data[pos : pos + 4]
        clen = int.from_bytes(data[pos + 4 : pos + 8], "big")
        body_start = pos + 8
        pos = body_start + clen
        if cid != b"MTrk":
            if pos > n:
                raise InputError(source, f"truncated chunk {cid!r}")
            continue  # unknown chunks are skipped, as the standard says
        if pos > n:
            raise InputError(source, f"truncated: track {found} is cut short")
        try:
            _parse_track(data, body_start, pos, found, tempos, time_sigs, raw_tracks, budget)
        except _TooMany:
            raise InputError(
                source, f"more than {max_notes:,} notes; not a song melomotion can perform"
            ) from None
        except _Malformed as exc:
            raise InputError(source, f"malformed track {found}: {exc}") from None
        except IndexError:
            raise InputError(source, f"truncated: track {found} ends inside an event") from None
        found += 1

    for tick, tempo in tempos:
        if tempo == 0:
            raise InputError(source, f"tempo 0 (microseconds per beat) at tick {tick}")
    if smpte:
        tempo_map = TempoMap(ticks_per_beat, [(0, 1_000_000)])
    else:
        tempo_map = TempoMap(ticks_per_beat, tempos)
    return build_score(raw_tracks, tempo_map, time_signatures=time_sigs, source=source)


def _unwrap_rmid(data: bytes, source: str | None) -> bytes:
    pos = 12
    while pos + 8 <= len(data):
        cid = data[pos : pos + 4]
        clen = int.from_bytes(data[pos + 4 : pos + 8], "little")
        if cid == b"data":
            return data[pos + 8 : pos + 8 + clen]
        pos += 8 + clen + (clen & 1)
    raise InputError(source, "RIFF MIDI file has no 'data' chunk")


class _TooMany(Exception):
    pass


def _parse_track(data, i, end, track_index, tempos, time_sigs, raw_tracks, budget) -> None:  # noqa: C901 - one state machine over the SMF event kinds
    """Parse one MTrk body, appending to the output lists. Hot loop: keep it flat.

    ``budget`` is a one-element list: the notes the file may still hold; the parse stops as soon
    as it is spent, so a huge file costs no more than the limit allows."""
    tick = 0
    status = 0
    name = ""
    # per channel: open notes {pitch: [(start, velocity), ...]} and finished notes
    open_notes: dict[int, dict[int, list[tuple[int, int]]]] = {}
    done: dict[int, list[tuple[int, int, int, int, int]]] = {}
    programs: dict[int, int] = {}
    while i < end:
        # delta time, variable length (at most 4 bytes)
        b = data[i]
        i += 1
        delta = b & 0x7F
        k = 1
        while b & 0x80:
            if k == 4:
                raise _Malformed("delta time longer than 4 bytes")
            b = data[i]
            i += 1
            delta = (delta << 7) | (b & 0x7F)
            k += 1
        tick += delta
        b = data[i]
        if b & 0x80:
            i += 1
            if b < 0xF0:
                status = b
        elif status == 0:
            raise _Malformed(f"data byte 0x{b:02X} with no running status at tick {tick}")
        else:
            b = status
        if b < 0xF0:
            kind = b & 0xF0
            ch = b & 0x0F
            if kind == 0x90 or kind == 0x80:
                pitch = data[i]
                vel = data[i + 1]
                i += 2
                if (pitch | vel) & 0x80:
                    raise _Malformed(f"data byte above 127 in a note event at tick {tick}")
                if i > end:
                    raise IndexError
                chan_open = open_notes.get(ch)
                if chan_open is None:
                    chan_open = open_notes[ch] = {}
                    done[ch] = []
                if kind == 0x90 and vel:
                    budget[0] -= 1
                    if budget[0] < 0:
                        raise _TooMany
                    lst = chan_open.get(pitch)
                    if lst is None:
                        chan_open[pitch] = [(tick, vel)]
                    else:
                        lst.append((tick, vel))
                else:
                    lst = chan_open.get(pitch)
                    if lst:  # a note-off with no open note is ignored
                        start, v = lst.pop(0)
                        done[ch].append(
                            (start, tick - start, pitch, v, vel if kind == 0x80 else 64)
                        )
            else:
                nd = _DATA_LEN[kind]
                if data[i] & 0x80 or (nd == 2 and data[i + 1] & 0x80):
                    raise _Malformed(f"data byte above 127 at tick {tick}")
                if kind == 0xC0 and ch not in programs:
                    programs[ch] = data[i]
                i += nd
        elif b == 0xFF:
            mtype = data[i]
            i += 1
            length, i = _varlen(data, i)
            payload = data[i : i + length]
            if len(payload) < length or i + length > end:
                raise IndexError
            i += length
            if mtype == _META_TEMPO:
                if length != 3:
                    raise _Malformed(f"tempo event with {length} bytes at tick {tick}")
                tempos.append((tick, int.from_bytes(payload, "big")))
            elif mtype == _META_TIME_SIGNATURE and length >= 2:
                time_sigs.append(TimeSignature(tick, payload[0], 1 << payload[1]))
            elif mtype == _META_TRACK_NAME and not name:
                name = payload.decode("latin-1").strip()
            elif mtype == _META_END_OF_TRACK:
                break
        elif b == 0xF0 or b == 0xF7:
            length, i = _varlen(data, i)
            i += length
            if i > end:
                raise IndexError
        else:
            raise _Malformed(f"status byte 0x{b:02X} is not allowed in a MIDI file (tick {tick})")
    # close notes left sounding at the end of the track
    for ch, chan_open in open_notes.items():
        for pitch, lst in chan_open.items():
            for start, v in lst:
                done[ch].append((start, tick - start, pitch, v, 64))
    for ch in sorted(done):
        if done[ch]:
            raw_tracks.append(
                RawTrack(
                    name=name,
                    notes=done[ch],
                    channel=ch,
                    is_drum=ch == DRUM_CHANNEL,
                    source_index=track_index,
                    program=programs.get(ch),
                )
            )


def _varlen(data: bytes, i: int) -> tuple[int, int]:
    value = 0
    for _ in range(4):
        b = data[i]
        i += 1
        value = (value << 7) | (b & 0x7F)
        if not b & 0x80:
            return value, i
    raise _Malformed("variable-length number longer than 4 bytes")


def write_midi(score: Score, path: str | os.PathLike) -> Path:
    """Write ``score`` as an SMF type 1 file: a tempo track, then one track per score track.

    Uses mido for the encoding. The file is written atomically.
    """
    import mido

    from .._io import atomic_write

    mid = mido.MidiFile(type=1, ticks_per_beat=score.ticks_per_beat)
    meta = mido.MidiTrack()
    events = [
        (t, 0, mido.MetaMessage("set_tempo", tempo=round(us), time=0))
        for t, us in score.tempo_map.changes
    ]
    for ts in score.time_signatures:
        events.append(
            (
                ts.tick,
                1,
                mido.MetaMessage(
                    "time_signature", numerator=ts.numerator, denominator=ts.denominator, time=0
                ),
            )
        )
    _append_delta(meta, events)
    mid.tracks.append(meta)
    for tr in score.tracks:
        track = mido.MidiTrack()
        if tr.name:
            track.append(mido.MetaMessage("track_name", name=tr.name, time=0))
        ch = tr.channel if tr.channel is not None else 0
        ev = []
        if tr.program is not None:
            ev.append((0, 0, mido.Message("program_change", channel=ch, program=tr.program)))
        for nt in tr.notes:
            # note-offs sort before note-ons at the same tick, so repeated notes stay apart
            ev.append(
                (
                    nt.end_tick,
                    1 if nt.duration_ticks else 3,
                    mido.Message(
                        "note_off", channel=ch, note=nt.pitch, velocity=nt.release_velocity
                    ),
                )
            )
            ev.append(
                (
                    nt.start_tick,
                    2,
                    mido.Message("note_on", channel=ch, note=nt.pitch, velocity=nt.velocity),
                )
            )
        _append_delta(track, ev)
        mid.tracks.append(track)
    return atomic_write(path, lambda tmp: mid.save(tmp))


def _append_delta(track, events) -> None:
    last = 0
    for tick, _, msg in sorted(events, key=lambda e: (e[0], e[1])):
        track.append(msg.copy(time=tick - last))
        last = tick
