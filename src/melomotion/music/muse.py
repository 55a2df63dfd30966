"""MusE project reader (``.med``, the thesis's input format, thesis Fig. 5.3).

A MusE project is XML. What this reader takes from it:

- ``<miditrack>`` and ``<drumtrack>`` elements (anywhere under ``<song>``), each with ``<name>`` and
  an optional ``<channel>``; a ``<drumtrack>`` or channel 9 (MIDI channel 10) is flagged as drums;
- in each ``<part>``, the offset ``<poslen tick="T">`` and the note events
  ``<event tick="t" len="l" a="pitch" b="velocity" c="release velocity"/>``, placed at ``T + t``;
  events with a ``type=`` attribute are controllers, not notes, and are skipped;
- the tempo map ``<tempolist fix="us"><tempo><tick>T</tick><val>us per beat</val></tempo>...``
  (``fix`` is the tempo when no ``<tempo>`` entry is given; 120 bpm when neither is);
- ``<division>`` if present, else 384 ticks per beat (MusE's internal resolution).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

from ..errors import InputError
from .score import DEFAULT_TEMPO_US, DRUM_CHANNEL, RawTrack, Score, TempoMap, build_score

MUSE_TICKS_PER_BEAT = 384
MAX_MUSE_BYTES = 64 * 2**20


def _int(el: ET.Element, attr: str, source: str, what: str) -> int:
    raw = el.get(attr)
    if raw is None:
        raise InputError(source, f"{what} has no '{attr}' attribute")
    try:
        return int(raw.strip())
    except ValueError:
        raise InputError(source, f"{what} has a non-integer {attr}={raw!r}") from None


def _text_int(el: ET.Element | None, source: str, what: str) -> int | None:
    if el is None or el.text is None or not el.text.strip():
        return None
    try:
        return int(float(el.text.strip()))
    except ValueError:
        raise InputError(source, f"{what} is not a number: {el.text.strip()!r}") from None


def read_muse(path: str | os.PathLike) -> Score:
    """Read a MusE ``.med`` project into a :class:`Score`.

    Raises
    ------
    InputError
        If the file is missing, empty, not well-formed XML, not a MusE project, has a tempo of 0
        or a
        malformed event, or has no notes.
    """
    p = Path(path)
    src = str(p)
    try:
        if p.stat().st_size > MAX_MUSE_BYTES:
            raise InputError(p, f"MusE project is larger than {MAX_MUSE_BYTES // 2**20} MB")
        text = p.read_bytes()
    except FileNotFoundError:
        raise InputError(p, "file not found") from None
    except OSError as exc:
        raise InputError(p, f"cannot read: {exc.strerror or exc}") from None
    if not text.strip():
        raise InputError(p, "file is empty")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError(p, f"broken MusE XML: {exc}") from None
    except RecursionError:
        raise InputError(p, "broken MusE XML: nested too deeply") from None
    if root.tag != "muse":
        raise InputError(p, f"not a MusE project (root element <{root.tag}>, expected <muse>)")

    tpb = MUSE_TICKS_PER_BEAT
    div = root.find(".//division")
    if div is not None:
        tpb = _text_int(div, src, "<division>") or 0
        if tpb <= 0:
            raise InputError(p, f"<division> must be a positive number of ticks, got {div.text!r}")

    tempos: list[tuple[int, int]] = []
    tlist = root.find(".//tempolist")
    if tlist is not None:
        for tempo in tlist.iter("tempo"):
            tick = _text_int(tempo.find("tick"), src, "<tempo><tick>")
            val = _text_int(tempo.find("val"), src, "<tempo><val>")
            if val is None:
                raise InputError(p, "a <tempo> entry has no <val>")
            if val <= 0:
                raise InputError(p, f"tempo {val} (microseconds per beat) at tick {tick or 0}")
            tempos.append((tick or 0, val))
        fix = tlist.get("fix")
        if not tempos and fix is not None:
            try:
                val = int(fix)
            except ValueError:
                raise InputError(p, f"<tempolist fix={fix!r}> is not a number") from None
            if val <= 0:
                raise InputError(p, f"tempo {val} (microseconds per beat) in <tempolist fix>")
            tempos.append((0, val))
    if not tempos:
        tempos.append((0, DEFAULT_TEMPO_US))

    raw_tracks: list[RawTrack] = []
    song = root.find("song")
    container = song if song is not None else root
    tracks = [el for el in container.iter() if el.tag in ("miditrack", "drumtrack")]
    for index, tr in enumerate(tracks):
        name_el = tr.find("name")
        name = (name_el.text or "").strip() if name_el is not None else ""
        channel = _text_int(tr.find("channel"), src, f"track {index} <channel>")
        is_drum = tr.tag == "drumtrack" or channel == DRUM_CHANNEL
        notes = []
        for part in tr.iter("part"):
            poslen = part.find("poslen")
            offset = _int(poslen, "tick", src, "<poslen>") if poslen is not None else 0
            for ev in part.iter("event"):
                if ev.get("type") is not None:
                    continue  # controller, program change, sysex ...
                where = f"<event tick={ev.get('tick')!r}> in track {index}"
                tick = _int(ev, "tick", src, where)
                length = _int(ev, "len", src, where)
                pitch = _int(ev, "a", src, where)
                vel = _int(ev, "b", src, where) if ev.get("b") is not None else 100
                rel = _int(ev, "c", src, where) if ev.get("c") is not None else 64
                if not 0 <= pitch <= 127 or not 0 <= vel <= 127 or not 0 <= rel <= 127:
                    raise InputError(p, f"{where}: pitch and velocities must be 0..127")
                if length < 0 or tick + offset < 0:
                    raise InputError(p, f"{where}: negative time or length")
                notes.append((offset + tick, length, pitch, vel, rel))
        raw_tracks.append(
            RawTrack(name=name, notes=notes, channel=channel, is_drum=is_drum, source_index=index)
        )
    score = build_score(raw_tracks, TempoMap(tpb, tempos), source=src)
    if not score.tracks:
        raise InputError(p, "MusE project contains no notes")
    return score
