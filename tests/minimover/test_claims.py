"""The claims ledger (emu/minimover/claims.py, claim_checks.py, claims.toml):
the verdict rules at their edges, the data file's checks, the quotes against
the manual, the committed docs/claims.md against a fresh run, and measured
figures against independent counts."""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import pytest

from emu.common.errors import UserError
from emu.minimover import claim_checks as cc
from emu.minimover import claims as cl
from emu.minimover import driver_model as dm
from emu.trs80.clock import CLOCK_HZ
from peripherals import kinematics as kin

ROOT = Path(__file__).resolve().parents[2]
MANUAL = ROOT.parent / "shared" / "manual" / "minimover5_manual.txt"


def claim(**fields) -> cl.Claim:
    base = {"id": "x", "where": "VII-A", "quote": "q", "kind": "compare", "manual": 1.0,
            "check": "fake"}
    base.update(fields)
    return cl.Claim(**base)


@pytest.fixture(scope="module")
def ledger():
    """One run of the whole ledger (the figures the docs test compares)."""
    context = cc.Context()
    claims = cl.load_claims()
    return claims, cl.run_ledger(claims, context=context), context


@pytest.fixture(scope="module")
def rows(ledger):
    return {row.claim.id: row for row in ledger[1]}


# -- verdicts -----------------------------------------------------------------------

@pytest.mark.parametrize("measured, expected", [
    (1.0, cl.HOLDS), (1.1, cl.HOLDS), (0.9, cl.HOLDS),          # at holds_within
    (1.1001, cl.APPROX), (1.3, cl.APPROX), (0.7, cl.APPROX),    # just past, at approx
    (1.3001, cl.FAILS), (0.6999, cl.FAILS)])
def test_equal_verdict_edges(measured, expected):
    c = claim(holds_within=0.1, approx_within=0.3, approx_why="why")
    assert cl.verdict(c, measured)[0] == expected


def test_a_figure_exactly_at_the_tolerance_holds():
    # the float slack lets a figure at the tolerance count, and nothing past it
    assert cl.verdict(claim(manual=0.0), cl.EPSILON)[0] == cl.HOLDS
    assert cl.verdict(claim(manual=0.0), 3 * cl.EPSILON)[0] == cl.FAILS
    c = claim(manual=0.0, approx_within=0.5, approx_why="w")
    assert cl.verdict(c, 0.5 + cl.EPSILON)[0] == cl.APPROX
    assert cl.verdict(c, 0.5 + 3 * cl.EPSILON)[0] == cl.FAILS


def test_exact_claim_without_approx_fails_just_off():
    c = claim(manual=3)
    assert cl.verdict(c, 3) == (cl.HOLDS, 0)
    assert cl.verdict(c, 4) == (cl.FAILS, 1)
    assert cl.verdict(c, 2)[0] == cl.FAILS


@pytest.mark.parametrize("measured, expected", [
    (0.5, cl.HOLDS), (1.0, cl.HOLDS), (1.25, cl.APPROX), (1.2501, cl.FAILS)])
def test_at_most(measured, expected):
    c = claim(compare="at-most", approx_within=0.25, approx_why="why")
    assert cl.verdict(c, measured)[0] == expected


@pytest.mark.parametrize("measured, expected", [
    (1.5, cl.HOLDS), (1.0, cl.HOLDS), (0.75, cl.APPROX), (0.7499, cl.FAILS)])
def test_at_least(measured, expected):
    c = claim(compare="at-least", approx_within=0.25, approx_why="why")
    assert cl.verdict(c, measured)[0] == expected


@pytest.mark.parametrize("measured, expected", [
    (210.0, cl.HOLDS), (190.0, cl.HOLDS), (220.0, cl.APPROX), (220.5, cl.FAILS)])
def test_relative_tolerance(measured, expected):
    c = claim(manual=200, relative=True, holds_within=0.05, approx_within=0.1, approx_why="w")
    assert cl.verdict(c, measured)[0] == expected


def test_relative_against_zero():
    c = claim(manual=0, relative=True)
    assert cl.verdict(c, 0)[0] == cl.HOLDS
    assert cl.verdict(c, 1)[0] == cl.FAILS


