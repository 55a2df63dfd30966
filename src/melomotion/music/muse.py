"""MusE project reader (``.med``, the thesis's input format, thesis Fig. 5.3).

A MusE project is XML. This reader takes what MusE 1.x-3.x itself reads from it (the semantics
below were checked against MusE's own reader and writer, ``Part::write``/``MidiEventBase::read``,
``TempoList::read`` and ``drummap.cpp``, and against the thesis author's own project files):

- ``<miditrack>`` and ``<drumtrack>`` elements (anywhere under ``<song>``), each with ``<name>``
  and an optional ``<channel>``; a ``<drumtrack>`` or channel 9 (MIDI channel 10) is a drum track;
- note events ``<event tick="t" len="l" a="pitch" b="velocity" c="release velocity"/>`` inside
  each ``<part>``. **``tick`` is an absolute song tick**: MusE writes the event's tick plus its
  part's offset (``<poslen tick=...>``) and subtracts the offset again when it reads, so the part
  offset is not added here. MusE leaves ``len``, ``a``, ``b`` and ``c`` out when they are 0, so a
  missing one is 0 (``tick`` is always written and is required here);
- events with ``type`` other than 0 are controllers, sysex or meta events, not notes; the program
  controller (``type="1" a="262145"``, MusE's ``CTRL_PROGRAM``) gives the track's instrument;
- in an old-style ``<drumtrack>`` an event's pitch is an index into the drum map; it becomes the
  note MusE sends (``anote``): by MusE's default map, index ``i`` sends GM note ``(i + 35) % 128``
  (index 0 is the Acoustic Bass Drum, 35); ``<drummap><entry idx="i"><anote>..`` overrides it;
- the tempo map ``<tempolist fix="us">`` with entries ``<tempo at="END"><tick>START</tick>
  <val>us per beat</val></tempo>``: each tempo holds from its ``<tick>`` to its ``at``, and a list
  of hundreds of entries (MusE's master track) is followed exactly. ``fix`` is the tempo when the
  list is empty, or when ``<song><master>0</master>`` switches the master track off;
  ``<globalTempo>`` (percent, default 100) scales every tempo, as MusE's tempo slider does;
- time signatures from ``<siglist><sig><tick>..</tick><nom>..</nom><denom>..</denom></sig>``;
- ``<division>`` if present, else 384 ticks per beat (MusE's default resolution).

Ticks beyond MusE's own last tick (``MAX_TICK`` = 2**31 / 100 - 1 = 21474836) are refused: MusE
itself cannot hold them, so such a file is damaged or hostile.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

from ..errors import InputError
from .score import (
    DEFAULT_TEMPO_US,
    DRUM_CHANNEL,
    RawTrack,
    Score,
    TempoMap,
    TimeSignature,
    build_score,
)

MUSE_TICKS_PER_BEAT = 384
MAX_MUSE_BYTES = 8 * 2**20  # the thesis author's largest project is 352 kB
MAX_TICK = 21_474_836  # MusE's MAX_TICK (0x7fffffff / 100)
CTRL_PROGRAM = 0x40001  # MusE's program-change controller number
NOTE_TYPE = 0  # MusE's EventType Note; every other type is not a note


def _int(el: ET.Element, attr: str, source: str, what: str, default: int | None = None) -> int:
    raw = el.get(attr)
    if raw is None:
        if default is not None:
            return default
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
    except (ValueError, OverflowError):
        raise InputError(source, f"{what} is not a number: {el.text.strip()!r}") from None


def default_drum_note(index: int) -> int:
    """The GM note MusE's default drum map sends for drum-map index ``index`` (0..127)."""
    return (index + 35) % 128


def _drum_map(song: ET.Element, src: str) -> dict[int, int]:
    """Drum-map index -> the note it sends: MusE's default map with the song's overrides."""
    out = {i: default_drum_note(i) for i in range(128)}
    dm = song.find("drummap")
    if dm is None:
        return out
    for k, entry in enumerate(dm.iter("entry")):
        idx = _int(entry, "idx", src, "<drummap><entry>", default=k) & 0x7F
        anote = _text_int(entry.find("anote"), src, "<drummap><entry><anote>")
        if anote is not None:
            if not 0 <= anote <= 127:
                raise InputError(src, f"drum map entry {idx}: anote {anote} is not 0..127")
            out[idx] = anote
    return out


def _tempos(song: ET.Element, root: ET.Element, src: str) -> list[tuple[int, int]]:
    tlist = song.find("tempolist")
    if tlist is None:
        tlist = root.find(".//tempolist")
    if tlist is None:
        return [(0, DEFAULT_TEMPO_US)]
    fix = None
    if tlist.get("fix") is not None:
        try:
            fix = int(tlist.get("fix"))
        except ValueError:
            raise InputError(src, f"<tempolist fix={tlist.get('fix')!r}> is not a number") from None
        if fix <= 0:
            raise InputError(src, f"tempo {fix} (microseconds per beat) in <tempolist fix>")
    global_pct = _text_int(tlist.find("globalTempo"), src, "<globalTempo>") or 100
    if global_pct <= 0:
        raise InputError(src, f"<globalTempo> must be a positive percentage, got {global_pct}")
    entries: list[tuple[int, int]] = []
    for tempo in tlist.iter("tempo"):
        tick = _text_int(tempo.find("tick"), src, "<tempo><tick>") or 0
        val = _text_int(tempo.find("val"), src, "<tempo><val>")
        if val is None:
            raise InputError(src, "a <tempo> entry has no <val>")
        if val <= 0:
            raise InputError(src, f"tempo {val} (microseconds per beat) at tick {tick}")
        if not 0 <= tick <= MAX_TICK:
            raise InputError(src, f"tempo change at tick {tick} is outside 0..{MAX_TICK}")
        entries.append((tick, val))
    master = _text_int(song.find("master"), src, "<master>")
    if (master == 0 or not entries) and fix is not None:
        entries = [(0, fix)]
    if not entries:
        entries = [(0, DEFAULT_TEMPO_US)]
    # MusE's tempo slider: the effective tempo is the list's times 100 / globalTempo (us per beat)
    return [(t, round(v * 100 / global_pct)) for t, v in entries]


