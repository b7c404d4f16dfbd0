"""``mm5 step``: the report, the JSON, and the files it writes (whole or not at all)."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from emu.cli import main
from emu.minimover import driver_model as dm
from emu.trs80.clock import CLOCK_HZ
from peripherals.run_record import read_events_csv, read_vcd


def run_cli(capsys, *argv):
    code = main(["step", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_figure_29_text_report(capsys):
    code, out, err = run_cli(capsys, "50", "21", "3")
    assert code == 0 and err == ""
    assert "@STEP 50,21,3" in out
    cont = dm.cont_for_delay(50)
    assert f"D = 50 -> CONT = {cont}" in out
    base_row = next(line for line in out.splitlines() if line.strip().startswith("base (J1)"))
    assert base_row.split()[2:] == ["21", "21", "21", "21", "0", "0"], base_row
    one, two = dm.pass_tstates(cont, 1), dm.pass_tstates(cont, 2)
    assert f"{one} T = {one / CLOCK_HZ * 1000:.4f} ms x17" in out
    assert f"{two} T = {two / CLOCK_HZ * 1000:.4f} ms x3" in out
    assert f"VII-A: 1.2 + 0.03 x 50 = {dm.manual_delay_ms(50):.4f} ms" in out
    schedule = dm.latch_schedule([21, 3, 0, 0, 0, 0], cont, code_address=0x7F00, port=0x98)
    assert f"({schedule.total_tstates} T-states from STEP" in out
    assert "shoulder latched on passes 4, 11, 18 of 21" in out
    assert "fingertip x" in out and "mm)" in out


def test_json_events_carry_t_from_step(capsys):
    code, out, _ = run_cli(capsys, "50", "21", "3", "--json")
    assert code == 0
    doc = json.loads(out)
    call = doc["calls"][0]
    cont = dm.cont_for_delay(50)
    schedule = dm.latch_schedule([21, 3, 0, 0, 0, 0], cont, code_address=doc["load_address"],
                                 port=doc["driver_port"])
    assert [e["t"] for e in call["events"]] == [e.tstate for e in schedule.events]
    assert [e["motor"] for e in call["events"]] == [e.motor for e in schedule.events]
    assert [e["pattern"] for e in call["events"]] == [e.value for e in schedule.events]
    assert call["steps_made"] == [21, 3, 0, 0, 0, 0]
    assert call["tstates"] == schedule.total_tstates
    assert call["cont"] == cont and call["period"]["manual_ms"] == dm.manual_delay_ms(50)
    assert doc["motors_moved"] is True
    assert set(doc["final"]) >= {"joint_angles_deg", "fingertip_in", "fingertip_mm"}


def test_as_listed_json_reports_unclaimed_ports(capsys):
    code, out, _ = run_cli(capsys, "50", "4", "-2", "--as-listed", "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["driver_port"] == 0xC8 and doc["card_base_port"] == 0x98
    assert doc["motors_moved"] is False and doc["calls"][0]["events"] == []
    ports = {e["port"]: e["count"] for e in doc["unclaimed_ports"]}
    assert ports == {0xC8: 4, 0xC9: 2}
    code, out, _ = run_cli(capsys, "50", "4", "-2", "--as-listed")
    assert "no motor moved" in out and "C8H (200): 4 writes" in out


def test_then_carries_phase_and_returns_the_arm(capsys):
    code, out, _ = run_cli(capsys, "50", "21", "3", "--then", "50,-21,-3",
                           "--then", "@STEP 20,0,0,5", "--json")
    assert code == 0
    calls = json.loads(out)["calls"]
    assert [c["command"] for c in calls] == ["@STEP 50,21,3", "@STEP 50,-21,-3",
                                             "@STEP 20,0,0,5"]
    assert calls[1]["phase_before"] == calls[0]["phase_after"]
    assert calls[1]["start_tstate"] >= calls[0]["start_tstate"] + calls[0]["tstates"]
    assert calls[2]["del_words"][5] == calls[2]["joints"][5] + 5   # J6 compensated (coupling 1)


def test_cont_given_directly(capsys):
    code, out, _ = run_cli(capsys, "50", "2", "--cont", "7", "--json")
    call = json.loads(out)["calls"][0]
    assert call["cont"] == 7 and call["cont_given"] is True
    assert call["command"] == "@STEP 50,2 (CONT 7 given directly)"
    assert call["period"]["intervals"][0]["tstates"] == dm.pass_tstates(7, 1)


def test_files_written_whole(capsys, tmp_path):
    csv_path, npz_path = tmp_path / "ev.csv", tmp_path / "ev.npz"
    vcd_path, png_path = tmp_path / "w.vcd", tmp_path / "fig29.png"
    code, out, err = run_cli(capsys, "50", "21", "3", "--events", str(csv_path),
                             "--vcd", str(vcd_path), "--plot", str(png_path))
    assert code == 0, err
    events = read_events_csv(csv_path)
    assert len(events) == 24 and events["motor"].tolist().count(1) == 3
    vcd = read_vcd(vcd_path)
    names = [f"{m}_{w}" for m in ("base", "shoulder", "elbow", "wrist_right", "wrist_left",
                                  "hand") for w in ("phi1", "phi2", "phi3", "phi4")]
    assert set(names) <= set(vcd["signals"])      # the 24 winding lines (and the spec's vectors)
    # The shoulder is sent Table 16 states 1, 2, 3 (5, 4, 6) from free (0):
    # phi1 on then off, phi3 on, phi2 on, at the latch strobes' T-states.
    from fractions import Fraction

    from peripherals.run_record import tstate_to_ns
    clock = Fraction(10_644_500, 6)
    schedule = dm.latch_schedule([21, 3, 0, 0, 0, 0], dm.cont_for_delay(50),
                                 code_address=0x7F00, port=0x98)
    t1, t2, t3 = (tstate_to_ns(e.tstate + 17, clock) for e in schedule.events if e.motor == 1)
    assert vcd["signals"]["shoulder_phi1"] == [(0, 0), (t1, 1), (t2, 0)]
    assert vcd["signals"]["shoulder_phi3"] == [(0, 0), (t1, 1)]
    assert vcd["signals"]["shoulder_phi2"] == [(0, 0), (t3, 1)]
    assert vcd["signals"]["hand_phi1"] == [(0, 0)]
    png = png_path.read_bytes()
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and png.rstrip().endswith(b"IEND\xaeB`\x82")
    code, _, _ = run_cli(capsys, "50", "21", "3", "--events", str(npz_path))
    with np.load(npz_path) as data:
        assert len(data["step_events"]) == 24 and len(data["latch_log"]) == 24
    leftovers = sorted(p.name for p in tmp_path.iterdir())
    assert leftovers == ["ev.csv", "ev.npz", "fig29.png", "w.vcd"], leftovers


@pytest.mark.parametrize("argv, message", [
    (["50", "32768"], "J1: 32768 is outside"),
    (["50", "0", "-32769"], "J2: -32769 is outside"),
    (["50", "1", "2", "3", "4", "5", "6", "7"], "at most six"),
    (["-1", "5"], "D: -1 is outside"),
    (["40000", "5"], "D: 40000 is outside"),
    (["50", "5", "--cont", "65536"], "--cont: 65536 is outside"),
    (["50", "5", "--cont", "x"], "--cont: 'x' is not a whole number"),
    (["50", "5", "--arm", "3"], "--arm 3"),
    (["50", "5", "--load", "7FF0H"], "--load 7FF0H"),
    (["50", "5", "--load", "2000H"], "--load 2000H"),
    (["50", "5", "--load", "zz"], "--load"),
    (["50", "5", "--load-condition", "heavy"], "--load-condition heavy"),
    (["50", "abc"], "J1: 'abc'"),
    (["50", "5", "--then", "50,99999"], "--then #1: J1: 99999"),
    (["50", "0", "0", "20000", "0", "0", "20000"], "J6"),
])
def test_bad_input_one_line_exit_2_nothing_written(capsys, tmp_path, argv, message):
    outputs = ["--events", str(tmp_path / "e.csv"), "--vcd", str(tmp_path / "w.vcd"),
               "--plot", str(tmp_path / "p.png")]
    code, out, err = run_cli(capsys, *argv, *outputs)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mm5 step: error: "), err
    assert message in lines[0], lines[0]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("option, name", [("--events", "e.txt"), ("--vcd", "w.csv"),
                                          ("--plot", "p.jpg")])
def test_bad_output_suffix(capsys, tmp_path, option, name):
    code, _, err = run_cli(capsys, "50", "5", option, str(tmp_path / name))
    assert code == 2 and option in err
    assert list(tmp_path.iterdir()) == []


def test_missing_output_folder(capsys, tmp_path):
    code, _, err = run_cli(capsys, "50", "5", "--plot", str(tmp_path / "no" / "p.png"))
    assert code == 2 and "does not exist" in err
    assert not os.path.exists(tmp_path / "no")


# --------------------------------------------------------------------------- issue 14

def test_cont_takes_hex_like_every_other_number(capsys):
    code, out, _ = run_cli(capsys, "50", "2", "--cont", "0x10", "--json")
    assert code == 0 and json.loads(out)["calls"][0]["cont"] == 16
    code, out, _ = run_cli(capsys, "50", "2", "--cont", "10H", "--json")
    assert json.loads(out)["calls"][0]["cont"] == 16


def test_then_empty_field_is_a_zero_joint(capsys):
    """VII-A: an omitted joint is 0 -- '50,,1' moves the shoulder, not the base."""
    code, out, _ = run_cli(capsys, "50", "--then", "50,,1", "--then", "20,3,", "--json")
    calls = json.loads(out)["calls"]
    assert calls[1]["joints"] == [0, 1, 0, 0, 0, 0]
    assert calls[1]["steps_made"] == [0, 1, 0, 0, 0, 0]
    assert calls[2]["joints"] == [3, 0, 0, 0, 0, 0]


def test_as_listed_values_are_written_as_the_project_writes_hex(capsys):
    code, out, _ = run_cli(capsys, "50", "6", "-2", "--as-listed")
    line = next(l for l in out.splitlines() if l.strip().startswith("0C8H (200)"))
    values = line.split("values ")[1].split()
    # Table 16 from state 0 forwards: 5, 4, 6, 2, 0AH, 8 -- 0AH, never "AH".
    assert values == ["2H", "4H", "5H", "6H", "8H", "0AH"], line


def test_documented_maximum_d_runs(capsys):
    top = dm.max_delay(1)
    assert top == 32003
    code, out, _ = run_cli(capsys, str(top), "1", "--json")
    call = json.loads(out)["calls"][0]
    assert code == 0 and call["cont"] == dm.cont_for_delay(top) and call["steps_made"][0] == 1
    code, _, err = run_cli(capsys, str(top + 1), "1")
    assert code == 2 and f"D: {top + 1} is outside 0..{top}" in err


def test_load_ending_at_the_last_ram_byte_runs(capsys):
    from emu.minimover.armbasic import StepRunner
    top = 0x8000 - StepRunner.footprint()          # 16K: RAM ends at 7FFFH
    code, out, err = run_cli(capsys, "50", "3", "--load", f"{top:04X}H", "--json")
    assert code == 0, err
    assert json.loads(out)["load_address"] == top
    code, _, err = run_cli(capsys, "50", "3", "--load", f"{top + 1:04X}H")
    assert code == 2 and "--load" in err


def test_long_run_is_refused_before_it_starts_with_the_expected_time(capsys):
    from emu.minimover import step_analysis as sa
    expected = sa.expected_tstates([32767, 0, 0, 0, 0, 0], dm.cont_for_delay(32003))
    code, out, err = run_cli(capsys, "32003", "32767")
    assert code == 2 and out == ""
    assert "raise --max-tstates" in err and "h of emulated time" in err
    assert f"{expected:.3g}".replace("e+", "e") in err


def test_max_tstates_budget_is_checked_and_1e300_refused(capsys):
    code, _, err = run_cli(capsys, "50", "21", "3", "--max-tstates", "1000")
    assert code == 2 and "--max-tstates 1000" in err
    with pytest.raises(SystemExit) as exit_info:
        main(["step", "50", "1", "--max-tstates", "1e300"])
    assert exit_info.value.code == 2
    assert "more than 1e15" in capsys.readouterr().err


def test_expected_tstates_is_the_measured_length(capsys):
    from emu.minimover import step_analysis as sa
    from emu.minimover.armbasic import StepRunner
    runner = StepRunner(1)
    for words, cont in (([21, 3, 0, 0, 0, 0], 126), ([-5, 7, 0, -7, 2, 1], 23),
                        ([0] * 6, 1), ([-300, 2, 0, 0, 0, 299], 0x10)):
        assert sa.expected_tstates(words, cont) == runner.call_driver(words, cont).tstates


def test_long_run_announces_its_emulated_time(capsys, monkeypatch):
    from emu.minimover import step_report
    monkeypatch.setattr(step_report, "LONG_RUN_TSTATES", 10_000)
    code, out, err = run_cli(capsys, "50", "21", "3")
    assert code == 0 and "of emulated time" in err and "this takes a while" in err


def test_plot_without_matplotlib_fails_before_the_run(capsys, tmp_path, monkeypatch):
    import sys
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    code, out, err = run_cli(capsys, "50", "21", "3", "--events", str(tmp_path / "e.csv"),
                             "--plot", str(tmp_path / "p.png"))
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "pip install" in err and "matplotlib" in err
    assert list(tmp_path.iterdir()) == []


def test_events_suffix_is_case_insensitive(capsys, tmp_path):
    target = tmp_path / "E.CSV"
    code, _, err = run_cli(capsys, "50", "2", "--events", str(target))
    assert code == 0, err
    assert target.read_text().splitlines()[0].startswith("tstate,seconds,motor")


def test_then_start_is_the_previous_end_plus_the_call(capsys):
    """Between calls nothing runs: the next STEP starts 17 T (CALL nn) after
    the previous RET ended."""
    code, out, _ = run_cli(capsys, "50", "21", "3", "--then", "50,-21,-3", "--json")
    first, second = json.loads(out)["calls"]
    assert first["start_tstate"] == 17
    assert second["start_tstate"] == first["start_tstate"] + first["tstates"] + 17


def test_events_csv_columns_read_by_the_standard_library(capsys, tmp_path):
    """Read the CSV with csv.DictReader, not with our own reader: the columns
    a spreadsheet sees."""
    import csv
    target = tmp_path / "ev.csv"
    run_cli(capsys, "50", "21", "3", "--events", str(target))
    with open(target, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 24
    base = [r for r in rows if r["motor"] == "0"]
    assert len(base) == 21 and all(r["direction"] == "1" and r["moved"] == "1" for r in base)
    assert int(rows[-1]["pos_base"]) == 21 and int(rows[-1]["pos_shoulder"]) == 3
    cont = dm.cont_for_delay(50)
    schedule = dm.latch_schedule([21, 3, 0, 0, 0, 0], cont, code_address=0x7F00, port=0x98)
    assert [int(r["tstate"]) - 17 for r in rows] == [e.tstate for e in schedule.events]
    assert float(rows[0]["seconds"]) == pytest.approx(int(rows[0]["tstate"]) / CLOCK_HZ, rel=1e-12)