def test_list_worst_element_counts():
    c = claim(manual=(1.0, 2.0, 3.0), holds_within=0.1)
    assert cl.verdict(c, (1.05, 2.0, 2.92)) == (cl.HOLDS, pytest.approx(-0.08))
    assert cl.verdict(c, (1.0, 2.2, 3.0)) == (cl.FAILS, pytest.approx(0.2))
    assert cl.verdict(c, (1.0, 2.0))[0] == cl.FAILS          # wrong length
    c = claim(manual=(2.0, -4.0), relative=True, holds_within=0.25)
    assert cl.verdict(c, (3.0, -4.0))[0] == cl.HOLDS          # 1 / max |manual| = 0.25


def test_equal_only_values():
    assert cl.verdict(claim(manual=True), True) == (cl.HOLDS, None)
    assert cl.verdict(claim(manual=True), False) == (cl.FAILS, None)
    assert cl.verdict(claim(manual=True), 1)[0] == cl.FAILS   # a number is not yes
    assert cl.verdict(claim(manual="runs on"), "runs on")[0] == cl.HOLDS
    assert cl.verdict(claim(manual="runs on"), "returns")[0] == cl.FAILS
    assert cl.verdict(claim(manual=(1, "a")), [1, "a"])[0] == cl.HOLDS
    assert cl.verdict(claim(manual=()), ())[0] == cl.HOLDS
    assert cl.verdict(claim(manual=()), (1,))[0] == cl.FAILS


def test_input_kind():
    c = claim(kind="input", manual=309)
    assert cl.verdict(c, 309) == (cl.INPUT, 0)
    assert cl.verdict(c, 310)[0] == cl.FAILS                   # the model departs
    c = claim(kind="input", manual=1.0, approx_within=0.5, approx_why="w")
    assert cl.verdict(c, 1.4)[0] == cl.INPUT


def test_run_claim_kinds_and_errors():
    calls = []

    def fake(ctx, value=1.0):
        calls.append(value)
        return value

    def measured(ctx):
        return cc.Measured([1, 2], "detail")

    def broken(ctx):
        raise ZeroDivisionError("division by zero")
    checks = {"fake": fake, "measured": measured, "broken": broken}
    rows = cl.run_ledger([
        claim(id="a", args={"value": 2.0}),
        claim(id="b", kind="not-checkable", reason="no torque", check=None),
        claim(id="c", check="broken"),
        claim(id="d", check="measured", manual=(1, 2)),
        claim(id="e", kind="input")], checks=checks)
    assert [r.verdict for r in rows] == [cl.FAILS, cl.NOT_CHECKABLE, cl.ERROR, cl.HOLDS, cl.INPUT]
    assert calls == [2.0, 1.0]                        # no check for "not checkable"
    assert rows[0].measured == 2.0 and rows[0].difference == 1.0
    assert rows[1].detail == "no torque"
    assert rows[2].detail == "ZeroDivisionError: division by zero"
    assert rows[3].measured == (1, 2) and rows[3].detail == "detail"
    assert cl.has_errors(rows) and not cl.has_errors(rows[:2] + rows[3:])
    counted = cl.counts(rows)
    assert list(counted) == list(cl.VERDICTS)
    assert counted == {cl.HOLDS: 1, cl.APPROX: 0, cl.FAILS: 1, cl.NOT_CHECKABLE: 1,
                       cl.INPUT: 1, cl.ERROR: 1}


# -- rendering --------------------------------------------------------------------------

def test_json_shape():
    rows = cl.run_ledger([claim(id="a", unit="ms", holds_within=0.5),
                          claim(id="b", check="broken")],
                         checks={"fake": lambda ctx: (0.75, 0.5)[0],
                                 "broken": lambda ctx: 1 / 0})
    out = cl.report_json(rows)
    assert set(out) == {"claims", "counts", "errors"}
    assert out["errors"] == ["b"]
    first = out["claims"][0]
    assert set(first) == {"id", "where", "quote", "manual", "unit", "measured", "difference",
                          "verdict", "tolerance", "why", "detail", "command", "explain"}
    assert first["verdict"] == cl.HOLDS and first["difference"] == -0.25
    assert first["tolerance"] == "±0.5 ms"
    assert out["claims"][1]["verdict"] == cl.ERROR and out["claims"][1]["measured"] is None


