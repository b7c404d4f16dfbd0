"""The ledger's text report and JSON rows
(emu/minimover/claims.py) line for line on small inputs: each row's quote
line and a list figure as a JSON list.  (The data file's whole messages and
the package's own file read where it is no file path are in test_claims.py,
beside the file's other tests.)"""

from __future__ import annotations

from emu.minimover import claims as cl


def _claim(**fields) -> cl.Claim:
    base = {"id": "x", "where": "VII-A", "quote": "the words", "kind": "compare",
            "manual": 1.0, "check": "fake"}
    base.update(fields)
    return cl.Claim(**base)


def test_a_text_row_is_its_heading_quote_figures_detail_and_command():
    rows = cl.run_ledger([_claim(unit="ms")],
                         checks={"fake": lambda ctx: cl.Measured(1.0, "how")})
    assert cl.report_text(rows).splitlines() == [
        "x  [VII-A]  HOLDS",
        '    "the words"',
        "    manual 1 ms   measured 1 ms   difference +0 (+0 %)   tolerance exact",
        "    how",
        "    reproduce: mm5 claims --only x",
        "",
        "1 claims: 1 holds, 0 holds approximately, 0 fails, 0 not checkable here, "
        "0 an input of our model, 0 error",
    ]


def test_a_not_checkable_row_has_its_quote_and_reason_and_no_figures():
    rows = cl.run_ledger([_claim(kind="not-checkable", check=None, reason="no arm")])
    assert cl.report_text(rows).splitlines()[:4] == [
        "x  [VII-A]  NOT CHECKABLE HERE", '    "the words"', "    no arm",
        "    reproduce: mm5 claims --only x"]


def test_a_list_figure_is_a_json_list():
    row = cl.run_ledger([_claim(manual=(1, 2))], checks={"fake": lambda ctx: [1, 2]})[0]
    assert row.measured == (1, 2) and row.verdict == cl.HOLDS
    out = row.jsonable()
    assert out["measured"] == [1, 2] and out["manual"] == (1, 2)
    assert cl.Row(_claim(), cl.HOLDS, 1.5).jsonable()["measured"] == 1.5
    assert cl.Row(_claim(), cl.ERROR).jsonable()["measured"] is None
