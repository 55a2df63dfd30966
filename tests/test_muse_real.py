"""MusE projects as MusE writes them: the thesis author's own files (where ``../shared`` exists)
and fixtures written here with each of their traits.

The oracle is an independent reading of the XML written in this file: MusE's own tempo lookup
(each ``<tempo at=END>`` entry holds up to ``END``; a tick's tempo is the first entry whose ``at``
is past it, as ``TempoList::upper_bound`` finds it), absolute event ticks, omitted attributes 0.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from melomotion.analysis import analyze
from melomotion.music import read_muse, read_song

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "muse"
SHARED_FILES = sorted(SHARED.glob("*.med")) if SHARED.is_dir() else []


def _independent(path: Path) -> list[list[int]]:
    """For each track with notes (file order): its note-on ticks, read with MusE's semantics."""
    root = ET.parse(path).getroot()
    out = []
    for tr in root.find("song"):
        if tr.tag not in ("miditrack", "drumtrack"):
            continue
        ticks = [
            int(ev.get("tick"))
            for part in tr.findall("part")
            for ev in part.findall("event")
            if ev.get("type", "0") == "0"
        ]
        if ticks:
            out.append(ticks)
    return out


def _muse_seconds(path: Path, division: int = 384):
    """tick -> seconds the way MusE computes it from its tempo list (keys are the ``at`` ends)."""
    root = ET.parse(path).getroot()
    tl = root.find("song").find("tempolist")
    entries = sorted(
        (int(t.get("at")), int(t.findtext("tick")), int(t.findtext("val")))
        for t in tl.findall("tempo")
    )
    if not entries:
        entries = [(2**31, 0, int(tl.get("fix")))]
    starts = []  # seconds at each entry's start tick
    acc = 0.0
    for at, tick, val in entries:
        starts.append(acc)
        acc += (at - tick) * val / 1e6 / division

    def seconds(t: int) -> float:
        for (at, tick, val), s0 in zip(entries, starts, strict=True):
            if at > t:  # upper_bound: the first entry that ends after t
                return s0 + (t - tick) * val / 1e6 / division
        at, tick, val = entries[-1]
        return starts[-1] + (t - tick) * val / 1e6 / division

    return seconds


def _markers_from(ticks: list[int], seconds, tpb: int = 384) -> list[float]:
    first: dict[int, int] = {}
    for t in ticks:
        b = t // tpb
        first[b] = min(first.get(b, t), t)
    return [seconds(first[b]) for b in sorted(first)]


@pytest.mark.skipif(not SHARED_FILES, reason="../shared/reference/muse is not beside the checkout")
@pytest.mark.parametrize("path", SHARED_FILES, ids=lambda p: p.name)
def test_thesis_authors_files_read_as_muse_means_them(path):
    score = read_song(path)
    expected = _independent(path)
    seconds = _muse_seconds(path)
    assert len(score.tracks) == len(expected)
    for i, ticks in enumerate(expected):
        # every note lies inside its part under the absolute reading (the file's own evidence)
        a = analyze(score, track=i)
        assert sorted(n.start_tick for n in score.tracks[i].notes) == sorted(ticks)
        want = _markers_from(ticks, seconds)
        assert a.markers == pytest.approx(want, abs=1e-6)
    # a dance comes out of every file, the drum-only one included
    from melomotion.choreography import dance
    from melomotion.robots import load_robot

    perf = dance(analyze(score), load_robot("al5a"), preset="thesis")
    assert perf.cues


@pytest.mark.skipif(not SHARED_FILES, reason="../shared/reference/muse is not beside the checkout")
def test_shared_file_traits_are_what_the_readme_says():
    by_name = {p.name: p for p in SHARED_FILES}
    beethoven = read_song(by_name["beethoven-5th_part1.med"])
    # the note at 10184 lies in the part starting at 9216 and is read at 10184
    assert 10184 in {n.start_tick for n in beethoven.tracks[0].notes}
    assert len(beethoven.tempo_map.changes) > 500  # hundreds of tempo entries, followed
    lullaby = read_song(by_name["lullaby_of_birdland.med"])
    drums = [t for t in lullaby.tracks if t.is_drum]
    assert len(drums) == 1 and min(n.pitch for n in drums[0].notes) >= 35  # GM drum notes


def _write(tmp_path, body: str, name: str = "x.med", division: str = "") -> Path:
    p = tmp_path / name
    p.write_text(
        f'<?xml version="1.0"?>\n<muse version="2.0"><configuration>{division}</configuration>'
        f"<song>{body}</song></muse>"
    )
    return p