def test_tolerance_text():
    assert cl._tolerance_text(claim()) == "exact"
    assert cl._tolerance_text(claim(unit="in", holds_within=0.1, approx_within=0.3,
                                    approx_why="w")) == "±0.1 in; approx. ±0.3 in"
    assert cl._tolerance_text(claim(compare="at-most", relative=True, approx_within=0.005,
                                    approx_why="w")) == "exact; approx. +0.5 %"
    assert cl._tolerance_text(claim(compare="at-least", holds_within=2)) == "-2"
    assert cl._tolerance_text(claim(kind="not-checkable")) == ""


def test_formatting():
    assert cl.format_value(None) == ""
    assert cl.format_value(True) == "yes" and cl.format_value(False, "in") == "no"
    assert cl.format_value(1.23456789, "ms") == "1.23457 ms"
    assert cl.format_value((1, 2.5)) == "1, 2.5"
    assert cl.format_value(7) == "7"
    row = cl.Row(claim(manual=2.0), cl.FAILS, 3.0, 1.0)
    assert cl.format_difference(row) == "+1 (+50 %)"
    assert cl.format_difference(cl.Row(claim(manual=0), cl.FAILS, 1, 1)) == "+1"
    assert cl.format_difference(cl.Row(claim(), cl.HOLDS)) == ""


def test_text_and_markdown_show_every_row():
    rows = cl.run_ledger([claim(id="a", command="mm5 step 0 8", note="n", explain="timing.md"),
                          claim(id="b", kind="not-checkable", reason="why not", check=None)],
                         checks={"fake": lambda ctx: 1.0})
    text = cl.report_text(rows)
    assert "a  [VII-A]  HOLDS" in text and "reproduce: mm5 step 0 8" in text
    assert "b  [VII-A]  NOT CHECKABLE HERE" in text and "why not" in text
    first, second = text.split("\nb  [VII-A]")
    assert "    manual 1   measured 1   difference +0 (+0 %)" in first
    assert "manual" not in second                      # no figures for "not checkable"
    yes = cl.run_ledger([claim(manual=True)], checks={"fake": lambda ctx: True})
    assert "manual yes   measured yes   difference -   tolerance exact" in cl.report_text(yes)
    assert text.rstrip().endswith("2 claims: 1 holds, 0 holds approximately, 0 fails, "
                                  "1 not checkable here, 0 an input of our model, 0 error")
    md = cl.report_markdown(rows)
    assert "| [a](#a) | VII-A | q | 1 | 1 | +0 (+0 %) | holds |" in md
    assert '<a id="b"></a>' in md and "* explained in: [timing.md](timing.md)" in md
    assert "* reproduce: `mm5 step 0 8`" in md and "* n" in md
    assert "* reproduce: `mm5 claims --only b`" in md
    assert md.count("* verdict:") == 2
    assert "reproduce: mm5 claims --only b" in text


def test_markdown_rows_without_a_difference():
    rows = cl.run_ledger([claim(manual=True)], checks={"fake": lambda ctx: True})
    md = cl.report_markdown(rows)
    assert "* manual: yes; measured: yes\n" in md
    assert "* tolerance: exact\n" in md


def test_figures_are_written(tmp_path):
    pytest.importorskip("matplotlib")
    # start-up: the drawing module imports matplotlib only when it draws
    from emu.minimover import claim_plots
    context = cc.Context(map_shoulder=4, map_bend=4)
    written = claim_plots.make_claim_figures(tmp_path, cl.load_claims(), context)
    assert [p.name for p in written] == [claim_plots.RESOLUTION_MAP,
                                         claim_plots.PERIOD_VS_DELAY, claim_plots.TABLE_3]
    for path in written:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_write_markdown_whole(tmp_path):
    rows = cl.run_ledger([claim()], checks={"fake": lambda ctx: 1.0})
    path = tmp_path / "claims.md"
    cl.write_markdown(path, rows)
    assert path.read_text() == cl.report_markdown(rows)


# -- the data file ----------------------------------------------------------------------

GOOD = '''[[claim]]
id = "a"
where = "VII-A"
quote = "q"
kind = "compare"
manual = 1.2
check = "period_at"
args = { delay = 0 }
'''


