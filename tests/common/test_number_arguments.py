"""Every command-line number goes through emu/common/numbers.py: ASCII digits only,
and a number too long for any Z-80 quantity is one clear error (issue 14)."""

from __future__ import annotations

import pytest

from emu.cli import main as mm5_main

HUGE = "1" * 5000


@pytest.mark.parametrize("argv,message", [
    (["step", "٥٠", "1"], "D: '٥٠' is not a whole number"),
    (["step", "50", "١"], "J1: '١' is not a whole number"),
    (["step", "50", HUGE], "J1: '" + "1" * 40 + "'... is not a whole number (number too long (5000 digits; at most 80))"),
    (["step", "50", "1_0"], "J1: '1_0' is not a whole number"),
    (["timing", "--delays", "٥٠"], "--delays: '٥٠' is not a whole number"),
    (["timing", "--conts", HUGE], "--conts: '" + "1" * 40 + "'... is not a whole number"),
    (["timing", "--steps", "٥٠"], "--steps ٥٠: give a whole number 2..1000"),
    (["disasm", "x.bin", "--length", "١٠"], "--length: not a number: '١٠'"),
    (["disasm", "x.bin", "--length", HUGE], "number too long (5000 digits; at most 80)"),
    (["asm", "x.asm", "--org", "٧٠٠٠H"], "--org: not an address: '٧٠٠٠H'"),
])
def test_number_arguments_are_ascii_and_bounded(argv, message, capsys):
    assert mm5_main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_run_budget_and_addresses_refuse_non_ascii_digits(tmp_path, capsys):
    prog = tmp_path / "halt.bin"
    prog.write_bytes(b"\x76")
    with pytest.raises(SystemExit):
        mm5_main(["run", str(prog), "--org", "٠"])
    assert "not an address" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        mm5_main(["run", str(prog), "--org", "0", "--max-tstates", "١e9"])
    assert "not a whole number of T-states" in capsys.readouterr().err


# -- parse_finite: every command's decimal option (--budget-ms, --start) ------



from emu.common.errors import UserError
from emu.common.numbers import parse_finite


@pytest.mark.parametrize("text, value", [("0", 0.0), ("-90", -90.0), ("2.5", 2.5),
                                         ("1e3", 1000.0), (" 7 ", 7.0)])
def test_parse_finite_reads_decimals(text, value):
    assert parse_finite(text, "--x") == value


@pytest.mark.parametrize("text, why", [("nan", "finite"), ("inf", "finite"), ("-inf", "finite"),
                                       ("1e999", "finite"), ("", "not a number"),
                                       ("x", "not a number"), ("1,5", "not a number")])
def test_parse_finite_refuses_with_the_option_named(text, why):
    with pytest.raises(UserError) as info:
        parse_finite(text, "--budget-ms")
    assert str(info.value).startswith("--budget-ms:") and why in str(info.value)
    assert "\n" not in str(info.value)
