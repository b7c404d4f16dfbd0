"""emu/minimover/step_report.py: mm5 step's budget check before a run, its
number formats, and its files (the report text itself is pinned by
tests/commands/test_step_command.py)."""

from __future__ import annotations

import pytest

from emu.common.errors import UserError
from emu.minimover import requests, step_report
from emu.minimover.step_analysis import expected_tstates


def _need(*statements) -> int:
    return sum(expected_tstates(list(r.del_words), r.cont_word) for r in statements)


def test_a_budget_spent_exactly_is_enough_and_one_less_is_refused():
    request = requests.parse_statement("@STEP 50,21,3")
    need = _need(request)
    assert step_report.check_budget([request], need) is None
    with pytest.raises(UserError, match=r"raise --max-tstates"):
        step_report.check_budget([request], need - 1)


def test_the_budget_counts_every_statement():
    one = requests.parse_statement("@STEP 50,21,3")
    two = requests.parse_statement("@STEP 20,-5,0,7")
    need = _need(one, two)
    assert need > _need(one) and need > _need(two)
    assert step_report.check_budget([one, two], need) is None
    with pytest.raises(UserError):
        step_report.check_budget([one, two], need - 1)


def test_a_long_run_is_announced_from_its_threshold_on(monkeypatch):
    request = requests.parse_statement("@STEP 50,21,3")
    need = _need(request)
    monkeypatch.setattr(step_report, "LONG_RUN_TSTATES", need + 1)
    assert step_report.check_budget([request], 10**9) is None
    monkeypatch.setattr(step_report, "LONG_RUN_TSTATES", need)
    warning = step_report.check_budget([request], 10**9)
    assert warning.endswith("this takes a while")
    assert f"({step_report.count_text(need)} T-states)" in warning


@pytest.mark.parametrize("value, text", [(0, "0"), (99_999, "99999"), (100_000, "1e5"),
                                         (55_900_000_000, "5.59e10"), (10**9, "1e9")])
def test_count_text(value, text):
    assert step_report.count_text(value) == text


@pytest.mark.parametrize("seconds, text", [(0, "0.0 s"), (59.94, "59.9 s"), (60, "1.0 min"),
                                           (3599, "60.0 min"), (3600, "1.0 h")])
def test_emulated_time_text(seconds, text):
    from emu.trs80.clock import CLOCK_HZ

    assert step_report.emulated_time_text(round(seconds * CLOCK_HZ)) == text