def load(tmp_path, text):
    path = tmp_path / "c.toml"
    path.write_text(text)
    return cl.load_claims(str(path))


def test_load_good(tmp_path):
    [c] = load(tmp_path, GOOD)
    assert c.id == "a" and c.manual == 1.2 and c.args == {"delay": 0}
    assert c.compare == "equal" and c.holds_within == 0.0 and c.approx_within is None
    [c] = load(tmp_path, GOOD.replace("manual = 1.2", "manual = [1, 2]").replace(
        "args = { delay = 0 }\n", ""))
    assert c.manual == (1, 2) and c.args == {}


@pytest.mark.parametrize("change, message", [
    (lambda t: t.replace('quote = "q"\n', ""), "claim 1: missing quote"),
    (lambda t: t + 'colour = "red"\n', "claim 1 (a): unknown field 'colour'"),
    (lambda t: t.replace('"compare"', '"maybe"'), "kind 'maybe': choose compare, input"),
    (lambda t: t + 'compare = "near"\n', "compare 'near': choose equal, at-most"),
    (lambda t: t.replace('"period_at"', '"no_such"'), "no check named 'no_such'"),
    (lambda t: t.replace("manual = 1.2\n", ""), "the manual's figure (manual) is missing"),
    (lambda t: t + "approx_within = 0.1\n", "approx_within needs approx_why"),
    (lambda t: t + "holds_within = -1\n", "holds_within -1 is not a tolerance"),
    (lambda t: t + "holds_within = true\n", "holds_within True is not a tolerance"),
    (lambda t: t + 'approx_within = "x"\napprox_why = "w"\n', "approx_within 'x' is not"),
    (lambda t: t.replace("args = { delay = 0 }", 'args = "d"'), "args must be a table"),
    (lambda t: t.replace('id = "a"', 'id = "a,b"'), "the id 'a,b' is not a name"),
    (lambda t: t.replace('id = "a"', 'id = ""'), "the id '' is not a name"),
    (lambda t: t.replace('id = "a"', 'id = " a"'), "the id ' a' is not a name"),
    (lambda t: t.replace('id = "a"', "id = 3"), "the id 3 is not a name"),
    (lambda t: t + t, "claim 2: the id 'a' is used twice"),
    (lambda t: t.replace('"compare"', '"not-checkable"'), "needs a reason"),
    (lambda t: "[claim]\nid = 1\n", "no [[claim]] entries"),
    (lambda t: "", "no [[claim]] entries"),
    (lambda t: "claim = [1]\n", "claim 1: not a table"),
    (lambda t: "x = [", "not a claims file (TOML)"),
])
def test_malformed_files(tmp_path, change, message):
    with pytest.raises(UserError) as err:
        load(tmp_path, change(GOOD))
    assert str(tmp_path / "c.toml") in str(err.value)
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_not_checkable_needs_no_check(tmp_path):
    [c] = load(tmp_path, GOOD.replace('"compare"', '"not-checkable"') + 'reason = "r"\n')
    assert c.kind == "not-checkable" and c.reason == "r"


@pytest.mark.parametrize("change, message", [
    (lambda t: t.replace('"compare"', '"maybe"'),
     "claim 1 (a): kind 'maybe': choose compare, input, not-checkable"),
    (lambda t: t.replace('"period_at"', '"no_such"'), "claim 1 (a): no check named 'no_such'"),
    (lambda t: t + "holds_within = -1\n",
     "claim 1 (a): holds_within -1 is not a tolerance (a number >= 0)"),
    (lambda t: t.replace("manual = 1.2\n", ""),
     "claim 1 (a): the manual's figure (manual) is missing"),
])
def test_a_fields_message_names_the_file_the_entry_and_its_id(tmp_path, change, message):
    path = tmp_path / "c.toml"
    path.write_text(change(GOOD))
    with pytest.raises(UserError) as err:
        cl.load_claims(str(path))
    assert str(err.value) == f"{path}: {message}"


class _Resource:
    """importlib.resources' Traversable for package data inside a zip: it
    reads its text, and is no os.PathLike."""

    def __init__(self, text: str) -> None:
        self.text = text

    def read_text(self, encoding: str = "utf-8") -> str:
        return self.text