def test_offset_parts_are_absolute(tmp_path):
    p = _write(
        tmp_path,
        '<tempolist fix="500000"/><miditrack><name>A</name>'
        '<part><poslen tick="0" len="768"/><event tick="0" len="384" a="60" b="80" c="64"/></part>'
        '<part><poslen tick="9216" len="3072"/><event tick="10184" len="384" a="62" b="80"/>'
        "</part></miditrack>",
    )
    s = read_muse(p)
    assert [n.start_tick for n in s.tracks[0].notes] == [0, 10184]
    assert s.tracks[0].notes[1].start_s == pytest.approx(10184 / 384 * 0.5)


def test_omitted_attributes_are_zero(tmp_path):
    # MusE writes len, a, b and c only when they are not 0
    p = _write(
        tmp_path,
        '<miditrack><part><poslen tick="0" len="2000"/>'
        '<event tick="0" len="384" a="60" b="90"/>'
        '<event tick="384" len="384" b="70"/>'
        '<event tick="768" a="64" b="50"/>'
        "</part></miditrack>",
    )
    notes = read_muse(p).tracks[0].notes
    got = [(n.start_tick, n.duration_ticks, n.pitch, n.velocity, n.release_velocity) for n in notes]
    assert got == [(0, 384, 60, 90, 0), (384, 384, 0, 70, 0), (768, 0, 64, 50, 0)]


def test_drum_track_uses_the_drum_map_and_program_is_read(tmp_path):
    p = _write(
        tmp_path,
        '<miditrack><name>Bass</name><channel>1</channel><part><poslen tick="0" len="800"/>'
        '<event tick="0" type="1" a="262145" b="33"/>'
        '<event tick="0" len="384" a="40" b="90"/></part></miditrack>'
        '<drumtrack><name>Kit</name><channel>0</channel><part><poslen tick="0" len="800"/>'
        '<event tick="0" len="20" b="100"/><event tick="384" len="20" a="3" b="100"/>'
        '<event tick="768" len="20" a="5" b="100"/></part></drumtrack>'
        '<drummap><entry idx="5"><anote>49</anote></entry></drummap>',
    )
    s = read_muse(p)
    bass, kit = s.tracks
    assert bass.program == 33 and not bass.is_drum
    assert kit.is_drum
    # index 0 (a omitted) -> 35, index 3 -> 38 (Acoustic Snare), index 5 remapped to 49
    assert [n.pitch for n in kit.notes] == [35, 38, 49]


def test_long_tempo_list_followed_exactly(tmp_path):
    # 540 entries, each holding 384 ticks, tempo drifting as a live recording's master track does
    entries, tick = [], 0
    for k in range(540):
        val = 333_000 + (k * 7919) % 5000
        entries.append(f'<tempo at="{tick + 384}"><tick>{tick}</tick><val>{val}</val></tempo>')
        tick += 384
    notes = "".join(
        f'<event tick="{t}" len="100" a="{60 + t % 12}" b="80"/>' for t in range(0, tick, 192)
    )
    p = _write(
        tmp_path,
        f'<tempolist fix="500000">{"".join(entries)}</tempolist>'
        f'<miditrack><part><poslen tick="0" len="{tick}"/>{notes}</part></miditrack>',
    )
    s = read_muse(p)
    seconds = _muse_seconds(p)
    got = [n.start_s for n in s.tracks[0].notes]
    want = [seconds(n.start_tick) for n in s.tracks[0].notes]
    assert got == pytest.approx(want, abs=1e-9)
    a = analyze(s)
    assert a.markers == pytest.approx(_markers_from(list(range(0, tick, 192)), seconds), abs=1e-9)


def test_master_off_uses_the_fixed_tempo_and_global_tempo_scales(tmp_path):
    body = (
        '<master>0</master><tempolist fix="1000000">'
        '<tempo at="21474837"><tick>0</tick><val>500000</val></tempo></tempolist>'
        '<miditrack><part><event tick="384" len="10" a="60" b="80"/></part></miditrack>'
    )
    assert read_muse(_write(tmp_path, body)).tracks[0].notes[0].start_s == pytest.approx(1.0)
    body = (
        '<tempolist fix="500000"><globalTempo>200</globalTempo></tempolist>'
        '<miditrack><part><event tick="384" len="10" a="60" b="80"/></part></miditrack>'
    )
    assert read_muse(_write(tmp_path, body, "g.med")).tracks[0].notes[0].start_s == pytest.approx(
        0.25
    )


def test_time_signatures_are_read(tmp_path):
    body = (
        '<siglist><sig at="21474836"><tick>0</tick><nom>3</nom><denom>4</denom></sig></siglist>'
        '<miditrack><part><event tick="0" len="10" a="60" b="80"/></part></miditrack>'
    )
    s = read_muse(_write(tmp_path, body))
    assert [(t.tick, t.numerator, t.denominator) for t in s.time_signatures] == [(0, 3, 4)]
