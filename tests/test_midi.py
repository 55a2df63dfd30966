"""The MIDI reader against files written by mido (an independent encoder) and by hand."""

import struct

import mido
import pytest
from conftest import mido_file
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from melomotion.errors import InputError
from melomotion.music import read_midi, read_song, write_midi
from melomotion.music.midi import parse_midi_bytes


def _notes(score, track=0):
    return [
        (n.start_tick, n.duration_ticks, n.pitch, n.velocity, n.release_velocity)
        for n in score.tracks[track].notes
    ]


def test_type1_notes_tempo_and_seconds(write_mid):
    notes = [(0, 480, 60, 100, 40), (480, 240, 64, 90, 64), (960, 960, 67, 80, 64)]
    path = write_mid([notes], ticks_per_beat=480, tempos=[(0, 500_000), (960, 1_000_000)])
    s = read_midi(path)
    assert s.ticks_per_beat == 480
    assert _notes(s) == notes
    starts = [n.start_s for n in s.tracks[0].notes]
    assert starts == pytest.approx([0.0, 0.5, 1.0])
    assert s.tracks[0].notes[2].duration_s == pytest.approx(2.0)  # at 60 bpm
    assert s.tempo_map.changes == ((0, 500_000), (960, 1_000_000))


def test_type0_is_split_by_channel_and_drums_flagged(write_mid):
    mel = [(0, 100, 72, 90, 64), (480, 100, 74, 90, 64)]
    drum = [(0, 50, 36, 120, 64), (240, 50, 38, 110, 64)]
    path = write_mid([mel, drum], channels=[0, 9], type=0)
    assert mido.MidiFile(path).type == 0
    s = read_midi(path)
    assert len(s.tracks) == 2
    assert [t.channel for t in s.tracks] == [0, 9]
    assert [t.is_drum for t in s.tracks] == [False, True]
    assert _notes(s, 0) == mel and _notes(s, 1) == drum


def test_note_on_velocity_zero_is_note_off_and_running_status(tmp_path):
    # hand-written track: note_on C4, then running status for the note-on-velocity-0 off,
    # another note, and an off via running status again
    body = bytes(
        [
            0x00,
            0xFF,
            0x51,
            0x03,
            0x07,
            0xA1,
            0x20,  # tempo 500000
            0x00,
            0x90,
            60,
            100,  # note on
            0x83,
            0x60,
            60,
            0,  # delta 480, running status: note on vel 0 = off
            0x00,
            64,
            90,  # running status: note on E4
            0x81,
            0x70,
            64,
            0,  # delta 240
            0x00,
            0xFF,
            0x2F,
            0x00,
        ]
    )
    data = (
        b"MThd" + struct.pack(">IHHH", 6, 0, 1, 480) + b"MTrk" + struct.pack(">I", len(body)) + body
    )
    path = tmp_path / "rs.mid"
    path.write_bytes(data)
    s = read_midi(path)
    assert _notes(s) == [(0, 480, 60, 100, 64), (480, 240, 64, 90, 64)]
    # mido agrees on the messages
    msgs = [m for m in mido.MidiFile(path) if m.type == "note_on"]
    assert [(m.note, m.velocity) for m in msgs] == [(60, 100), (60, 0), (64, 90), (64, 0)]


def test_overlapping_notes_of_same_pitch_pair_first_in_first_out(tmp_path):
    mid = mido.MidiFile(ticks_per_beat=96)
    t = mido.MidiTrack()
    mid.tracks.append(t)
    t.append(mido.Message("note_on", note=60, velocity=100, time=0))
    t.append(mido.Message("note_on", note=60, velocity=50, time=48))
    t.append(mido.Message("note_off", note=60, velocity=10, time=48))  # closes the first
    t.append(mido.Message("note_off", note=60, velocity=20, time=96))  # closes the second
    path = tmp_path / "ov.mid"
    mid.save(path)
    assert _notes(read_midi(path)) == [(0, 96, 60, 100, 10), (48, 144, 60, 50, 20)]