def test_the_package_file_is_read_where_it_is_no_file_path(monkeypatch):
    monkeypatch.setattr(cl, "default_path", lambda: _Resource(GOOD))
    [claim] = cl.load_claims()
    assert claim.id == "a" and claim.manual == 1.2 and claim.args == {"delay": 0}
    monkeypatch.setattr(cl, "default_path", lambda: _Resource("x = ["))
    with pytest.raises(UserError, match=r"^emu/minimover/claims\.toml: not a claims file"):
        cl.load_claims()


def test_unreadable_files(tmp_path):
    with pytest.raises(UserError, match=r"missing.toml: cannot read the claims file"):
        cl.load_claims(str(tmp_path / "missing.toml"))
    bad = tmp_path / "latin.toml"
    bad.write_bytes(b'x = "\xff"\n')
    with pytest.raises(UserError, match=r"latin.toml: the claims file is not UTF-8"):
        cl.load_claims(str(bad))


def test_select():
    claims = [claim(id=i) for i in ("a", "b", "c")]
    assert cl.select(claims, None) == claims and cl.select(claims, []) == claims
    assert [c.id for c in cl.select(claims, ["c,a"])] == ["a", "c"]       # the file's order
    assert [c.id for c in cl.select(claims, ["b", " c "])] == ["b", "c"]
    assert [c.id for c in cl.select(claims, ["b,,", "b"])] == ["b"]
    with pytest.raises(UserError, match=r"^--only zz: no such claim"):
        cl.select(claims, ["a,zz"])


def test_the_shipped_file():
    claims = cl.load_claims()
    assert len(claims) >= 40
    assert {c.kind for c in claims} == set(cl.KINDS)
    for c in claims:
        assert c.explain == "" or (ROOT / "docs" / c.explain.split("#")[0]).is_file(), c.id


def test_every_quote_is_in_the_manual():
    if not MANUAL.is_file():
        reason = f"the manual is not at {MANUAL}"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(reason + " (CI=true: this is a failure, not a skip)")
        pytest.skip(reason)
    text = " ".join(MANUAL.read_text(encoding="utf-8").split())
    missing = [c.id for c in cl.load_claims() if " ".join(c.quote.split()) not in text]
    assert missing == []


# -- the ledger, run ----------------------------------------------------------------

def test_docs_claims_md_is_the_ledgers_output(ledger):
    committed = (ROOT / "docs" / "claims.md").read_text(encoding="utf-8")
    assert committed == cl.report_markdown(ledger[1]), (
        "docs/claims.md is stale: regenerate it with mm5 claims --markdown > docs/claims.md")


def test_no_error_rows_and_every_verdict_kind(ledger):
    rows = ledger[1]
    assert [r.claim.id for r in rows if r.verdict == cl.ERROR] == []
    assert {r.verdict for r in rows} == set(cl.VERDICTS) - {cl.ERROR}


def test_periods_are_the_static_count(ledger):
    context = ledger[2]
    for d in cc.SWEEP_DELAYS:
        for k in range(1, 7):
            assert context.period_tstates(d, k) == dm.pass_tstates(dm.cont_for_delay(d), k)


def test_timing_rows(rows):
    assert rows["delay-d0"].measured == pytest.approx(2116 * 1000 / CLOCK_HZ)
    assert rows["delay-d0"].verdict == cl.APPROX
    assert rows["delay-k1"].verdict == cl.APPROX
    for k in range(2, 7):                    # 151 T per extra motor: 85 us, past 7.4 us
        row = rows[f"delay-k{k}"]
        assert row.verdict == cl.FAILS
        assert row.measured - rows["delay-k1"].measured == pytest.approx(
            (k - 1) * 151 * 1000 / CLOCK_HZ)
    assert rows["idle-equal-time"].measured == dm.step_extra_tstates() == 151
    assert rows["delay-largest"].measured == pytest.approx(dm.pass_tstates(0, 1) * 1000
                                                           / CLOCK_HZ)
    assert rows["cont-count-down"].measured == 65536


def test_table3_rows(rows):
    for ident, delay in (("table3-none", 20), ("table3-half", 50), ("table3-rated", 100)):
        assert rows[ident].measured == pytest.approx(
            CLOCK_HZ / dm.pass_tstates(dm.cont_for_delay(delay), 1))
    assert [rows[i].verdict for i in ("table3-none", "table3-half", "table3-rated")] == [
        cl.FAILS, cl.APPROX, cl.FAILS]
    assert rows["table3-slip-rated"].measured == 20       # every other step of 40


