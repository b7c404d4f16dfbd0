"""mm5 reset / read / close / set and mm5 checkout --system."""

import json
import os

import pytest

from emu.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_read_after_before_statements(capsys):
    code, out, _ = run(capsys, "read", "--json", "--before", "@STEP 50,21,3",
                       "--before", "@SET 50 1@0-100 0@200")
    assert code == 0
    data = json.loads(out)
    assert data["commands"][-1] == {"command": "@READ", "values": data["registers"]}
    assert data["registers"][1] == 3 and data["registers"][0] < 21


def test_reset_frees_the_motors(capsys):
    code, out, _ = run(capsys, "reset", "--json", "--before", "@STEP 50,5,5")
    data = json.loads(out)
    assert code == 0 and data["registers"] == [0] * 6
    assert data["final"]["energised"] == [0] * 6


def test_set_text_report(capsys, tmp_path):
    pytest.importorskip("matplotlib", reason="plots need the [plot] extra")
    events, vcd, plot = tmp_path / "e.csv", tmp_path / "w.vcd", tmp_path / "p.png"
    code, out, _ = run(capsys, "set", "50", "--keys", "1+2@0-200 0@300",
                       "--events", str(events), "--vcd", str(vcd), "--plot", str(plot))
    assert code == 0
    assert "@SET 50" in out and "time per step" in out
    assert events.exists() and vcd.exists() and plot.read_bytes()[:4] == b"\x89PNG"


def test_close_on_a_box(capsys):
    code, out, _ = run(capsys, "close", "50", "--json", "--box", "A=5,0,0.8,0.8,0.4",
                       "--start", "5,0,0.2,-90,0,1.2")
    data = json.loads(out)
    assert code == 0
    assert data["final"]["grip_switch_closed"]
    assert data["boxes"][0]["held"]
    assert data["final"]["hand_opening_in"] == pytest.approx(0.8, abs=1 / 309)


def test_close_faulted_open_with_break(capsys):
    code, out, _ = run(capsys, "close", "--grip-fault", "open", "--keys", "BREAK@500", "--json")
    assert code == 0
    assert json.loads(out)["commands"][-1]["ended_by"] == "break"


def test_set_without_zero_stops_at_the_budget(capsys):
    code, out, err = run(capsys, "set", "--keys", "1@0-100", "--budget-ms", "300")
    assert code == 1
    assert "STOPPED at the T-state budget" in out
    assert "no 0 key" in err and "registers so far" in err


@pytest.mark.parametrize("argv, name", [
    (["set", "--keys", "1@0-100 Z9@200"], "--keys"),
    (["set", "--keys", "1@abc"], "--keys"),
    (["set", "--arm", "3", "--keys", "0@0"], "--arm"),
    (["close", "40000"], "D"),
    (["close", "-1"], "D"),
    (["close", "--box", "A=5,0,1,1,1", "--box", "B=5.5,0,1,1,1,0,0"], "--box"),
    (["close", "--box", "A=5,0,1,1,1,0,3"], "--box"),
    (["read", "--before", "@STEP 50,1,2,3,4,5,6,7"], "--before"),
    (["read", "--before", "@FLY 3"], "--before"),
    (["reset", "--world", "/nonexistent/w.json"], "--world"),
])
def test_bad_input_is_one_line_exit_2_nothing_written(capsys, tmp_path, argv, name):
    events = tmp_path / "e.csv"
    code, out, err = run(capsys, *argv, "--events", str(events))
    assert code == 2
    assert err.count("\n") == 1 and name in err
    assert not events.exists() and out == ""


def test_checkout_system_passes(capsys):
    code, out, _ = run(capsys, "checkout", "--system")
    assert code == 0
    assert "system check-out passed" in out
    assert out.count("  OK") == 15       # (2), the twelve keys of (3)-(8), (9), (10)
    assert "FAILED" not in out


@pytest.mark.parametrize("fault, words", [
    ("open", "BREAK pressed -- the grip switch is open"),
    ("shorted", "the hand did not close -- the grip switch is shorted"),
])
def test_checkout_system_grip_faults(capsys, fault, words):
    code, out, _ = run(capsys, "checkout", "--system", "--grip-fault", fault)
    assert code == 1
    assert words in out and "system check-out FAILED" in out
