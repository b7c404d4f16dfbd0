"""emu/minimover/timing_report.py check_parameters (mm5 timing's checks) and
emu/common/numbers.py parse_int_list (its sweeps)."""

from __future__ import annotations

import pytest

from emu.common.errors import UserError
from emu.common.numbers import parse_int_list
from emu.minimover.timing_experiment import DEFAULT_CONTS, DEFAULT_DELAYS
from emu.minimover.timing_report import check_parameters, jsonable


def test_parse_int_list_notations_and_separators():
    assert parse_int_list("0,50, 100", (), "--x", 0, 200) == [0, 50, 100]
    assert parse_int_list(" 7EH 0x10\t$20 ", (), "--x", 0, 200) == [0x7E, 0x10, 0x20]
    assert parse_int_list(None, (3, 4), "--x", 0, 9) == [3, 4]


def test_parse_int_list_bounds_are_inclusive():
    assert parse_int_list("0,9", (), "--x", 0, 9) == [0, 9]
    with pytest.raises(UserError, match=r"^--x: 10 is outside 0\.\.9$"):
        parse_int_list("10", (), "--x", 0, 9)
    with pytest.raises(UserError, match=r"^--x: -1 is outside 0\.\.9$"):
        parse_int_list("-1", (), "--x", 0, 9)


def test_parse_int_list_refusals():
    with pytest.raises(UserError, match=r"^--x: no values given$"):
        parse_int_list(" , ", (), "--x", 0, 9)
    with pytest.raises(UserError, match=r"^--x: 'x' is not a whole number$"):
        parse_int_list("1,x", (), "--x", 0, 9)
    long = "y" * 50
    with pytest.raises(UserError, match=r"^--x: '" + "y" * 40 + r"'\.\.\. is not a whole number$"):
        parse_int_list(long, (), "--x", 0, 9)


def test_check_parameters_defaults_and_values():
    params = check_parameters(None, None, "8", "1")
    assert params.delays == list(DEFAULT_DELAYS) and params.conts == list(DEFAULT_CONTS)
    assert (params.steps, params.arm, params.plot) == (8, 1, None)
    assert check_parameters("20,50", "0,65535", 2, " 2 ").conts == [0, 65535]


@pytest.mark.parametrize("steps", ["2", "1000", " 10 "])
def test_steps_accepted(steps):
    assert check_parameters(None, None, steps, "1").steps == int(steps)


@pytest.mark.parametrize("steps", ["1", "1001", "2.0", "-5", "", "10000"])
def test_steps_refused(steps):
    with pytest.raises(UserError, match=r"^--steps .*: give a whole number 2\.\.1000$"):
        check_parameters(None, None, steps, "1")


def test_conts_and_arm_and_plot_refused(tmp_path):
    with pytest.raises(UserError, match=r"^--conts: 65536 is outside 0\.\.65535$"):
        check_parameters(None, "65536", "8", "1")
    with pytest.raises(UserError, match=r"^--arm 3: choose 1"):
        check_parameters(None, None, "8", "3")
    with pytest.raises(UserError, match=r"the name must end in \.png$"):
        check_parameters(None, None, "8", "1", str(tmp_path / "p.jpg"))
    with pytest.raises(UserError, match=r"does not exist$"):
        check_parameters(None, None, "8", "1", str(tmp_path / "no" / "p.png"))
    assert check_parameters(None, None, "8", "1", str(tmp_path / "p.PNG")).plot.endswith("PNG")


def test_jsonable_keys_are_strings():
    assert jsonable({1: {2: (3, 4)}, "a": [{5: 6}]}) == {"1": {"2": [3, 4]}, "a": [{"5": 6}]}