def test_resolution_map_against_the_geometry(rows):
    step = 2 * math.pi
    elbow = kin.SEGMENT_LENGTH_IN * step / 3465          # L x one elbow step
    assert rows["resolution-elbow"].measured == pytest.approx(elbow, rel=1e-3)
    assert rows["resolution-shoulder"].measured == pytest.approx(
        kin.SEGMENT_LENGTH_IN * step / 5893, rel=1e-3)
    full = 2 * kin.SEGMENT_LENGTH_IN + kin.HAND_LENGTH_IN
    base = rows["resolution-base"].measured
    assert full * step / 5893 * 0.99 < base <= full * step / 5893 + 1e-12
    assert rows["resolution"].measured == base and rows["resolution"].verdict == cl.FAILS
    assert rows["reach"].measured == pytest.approx(full)


def test_workspace_map_points_are_above_the_table():
    grid = cc.workspace_map(4, 4)
    assert grid.points and all(p.z >= 0 for p in grid.points)
    value, motor, _point = grid.worst()
    assert motor == 0 and value == max(max(p.motion) for p in grid.points)
    assert grid.worst(2)[1] == 2


def test_card_and_driver_rows(rows):
    assert rows["ports-e1-e2"].measured == tuple(range(152, 160))
    assert rows["ports-e1-e3"].measured == tuple(range(184, 192))
    assert rows["listing-port"].measured == 0
    assert rows["stack-three-deep"].measured == 3
    assert rows["steps-minus-32768"].measured == (32767, 0)
    assert rows["table13-grip-height"].measured == pytest.approx(0.573, abs=0.001)
    assert rows["table15-empty-hand"].verdict == cl.FAILS      # the hand slips at D = 20


class _FakeCall:
    def __init__(self, intervals):
        self._intervals = intervals

    def intervals(self, motor):
        return self._intervals


class _FakeRunner:
    def __init__(self, intervals):
        self.intervals, self.counts = intervals, []

    def call_driver(self, counts, cont):
        self.counts.append((list(counts), cont))
        return _FakeCall(self.intervals)


def test_period_needs_equal_intervals_and_is_cached():
    context = cc.Context()
    fake = _FakeRunner([4794, 4794, 4794])
    context._runners[("none", False, "")] = fake
    assert context.period_tstates(50, 2) == 4794
    assert context.period_tstates(50, 2) == 4794
    assert fake.counts == [([4, 4, 0, 0, 0, 0], 126)]         # measured once
    assert context.rate(50, 2) == CLOCK_HZ / 4794
    fake.intervals = [4794, 4945]
    with pytest.raises(ValueError, match=r"D 20, 1 motors: unequal intervals"):
        context.period_tstates(20, 1)


def test_text_render_of_the_whole_ledger(ledger):
    text = cl.report_text(ledger[1])
    assert re.search(r"^\d+ claims: ", text.splitlines()[-1])


# -- IX-XI: capacities, Table 16's order, coordinated motion, the parallel port ----------

def test_new_rows(rows):
    assert rows["table14-100-positions"].measured == 100
    assert "S x 101, M, 0: ?BS ERROR IN 540" in rows["table14-100-positions"].detail
    assert rows["table13-50-movements"].measured == 50
    assert "with 51: ?BS ERROR IN 430" in rows["table13-50-movements"].detail
    assert rows["table13-100-lines"].measured == 99
    assert rows["table16-order"].measured is True
    assert rows["coordinated-faster"].measured is True
    assert rows["coordinated-straighter"].measured is True
    assert rows["parallel-motor-numbers"].measured == ("base", "hand")
    assert rows["parallel-motor-numbers"].verdict == cl.INPUT


