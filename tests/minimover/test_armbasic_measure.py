"""The measured ARMBASIC timings reported in docs/armbasic.md."""

import pytest

from emu.minimover import armbasic_measure as m
from emu.minimover import driver_model as dm


def test_set_period_is_the_driver_pass_plus_a_fixed_overhead():
    a, b = m.set_step_period(0, "1", 60), m.set_step_period(100, "1", 60)
    # the delay loop is the only thing D changes: 26 T per CONT (Table 17's ST11)
    assert b["period_tstates"] - a["period_tstates"] == 26 * (b["cont"] - a["cont"])
    overhead = a["period_tstates"] - dm.pass_tstates(a["cont"], 1)
    assert overhead == 5940            # docs/armbasic.md: SET's scan + DOSTEP + STEP's prepare
    # a key that drives two motors (4: pitch) adds the driver's 151 T per extra motor
    two = m.set_step_period(0, "4", 60)
    assert set(two["motors"]) == {3, 4}
    assert two["period_tstates"] - a["period_tstates"] == dm.step_extra_tstates()


def test_close_period():
    r = m.close_step_period(50)
    assert r["steps"] == 309
    assert r["period_tstates"] - dm.pass_tstates(r["cont"], 1) == 3228   # docs/armbasic.md
    assert r["inches_per_second"] == pytest.approx(0.716, abs=0.001)


def test_heartbeat_lengthens_one_period_per_tick_and_never_adds_a_slip():
    r = m.heartbeat_effect(307, delay=50, steps=120, load="half")
    assert r["extra_tstates"] == r["ticks"] * r["handler_tstates"] and r["ticks"] == 13
    assert r["periods_lengthened"] == r["ticks"]
    assert r["longest_period_tstates"] == r["period_tstates"] + r["handler_tstates"]
    assert r["shortest_period_tstates"] == r["period_tstates"]
    # D = 50 runs a lone motor 0.02 % over the half-load rate: every other step
    # slips; a lengthened period saves the step after it.
    assert (r["slipped_off"], r["slipped_on"]) == (60, 55)
    ok = m.heartbeat_effect(307, delay=51, steps=60, load="half")
    assert ok["slipped_off"] == ok["slipped_on"] == 0


def test_table3_verdict_under_both_rules():
    rows = {row["delay"]: row for row in m.table3_verdict()}
    for row in rows.values():
        for rule in row["rules"].values():
            assert not rule["keeps_to_table3"]        # a lone motor goes too fast
    assert rows[20]["rules"]["derived"]["cont"] == rows[20]["rules"]["2D+24"]["cont"] == 64
    assert [rows[d]["rules"]["derived"]["lowest_no_slip_delay"] for d in (20, 50, 100)] == \
        [24, 51, 106]
    assert [rows[d]["rules"]["2D+24"]["lowest_no_slip_delay"] for d in (20, 50, 100)] == \
        [24, 52, 108]
    rates = m.table2_rates()
    assert max(none for _, none in rates.values()) < 525    # Table 2 is slower than Table 3
