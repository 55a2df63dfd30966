"""Messages a newcomer meets in the first hour: each says what is wrong and what to do."""

from __future__ import annotations


def test_a_song_where_a_performance_is_expected(cli, thesis_mid, tmp_path):
    code, _, err = cli("plot", thesis_mid, "-o", tmp_path / "p.png")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "is a MIDI file, not a performance" in err and "melomotion dance" in err
    med = tmp_path / "s.med"
    med.write_text('<?xml version="1.0"?><muse version="2.0"><song/></muse>')
    code, _, err = cli("export", med)
    assert code == 2 and "is a MusE project, not a performance" in err


def test_export_units_name_the_joints_without_them_and_the_units_that_cover_all(
    cli, tmp_path, thesis_mid
):
    perf = tmp_path / "k.json"
    assert cli("dance", thesis_mid, "--robot", "khr1", "-o", perf)[0] == 0
    code, _, err = cli("export", perf, "--format", "csv", "--units", "asc16")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "no asc16 calibration for 10 of its 20 joints" in err and "l_hip_roll" in err
    covering = err.split("units that cover every joint: ")[1]
    assert "rcb1" in covering and "asc16" not in covering and "degrees" in covering
    code, out, _ = cli("export", perf, "--format", "csv", "--units", "rcb1")
    assert code == 0 and out.startswith("t,")


def test_tempo_zero_says_the_range(cli, thesis_mid, tmp_path):
    code, _, err = cli("dance", thesis_mid, "-r", "al5a", "--tempo", "0", "-o", tmp_path / "p.json")
    assert code == 2 and "greater than 0 and at most 2000" in err