@pytest.mark.parametrize("limit, claimed, found, runs", [
    (100, 100, 100, 2),         # the claim holds: two runs
    (37, 100, 37, None),        # fewer: bisected down
    (0, 100, 0, None),          # none at all
    (150, 100, 150, None),      # more: bisected up
    (400, 100, 400, None),      # at the search's ceiling
    (1000, 100, 400, None),     # past it: the ceiling
])
def test_capacity_search(limit, claimed, found, runs):
    seen = []

    def clean(n):
        seen.append(n)
        return n <= limit
    value, count = cc.capacity(clean, claimed, 4 * claimed)
    assert value == found
    assert count == len(set(seen))
    if runs is not None:
        assert count == runs and seen == [claimed, claimed + 1]


def test_program_lines(tmp_path):
    program = tmp_path / "p.bas"
    program.write_text("10 REM x\n20 PRINT 1: REM y\n30 ' z\n\n40 REMARK\n50 X=1\n")
    found = cc.program_lines(None, str(program))
    assert found.value == 2 and "5 numbered lines, 3 of them remarks only" in found.detail


def test_trainer_and_cartesian_edges():
    assert cc.trainer_clean(0) and cc.trainer_clean(2)
    assert cc.cartesian_clean(1)
    text = cc.cartesian_text(2)
    assert [line.split()[0] for line in text.splitlines() if int(line.split()[0]) >= 10000] == [
        "10000", "10001", "10002", "10003"] and "10003 DATA -999" in text


def test_path_deviation_of_one_joint_is_the_sagitta():
    start = (0.0, 30.0, -30.0, -90.0, -90.0)
    steps = 400
    deviation, end = cc._path_deviation(start, None, [(1, 1)] * steps)
    a, b = cc._fingertip(start), end
    radius = kin.SEGMENT_LENGTH_IN     # theta3 is absolute: the forearm keeps its angle
    angle = abs(math.radians(kin.steps_to_degrees(1, steps)))
    assert math.dist(a, b) == pytest.approx(2 * radius * math.sin(angle / 2))
    assert deviation == pytest.approx(radius * (1 - math.cos(angle / 2)), rel=1e-3)


class _PatternRunner:
    def __init__(self, patterns, turned=1):
        self.patterns, self.turned = patterns, turned

    def call_driver(self, counts, cont):
        sign = 1 if counts[0] > 0 else -1
        call = type("Call", (), {})()
        call.latch_writes = [(i, 0, p) for i, p in enumerate(self.patterns[::sign])]
        call.steps_made = [self.turned * sign * len(self.patterns)] + [0] * 5
        return call


def test_table16_order_catches_a_wrong_sequence():
    context = cc.Context()
    table = list(cc.PHASE_TABLE)
    good = [table[(i + 1) % 8] for i in range(3)]
    for patterns, turned, expected in ((good, 1, True),                  # up, then back down
                                       (good[:2] + [table[0]], 1, False),  # a skip back
                                       (good + [table[4]], 1, False),      # a step too many
                                       (good, -1, False)):                 # the arm turned back
        context = cc.Context()
        context._runners[("none", False, "table 16")] = _PatternRunner(patterns, turned)
        assert cc.table16_order(context, 3).value is expected


@pytest.mark.slow
@pytest.mark.parametrize("ident", ["steps-32767", "steps-minus-32768"])
def test_step_count_extremes_on_the_emulated_cpu(ident):
    # The ledger counts the +-32767 and -32768 steps with the bytes model
    # (driver_model.table17_run); here Table 17's bytes run on the emulated
    # Model I through the card (about 1 s each on the block engine) and must
    # write as many latches per motor as the model steps, at every T-state the
    # static schedule gives.
    [entry] = [c for c in cl.load_claims() if c.id == ident]
    counts = list(entry.args["counts"])
    model = cc.steps_made_bytes(cc.Context(), counts).value
    runner = cc.Context().runner()
    words = counts + [0] * (6 - len(counts))
    call = runner.call_driver(words, 1)
    assert tuple(call.latch_counts[:len(counts)]) == model
    schedule = dm.latch_schedule(words, 1, phase_bytes=call.phase_before,
                                 code_address=runner.load_address, port=runner.port)
    assert [(t, m, p) for t, m, p in call.latch_writes] == [
        (w.tstate, w.motor, w.value) for w in schedule.events]


def test_trainer_back_to_0(rows):
    row = rows["trainer-back-to-0"]
    assert row.measured == 0 and row.verdict == cl.HOLDS
    assert "0 steps slipped" in row.detail and "(the farthest 37 half-steps" in row.detail
    assert rows["table13-solution-time"].verdict == cl.NOT_CHECKABLE