def test_unterminated_note_closes_at_end_of_track(tmp_path):
    mid = mido.MidiFile(ticks_per_beat=96)
    t = mido.MidiTrack()
    mid.tracks.append(t)
    t.append(mido.Message("note_on", note=60, velocity=100, time=10))
    t.append(mido.Message("control_change", control=7, value=100, time=86))
    mid.save(tmp_path / "open.mid")
    assert _notes(read_midi(tmp_path / "open.mid")) == [(10, 86, 60, 100, 64)]


def test_any_ticks_per_beat_and_many_tempo_changes(write_mid):
    tempos = [(i * 100, 300_000 + 20_000 * i) for i in range(40)]
    notes = [(i * 50, 40, 60 + i % 12, 90, 64) for i in range(80)]
    path = write_mid([notes], ticks_per_beat=100, tempos=tempos)
    s = read_midi(path)
    assert len(s.tempo_map.changes) == 40
    # compare with mido's own tick->second conversion over the merged file
    expected = []
    now = 0.0
    for msg in mido.MidiFile(path):
        now += msg.time
        if msg.type == "note_on" and msg.velocity:
            expected.append(now)
    assert [n.start_s for n in s.tracks[0].notes] == pytest.approx(expected, abs=1e-9)


def test_smpte_division(tmp_path):
    # 25 fps, 40 ticks per frame = 1000 ticks per second, tempo events ignored
    body = bytes([0x00, 0x90, 60, 100, 0x87, 0x68, 0x80, 60, 0, 0x00, 0xFF, 0x2F, 0x00])
    div = ((256 - 25) << 8) | 40
    data = (
        b"MThd" + struct.pack(">IHHH", 6, 0, 1, div) + b"MTrk" + struct.pack(">I", len(body)) + body
    )
    p = tmp_path / "smpte.mid"
    p.write_bytes(data)
    n = read_midi(p).tracks[0].notes[0]
    assert n.duration_ticks == 1000 and n.duration_s == pytest.approx(1.0)


def test_write_midi_round_trip(tmp_path, write_mid):
    notes = [(0, 480, 60, 100, 40), (480, 0, 62, 90, 64), (960, 960, 67, 80, 64)]
    s = read_midi(
        write_mid(
            [notes, [(0, 100, 36, 90, 64)]], channels=[0, 9], tempos=[(0, 500_000), (480, 400_000)]
        )
    )
    out = write_midi(s, tmp_path / "again.mid")
    s2 = read_midi(out)
    assert [_notes(s2, i) for i in range(2)] == [_notes(s, i) for i in range(2)]
    assert s2.tempo_map == s.tempo_map and s2.tracks[1].is_drum


note_lists = st.lists(
    st.tuples(
        st.integers(0, 5000),
        st.integers(1, 1000),
        st.integers(0, 127),
        st.integers(1, 127),
        st.integers(0, 127),
    ),
    min_size=1,
    max_size=40,
)


def _no_same_pitch_overlap(notes):
    """Drop notes that overlap an earlier note of the same pitch (their pairing is ambiguous)."""
    kept, busy = [], {}
    for s, d, p, v, r in sorted(notes):
        if s >= busy.get(p, -1):
            kept.append((s, d, p, v, r))
            busy[p] = s + d
    return kept


@settings(max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    tracks=st.lists(note_lists, min_size=1, max_size=3),
    tpb=st.sampled_from([48, 96, 384, 480, 960]),
    tempos=st.lists(st.tuples(st.integers(0, 6000), st.integers(200_000, 2_000_000)), max_size=5),
)
def test_mido_round_trip_property(tmp_path, tracks, tpb, tempos):
    """Write with mido, read back: the same notes, ticks and seconds."""
    tracks = [_no_same_pitch_overlap(t) for t in tracks]
    mid = mido_file(tracks, ticks_per_beat=tpb, tempos=[(0, 500_000), *tempos])
    path = tmp_path / "rt.mid"
    mid.save(path)
    s = read_midi(path)
    got = [sorted(_notes(s, i)) for i in range(len(s.tracks))]
    assert got == [sorted(t) for t in tracks]
    # seconds agree with mido's playback clock
    mido_on = []
    now = 0.0
    for msg in mido.MidiFile(path):
        now += msg.time
        if msg.type == "note_on" and msg.velocity:
            mido_on.append(now)
    ours = sorted(n.start_s for tr in s.tracks for n in tr.notes)
    assert ours == pytest.approx(sorted(mido_on), abs=1e-6)


