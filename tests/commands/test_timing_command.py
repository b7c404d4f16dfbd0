"""``mm5 timing``: measured periods against the static count and the manual."""

from __future__ import annotations

import json

import pytest

from emu.cli import main
from emu.minimover import driver_model as dm
from emu.trs80.clock import CLOCK_HZ


@pytest.fixture(scope="module")
def results():
    import contextlib
    import io

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        code = main(["timing", "--delays", "0,50,100", "--conts", "1,126,1000", "--steps", "4",
                     "--json"])
    assert code == 0
    return json.loads(buffer.getvalue())


def test_delay_sweep_measured_equals_static_pass_length(results):
    for row in results["delay_sweep"]:
        cont = dm.cont_for_delay(row["delay"])
        assert row["cont"] == cont
        for s, m in row["by_motors"].items():
            assert m["intervals"] == 3
            assert m["distinct_tstates"] == [dm.pass_tstates(cont, int(s))], (
                f"D={row['delay']} s={s}: measured {m['distinct_tstates']}, static "
                f"{dm.pass_tstates(cont, int(s))}")


def test_delay_fit_is_near_the_manual_line(results):
    fit = results["delay_fits"]["1"]
    # VII-A: 1.2 ms + 0.03 ms per D; the rounding of CONT (26 T per turn)
    # keeps each period within 13 T = 7.3 us of it (docs/driver.md section 7).
    half_turn_ms = 13 / CLOCK_HZ * 1000
    assert abs(fit["intercept_ms"] - 1.2) < 2 * half_turn_ms
    assert abs(fit["slope_ms_per_d"] - 0.03) < 2 * half_turn_ms / 50
    assert fit["max_manual_difference_us"] <= half_turn_ms * 1000 + 1e-9


def test_cont_sweep_and_motor_count_fits(results):
    for row in results["cont_sweep"]:
        assert row["tstates"] == dm.pass_tstates(row["cont"], 1)
    fit = results["cont_fit"]
    assert fit["slope_tstates_per_turn"] == pytest.approx(dm.delay_iteration_tstates())
    assert fit["intercept_tstates"] == pytest.approx(dm.pass_tstates(1, 1)
                                                     - dm.delay_iteration_tstates())
    motor_fit = results["motor_count"]["fit"]
    assert motor_fit["slope_tstates_per_motor"] == pytest.approx(dm.step_extra_tstates())


def test_figure_29_and_first_write(results):
    f29 = results["figure_29"]
    cont = dm.cont_for_delay(50)
    assert dict((int(t), n) for t, n in f29["base_intervals"]) == {
        dm.pass_tstates(cont, 1): 17, dm.pass_tstates(cont, 2): 3}
    assert results["first_latch_write"]["t"] == results["first_latch_write"]["static"]


def test_table_3_slips_exactly_when_faster_than_the_rate(results):
    rates = {"none": 525, "half": 370, "rated": 230}    # Table 3
    seen = set()
    for entry in results["table_3"]:
        assert entry["table_3_rate"] == rates[entry["load"]]
        for s, m in entry["by_motors"].items():
            period = m["period_tstates"]
            assert period == dm.pass_tstates(dm.cont_for_delay(entry["delay"]), int(s))
            too_fast = period * entry["table_3_rate"] < CLOCK_HZ
            seen.add(too_fast)
            assert (m["shoulder_slipped"] > 0) == too_fast, (
                f"D={entry['delay']} load {entry['load']} s={s}: period {period} T, "
                f"slipped {m['shoulder_slipped']}")
    assert seen == {True, False}


def test_text_report_and_plot(capsys, tmp_path):
    png = tmp_path / "timing.png"
    code = main(["timing", "--delays", "0,20", "--conts", "1,2", "--steps", "3",
                 "--plot", str(png)])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "measured = static count (docs/driver.md) in" in out and "DISAGREEMENT" not in out
    assert png.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")
    assert [p.name for p in tmp_path.iterdir()] == ["timing.png"]


@pytest.mark.parametrize("argv, message", [
    (["--delays", "-1"], "--delays: -1 is outside"),
    (["--delays", "5,x"], "--delays: 'x'"),
    (["--conts", "70000"], "--conts: 70000 is outside"),
    (["--steps", "1"], "--steps 1"),
    (["--arm", "0"], "--arm 0"),
    (["--plot", "t.txt"], "--plot t.txt"),
])
def test_bad_input(capsys, tmp_path, argv, message):
    code = main(["timing", *argv])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and message in err, err


def test_lowest_no_slip_delay_is_the_boundary(results):
    for entry in results["table_3"]:
        low = entry["lowest_no_slip_delay"]
        checks = {int(d): c for d, c in entry["lowest_no_slip_check"].items()}
        threshold = CLOCK_HZ / entry["table_3_rate"]
        assert checks[low]["shoulder_slipped"] == 0 and checks[low]["period_tstates"] >= threshold
        assert checks[low - 1]["shoulder_slipped"] > 0
        assert checks[low - 1]["period_tstates"] < threshold


def test_one_value_sweeps_say_why_there_is_no_fit(capsys):
    code = main(["timing", "--delays", "50", "--conts", "65535", "--steps", "2"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "least-squares line through" not in out
    assert "(no least-squares line: it needs two or more different D values)" in out
    assert "(no fit: it needs two or more different CONT values)" in out
    row = next(l for l in out.splitlines() if l.strip().startswith("65535 "))
    assert str(dm.pass_tstates(65535, 1)) in row and "DIFFERS" not in row


def test_table_3_close_verdict_names_our_rule(capsys):
    main(["timing", "--delays", "50", "--conts", "1", "--steps", "2"])
    out = capsys.readouterr().out
    # D = 50, one motor: 4794 T against 4794.8 T, 0.8 T short (Table 3, half load).
    line = next(l for l in out.splitlines()
                if l.strip().startswith(f"s=1: {dm.pass_tstates(dm.cont_for_delay(50), 1)} T")
                and "rests on our D -> CONT rule" in l)
    assert "by 0.8 T" in line


def test_plot_needs_matplotlib_before_the_run(capsys, monkeypatch, tmp_path):
    import sys
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    code = main(["timing", "--plot", str(tmp_path / "t.png")])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and "pip install" in err and err.count("\n") == 1


def test_hex_values_in_sweeps(capsys):
    assert main(["timing", "--delays", "0,32H", "--conts", "7EH", "--steps", "2", "--json"]) == 0
    results = json.loads(capsys.readouterr().out)
    assert [r["delay"] for r in results["delay_sweep"]] == [0, 50]
    assert [r["cont"] for r in results["cont_sweep"]] == [126]