def test_trainer_back_to_0_needs_a_move_and_a_clean_run():
    with pytest.raises(ValueError, match=r"1 @SETs moved the arm at most 0 steps"):
        cc.trainer_returns(None, "0@0", 1)
    with pytest.raises(ValueError, match=r"table14.bas: \?BS ERROR IN 540"):
        cc.trainer_returns(None, " ".join(["0@0"] * 101), 101)
    assert cc._farthest((3, -7, 0)) == 7


class _Result:
    def __init__(self, output="", error=None, stop="input", message=""):
        self.output, self.error, self.stop, self.message = output, error, stop, message


@pytest.mark.parametrize("result, clean", [
    (_Result("SET THE ARM FOR POSITION  1 \nSET THE ARM FOR POSITION  2 "), True),
    (_Result("SET THE ARM FOR POSITION  1 "), False),                    # one refused
    (_Result("SET THE ARM FOR POSITION  1 \nSET THE ARM FOR POSITION  2 ", error="BS"), False),
    (_Result("SET THE ARM FOR POSITION  1 \nSET THE ARM FOR POSITION  2 ",
             stop="max-statements"), False),                              # never got back
])
def test_trainer_clean_conditions(monkeypatch, result, clean):
    monkeypatch.setattr(cc, "_trainer_run", lambda n: result)
    assert cc.trainer_clean(2) is clean


@pytest.mark.parametrize("result, clean", [
    (_Result(" RUN THE PROGRAM\n", stop="max-statements"), True),
    (_Result("MOVE TO X,Y,Z,P,R,GR,S\n", stop="max-statements"), False),  # no replay
    (_Result(" RUN THE PROGRAM\n", error="BS", stop="error"), False),
])
def test_cartesian_clean_conditions(monkeypatch, result, clean):
    monkeypatch.setattr(cc, "_cartesian_run", lambda n: result)
    assert cc.cartesian_clean(3) is clean


def test_capacity_checks_run_each_count_once(monkeypatch):
    asked = []

    def fake(n):
        asked.append(n)
        return _Result("SET THE ARM FOR POSITION 1 \n" * n, error=None if n <= 100 else "BS",
                       stop="input" if n <= 100 else "error",
                       message="" if n <= 100 else "?BS ERROR IN 540")
    monkeypatch.setattr(cc, "_trainer_run", fake)
    found = cc.trainer_positions(None, 100)
    assert found.value == 100 and asked == [100, 101]
    assert "S x 101, M, 0: ?BS ERROR IN 540 (2 runs)" in found.detail


def test_cartesian_budget_just_reaches_the_replay():
    # the budget for n movements runs out in the replay, a few statements past
    # statement 1000 (52 a movement, 60 more: measured by bisecting the budget)
    for moves in (1, 3):
        budget = cc._T13_STATEMENTS_PER_MOVE * moves + cc._T13_STATEMENTS_MORE
        assert 52 * moves + 60 <= budget <= 55 * moves + 100
        result = cc._cartesian_run(moves)
        assert result.stop == "max-statements" and " RUN THE PROGRAM" in result.output


def test_a_claims_file_is_read_through_the_capped_reader(tmp_path):
    """--claims-file is an input like any other (issue 24, fuzz #3, #7): a device
    that never ends, a folder, a file past the cap and a table nested past the
    cap are each one line naming the file, never a hang or a RecursionError."""
    from emu.common.files import MAX_INPUT_BYTES
    with pytest.raises(UserError, match=r"^/dev/zero: cannot read the claims file: not a regular"):
        cl.load_claims("/dev/zero")
    with pytest.raises(UserError, match=r": cannot read the claims file: is a folder"):
        cl.load_claims(str(tmp_path))
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * (MAX_INPUT_BYTES + 1))
    with pytest.raises(UserError) as info:
        cl.load_claims(str(big))
    assert str(info.value).startswith(f"{big}: cannot read the claims file: larger than")
    deep = tmp_path / "deep.toml"
    deep.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(UserError) as info:
        cl.load_claims(str(deep))
    assert str(info.value).startswith(f"{deep}: ") and "\n" not in str(info.value)
