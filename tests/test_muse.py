import pytest
from conftest import THESIS_EVENTS, THESIS_MED

from melomotion.errors import InputError
from melomotion.music import read_muse, read_song


def test_thesis_fixture_reads_notes_skipping_controllers():
    s = read_song(THESIS_MED)
    assert s.ticks_per_beat == 384
    assert s.tempo_map.changes == ((0, 500_000),)
    notes = [
        (n.start_tick, n.duration_ticks, n.pitch, n.velocity, n.release_velocity)
        for n in s.tracks[0].notes
    ]
    assert sorted(notes) == sorted(THESIS_EVENTS)  # the six type= controller events are skipped
    assert s.tracks[0].name == "Track 1"


def _med(tmp_path, body, name="x.med"):
    p = tmp_path / name
    p.write_text(f'<?xml version="1.0"?>\n<muse version="2.0"><song>{body}</song></muse>')
    return p


def test_part_offsets_tempo_list_division_and_drum_tracks(tmp_path):
    # event ticks are absolute song ticks (MusE writes event tick + part offset): the second
    # part starts at 960 and its event at 1440 lies inside it; the offset is not added again
    body = """
    <tempolist fix="600000">
      <tempo at="960"><tick>0</tick><val>500000</val></tempo>
      <tempo at="21474837"><tick>960</tick><val>1000000</val></tempo>
    </tempolist>
    <miditrack><name>Lead</name><channel>2</channel>
      <part><poslen tick="480" len="2000"/><event tick="480" len="480" a="60" b="90" c="30"/></part>
      <part><poslen tick="960" len="2000"/><event tick="1440" len="240" a="64" b="80"/></part>
    </miditrack>
    <drumtrack><name>Kit</name><part><poslen tick="0" len="10"/>
      <event tick="0" len="10" a="1" b="120" c="64"/></part></drumtrack>
    """
    p = tmp_path / "d.med"
    p.write_text(
        f'<muse version="3.0"><configuration><division>480</division></configuration>'
        f"<song>{body}</song></muse>"
    )
    s = read_muse(p)
    assert s.ticks_per_beat == 480
    lead = s.tracks[0]
    assert [
        (n.start_tick, n.duration_ticks, n.pitch, n.velocity, n.release_velocity)
        for n in lead.notes
    ] == [(480, 480, 60, 90, 30), (1440, 240, 64, 80, 0)]  # an omitted c is 0, as in MusE
    assert lead.notes[1].start_s == pytest.approx(1.0 + 1.0)  # 960 ticks at 120 bpm, 480 at 60 bpm
    kit = s.tracks[1]
    assert kit.is_drum and not lead.is_drum
    # an old-style drum track stores drum-map indices: index 1 sends Bass Drum 1 (GM 36)
    assert kit.notes[0].pitch == 36


def test_tempolist_fix_used_when_no_entries(tmp_path):
    p = _med(
        tmp_path,
        '<tempolist fix="1000000"/><miditrack><part><poslen tick="0"/>'
        '<event tick="384" len="384" a="60" b="90" c="64"/></part></miditrack>',
    )
    assert read_muse(p).tracks[0].notes[0].start_s == pytest.approx(1.0)


@pytest.mark.parametrize(
    "content, message",
    [
        ("", "file is empty"),
        ("<muse><song><miditrack>", "broken MusE XML"),
        ("<notmuse/>", "not a MusE project"),
        (
            '<muse><song><miditrack><part><event len="5" a="60" b="1"/></part></miditrack></song></muse>',
            "has no 'tick' attribute",
        ),
        (
            '<muse><song><miditrack><part><event tick="0" len="-5" a="60" b="1"/></part></miditrack></song></muse>',
            "negative time or length",
        ),
        (
            '<muse><song><miditrack><part><poslen tick="99999999999" len="10"/>'
            '<event tick="0" len="5" a="60" b="1"/></part></miditrack></song></muse>',
            "beyond 0..21474836",
        ),
        (
            '<muse><song><miditrack><part><event tick="21474830" len="50" a="60" b="1"/></part></miditrack></song></muse>',
            "beyond MusE's last tick",
        ),
        ('<muse><song><miditrack><part><event tick="0" len="5" a="60"', "broken MusE XML"),
        (
            '<muse><song><miditrack><part><event tick="x" len="5" a="60" b="1"/></part></miditrack></song></muse>',
            "non-integer tick",
        ),
        (
            "<muse><song><tempolist><tempo><tick>0</tick><val>0</val></tempo></tempolist>"
            '<miditrack><part><event tick="0" len="5" a="60" b="1"/></part></miditrack></song></muse>',
            "tempo 0",
        ),
        (
            '<muse><song><miditrack><part><event tick="0" type="1" a="7"/></part></miditrack></song></muse>',
            "contains no notes",
        ),
        (
            '<muse><song><miditrack><part><event tick="0" len="5" a="200" b="1"/></part></miditrack></song></muse>',
            "0..127",
        ),
    ],
)
def test_bad_muse_files(tmp_path, content, message):
    p = tmp_path / "bad.med"
    p.write_text(content)
    with pytest.raises(InputError, match=message) as exc:
        read_song(p) if content else read_muse(p)
    assert str(p) in str(exc.value)


@pytest.mark.parametrize(
    "content, message",
    [
        ('<muse><song><miditrack><part><event tick="0" len="5" a="60"', "broken MusE XML"),
        (
            '<muse><song><miditrack><part><event len="5" a="60" b="1"/></part></miditrack></song></muse>',
            "has no 'tick' attribute",
        ),
        (
            '<muse><song><miditrack><part><event tick="0" len="-1" a="60" b="1"/></part></miditrack></song></muse>',
            "negative time or length",
        ),
        (
            '<muse><song><miditrack><part><poslen tick="4000000000" len="1"/>'
            '<event tick="0" len="5" a="60" b="1"/></part></miditrack></song></muse>',
            "beyond 0..21474836",
        ),
    ],
)
def test_bad_muse_files_on_the_command_line(cli, tmp_path, content, message):
    bad = tmp_path / "bad.med"
    bad.write_text(content)
    out = tmp_path / "p.json"
    code, stdout, err = cli("dance", bad, "--robot", "al5a", "-o", out)
    assert code == 2 and message in err and str(bad) in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists() and list(tmp_path.iterdir()) == [bad]