@pytest.mark.parametrize(
    "data, message",
    [
        (b"", "file is empty"),
        (b"hello world, not midi at all", "not a MIDI file"),
        (b"MThd\x00\x00", "truncated MIDI header"),
        (b"MThd" + struct.pack(">IHHH", 6, 2, 1, 96), "type 2"),
        (
            b"MThd"
            + struct.pack(">IHHH", 6, 1, 2, 96)
            + b"MTrk"
            + struct.pack(">I", 4)
            + b"\x00\xff\x2f\x00",
            "header declares 2 tracks, file holds 1",
        ),
        (
            b"MThd"
            + struct.pack(">IHHH", 6, 0, 1, 96)
            + b"MTrk"
            + struct.pack(">I", 100)
            + b"\x00\x90\x3c",
            "track 0 is cut short",
        ),
        (
            b"MThd"
            + struct.pack(">IHHH", 6, 0, 1, 96)
            + b"MTrk"
            + struct.pack(">I", 3)
            + b"\x00\x90\x3c",
            "track 0 ends inside an event",
        ),
        (
            b"MThd"
            + struct.pack(">IHHH", 6, 0, 1, 96)
            + b"MTrk"
            + struct.pack(">I", 4)
            + b"\x00\x3c\x40\x00",
            "no running status",
        ),
        (
            b"MThd"
            + struct.pack(">IHHH", 6, 0, 1, 0)
            + b"MTrk"
            + struct.pack(">I", 4)
            + b"\x00\xff\x2f\x00",
            "ticks per beat is 0",
        ),
    ],
)
def test_bad_bytes_raise_input_error(data, message):
    with pytest.raises(InputError, match=message):
        parse_midi_bytes(data, source="x.mid")


def test_no_notes_and_tempo_zero(tmp_path):
    mid = mido.MidiFile()
    t = mido.MidiTrack()
    mid.tracks.append(t)
    t.append(mido.Message("program_change", program=5))
    mid.save(tmp_path / "silent.mid")
    with pytest.raises(InputError, match="silent.mid: MIDI file contains no notes"):
        read_midi(tmp_path / "silent.mid")
    body = bytes(
        [
            0x00,
            0xFF,
            0x51,
            0x03,
            0,
            0,
            0,
            0x00,
            0x90,
            60,
            100,
            0x60,
            0x80,
            60,
            0,
            0x00,
            0xFF,
            0x2F,
            0x00,
        ]
    )
    data = (
        b"MThd" + struct.pack(">IHHH", 6, 0, 1, 96) + b"MTrk" + struct.pack(">I", len(body)) + body
    )
    (tmp_path / "t0.mid").write_bytes(data)
    with pytest.raises(InputError, match="tempo 0"):
        read_song(tmp_path / "t0.mid")


def test_read_song_sniffs_content(tmp_path, write_mid):
    path = write_mid([[(0, 10, 60, 100, 64)]])
    renamed = tmp_path / "song.bin"
    renamed.write_bytes(path.read_bytes())
    assert read_song(renamed).tracks[0].notes[0].pitch == 60
    (tmp_path / "x.txt").write_text("just text")
    with pytest.raises(InputError, match="unknown song format"):
        read_song(tmp_path / "x.txt")
    with pytest.raises(InputError, match="file not found"):
        read_song(tmp_path / "missing.mid")