def _signatures(song: ET.Element, src: str) -> list[TimeSignature]:
    out = []
    sl = song.find("siglist")
    if sl is None:
        return out
    for sig in sl.iter("sig"):
        tick = _text_int(sig.find("tick"), src, "<sig><tick>") or 0
        nom = _text_int(sig.find("nom"), src, "<sig><nom>")
        denom = _text_int(sig.find("denom"), src, "<sig><denom>")
        if nom is None or denom is None:
            continue
        if nom <= 0 or denom <= 0 or not 0 <= tick <= MAX_TICK:
            raise InputError(src, f"time signature {nom}/{denom} at tick {tick} is not valid")
        out.append(TimeSignature(tick, nom, denom))
    return sorted(out, key=lambda s: s.tick)


def read_muse(path: str | os.PathLike, *, max_notes: int | None = None) -> Score:
    """Read a MusE ``.med`` project into a :class:`Score`.

    Raises
    ------
    InputError
        If the file is missing, empty, not well-formed XML, not a MusE project, has a tempo of 0,
        a malformed event (no ``tick``, a negative length, a pitch outside 0..127), a tick beyond
        MusE's last one, or no notes.
    """
    from .._io import read_capped
    from ..limits import MAX_NOTES

    max_notes = MAX_NOTES if max_notes is None else max_notes
    p = Path(path)
    src = str(p)
    text = read_capped(p, MAX_MUSE_BYTES, "a MusE project")
    if not text.strip():
        raise InputError(p, "file is empty")
    if b"<!ENTITY" in text or b"<!DOCTYPE" in text:
        raise InputError(p, "MusE projects have no DOCTYPE or entities; refusing this file")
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

    song = root.find("song")
    container = song if song is not None else root
    tempos = _tempos(container, root, src)
    signatures = _signatures(container, src)
    drum_notes = _drum_map(container, src)

    raw_tracks: list[RawTrack] = []
    n_notes = 0
    tracks = [el for el in container.iter() if el.tag in ("miditrack", "drumtrack")]
    for index, tr in enumerate(tracks):
        name_el = tr.find("name")
        name = (name_el.text or "").strip() if name_el is not None else ""
        channel = _text_int(tr.find("channel"), src, f"track {index} <channel>")
        old_drum = tr.tag == "drumtrack"
        is_drum = old_drum or channel == DRUM_CHANNEL
        notes = []
        program: tuple[int, int] | None = None  # (tick, program)
        for part in tr.iter("part"):
            poslen = part.find("poslen")
            if poslen is not None:
                offset = _int(poslen, "tick", src, "<poslen>", default=0)
                length = _int(poslen, "len", src, "<poslen>", default=0)
                if not 0 <= offset <= MAX_TICK or not 0 <= offset + length <= MAX_TICK + 1:
                    raise InputError(
                        p, f"a part of track {index} lies at tick {offset}, beyond 0..{MAX_TICK}"
                    )
            for ev in part.iter("event"):
                where = f"<event tick={ev.get('tick')!r}> in track {index}"
                etype = _int(ev, "type", src, where, default=NOTE_TYPE)
                tick = _int(ev, "tick", src, where)
                if etype != NOTE_TYPE:
                    if etype == 1 and _int(ev, "a", src, where, default=0) == CTRL_PROGRAM:
                        prog = _int(ev, "b", src, where, default=0) & 0xFF
                        if prog != 0xFF and (program is None or tick < program[0]):
                            program = (tick, prog & 0x7F)
                    continue  # controller, sysex, meta ...
                length = _int(ev, "len", src, where, default=0)
                pitch = _int(ev, "a", src, where, default=0)
                vel = _int(ev, "b", src, where, default=0)
                rel = _int(ev, "c", src, where, default=0)
                if not 0 <= pitch <= 127 or not 0 <= vel <= 127 or not 0 <= rel <= 127:
                    raise InputError(p, f"{where}: pitch and velocities must be 0..127")
                if length < 0 or tick < 0:
                    raise InputError(p, f"{where}: negative time or length")
                if tick + length > MAX_TICK:
                    raise InputError(p, f"{where}: ends beyond MusE's last tick {MAX_TICK}")
                if old_drum:
                    pitch = drum_notes[pitch]
                notes.append((tick, length, pitch, vel, rel))
        n_notes += len(notes)
        if n_notes > max_notes:
            raise InputError(p, f"more than {max_notes:,} notes; not a song melomotion can perform")
        raw_tracks.append(
            RawTrack(
                name=name,
                notes=notes,
                channel=channel,
                is_drum=is_drum,
                source_index=index,
                program=None if program is None else program[1],
            )
        )
    score = build_score(raw_tracks, TempoMap(tpb, tempos), time_signatures=signatures, source=src)
    if not score.tracks:
        raise InputError(p, "MusE project contains no notes")
    return score
