"""Speed of ARMBASIC's own loops on the emulated Model I (asm/armbasic.asm).

@SET 50 with three keys held for a second (base, shoulder and elbow: about
150 STEP calls of one pass each, the keyboard scanned between them), and
@CLOSE 50 from 1 in open (309 STEP calls).  extra_info as bench_step.py.
"""

from emu.minimover.arm_session import ArmSession
from emu.trs80.clock import CLOCK_HZ


def manual_mode():
    session = ArmSession()
    return session.set(50, keys="1+2+3@0-1000 0@1100")


def close_hand():
    session = ArmSession()
    return session.close(50)


def test_set_three_keys_one_second(benchmark, record_speed):
    result = benchmark.pedantic(manual_mode, rounds=3, iterations=1)
    assert result.ended_by is None and result.slipped == [0] * 6
    record_speed(benchmark, result.tstates)
    benchmark.extra_info["emulated_seconds"] = round(result.tstates / CLOCK_HZ, 4)
    benchmark.extra_info["steps"] = result.latch_counts


def test_close_one_inch(benchmark, record_speed):
    result = benchmark.pedantic(close_hand, rounds=3, iterations=1)
    assert result.steps_commanded[5] == -309
    record_speed(benchmark, result.tstates)
    benchmark.extra_info["emulated_seconds"] = round(result.tstates / CLOCK_HZ, 4)
