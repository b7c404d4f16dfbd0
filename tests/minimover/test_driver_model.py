"""Tests of emu/minimover/driver_model.py: the Section XI-B DDA, the Table 17 bytes
model, and the static timing model against the Zilog counts, the
SingleStepTests cycle data and (once they exist) emu/z80/isa.py and the
assembled asm/driver.asm."""

from __future__ import annotations

import gzip
import json
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emu.common.errors import UserError
from emu.minimover import driver_model as dm
from emu.minimover import step_analysis as sa

small = st.integers(-300, 300)
full = st.integers(-32767, 32767)
small_vectors = st.lists(small, min_size=6, max_size=6)
full_vectors = st.lists(full, min_size=6, max_size=6)


# ---------------------------------------------------------------- reference

def _step_passes(passes, motor):
    return [k for k, p in enumerate(passes) if p[motor]]


@settings(max_examples=200, deadline=None)
@given(small_vectors)
def test_reference_each_motor_makes_its_steps_in_its_direction(steps):
    passes = dm.dda_reference(steps)
    largest = max(abs(n) for n in steps)
    assert len(passes) == largest, "one pass per step of the dominant motor"
    for motor, n in enumerate(steps):
        directions = {p[motor] for p in passes} - {0}
        assert len(_step_passes(passes, motor)) == abs(n), f"motor {motor}"
        assert directions <= {(n > 0) - (n < 0)}, f"motor {motor} direction"


@settings(max_examples=200, deadline=None)
@given(small_vectors)
def test_reference_dominant_motor_steps_every_pass(steps):
    passes = dm.dda_reference(steps)
    largest = max(abs(n) for n in steps)
    dominant = [m for m, n in enumerate(steps) if abs(n) == largest]
    for motor in dominant:
        assert all(p[motor] for p in passes), f"dominant motor {motor} skipped a pass"


@settings(max_examples=200, deadline=None)
@given(small_vectors)
def test_reference_steps_are_evenly_spread(steps):
    # After k of M passes a motor of n steps has made k|n|/M steps, rounded:
    # within 1/2 + 1/(2M) of the straight line (counters start at M/2).
    # Exactly, in integers (both sides times 2M):
    # |2M made - 2k|n|| <= M + 1.
    passes = dm.dda_reference(steps)
    largest = len(passes)
    for motor, n in enumerate(steps):
        made = 0
        for k, p in enumerate(passes, start=1):
            made += abs(p[motor])
            assert abs(2 * largest * made - 2 * k * abs(n)) <= largest + 1, (
                f"motor {motor}: {made} steps after {k} passes, ideal "
                f"{k * abs(n) / largest:.3f}")


def test_figure29_shoulder_steps_fall_evenly_through_the_base_steps():
    # VII-A, Figure 29: base 21 steps, shoulder 3.  M = 21, counters 10:
    # the shoulder counter goes 7, 4, 1, -2 -> steps on pass 4 (1-based),
    # then every 21/3 = 7 passes; 3 passes before the first, 3 after the last.
    passes = dm.dda_reference([21, 3, 0, 0, 0, 0])
    assert _step_passes(passes, 0) == list(range(21))
    shoulder = [k + 1 for k in _step_passes(passes, 1)]
    assert shoulder == [4, 11, 18]
    gaps = [b - a for a, b in zip(shoulder, shoulder[1:])]
    assert gaps == [21 // 3] * 2
    assert shoulder[0] - 1 == 21 - shoulder[-1], "not centred in the move"


def test_reference_rejects_bad_vectors():
    with pytest.raises(UserError, match="steps"):
        dm.dda_reference([1, 2, 3])
    with pytest.raises(UserError, match=r"steps\[2\]"):
        dm.dda_reference([0, 0, 32768, 0, 0, 0])
    with pytest.raises(UserError, match=r"steps\[0\]"):
        dm.dda_reference([1.5, 0, 0, 0, 0, 0])


# ------------------------------------------------------- Table 17 bytes model

@settings(max_examples=300, deadline=None)
@given(small_vectors)
def test_bytes_model_equals_reference_small(steps):
    assert dm.table17_run(steps).passes == dm.dda_reference(steps)


@settings(max_examples=12, deadline=None)
@given(full_vectors)
def test_bytes_model_equals_reference_full_range(steps):
    assert dm.table17_run(steps).passes == dm.dda_reference(steps)


@pytest.mark.parametrize("steps", [
    [32767, -32767, 1, -1, 0, 16384],
    [-32767, 0, 0, 0, 0, 0],
    [32767, 32767, 32767, 32767, 32767, 32767],
    [-32767, -32766, 3, 32765, -2, 1],
])
def test_bytes_model_equals_reference_at_the_extremes(steps):
    run = dm.table17_run(steps)
    assert run.passes == dm.dda_reference(steps)
    assert run.max_word == max(abs(n) for n in steps)
    assert run.del_words == [abs(n) for n in steps], "DEL is left holding |n|"


def _dda_with_start(magnitudes, signs, start):
    # The XI-B loop with a chosen starting counter (used to describe -32768).
    largest = max(magnitudes)
    counters = [start] * 6
    passes = []
    for _ in range(largest):
        this_pass = [0] * 6
        for m in range(6):
            counters[m] -= magnitudes[m]
            if counters[m] < 0:
                this_pass[m] = signs[m]
                counters[m] += largest
        passes.append(tuple(this_pass))
    return passes


@pytest.mark.parametrize("others", [[0, 0, 0, 0, 0], [1, -2, 32767, -3, 12345]])
def test_bytes_model_at_minus_32768_loses_one_step_per_moving_motor(others):
    # |-32768| = 8000H; SRA H makes SUM start at C000H (49152) instead of
    # 4000H: one extra M in every counter, so every moving motor makes one
    # step fewer than asked and the first pass steps nothing.
    steps = [-32768] + others
    run = dm.table17_run(steps)
    assert run.max_word == 0x8000
    assert len(run.passes) == 32768
    assert run.passes[0] == (0,) * 6
    made = dm.steps_per_motor(run.passes)
    for motor, n in enumerate(steps):
        expected = 0 if n == 0 else n - (1 if n > 0 else -1)
        assert made[motor] == expected, f"motor {motor}: {made[motor]} for {n}"
    signs = [(n > 0) - (n < 0) for n in steps]
    assert run.passes == _dda_with_start([abs(n) for n in steps], signs,
                                         32768 // 2 + 32768)
    reference = dm.dda_reference(steps)
    assert dm.steps_per_motor(reference) == steps, "the ideal makes them all"


def test_bytes_model_sign_and_direction_bytes():
    run = dm.table17_run([5, -5, 0, -1, 1, -32767])
    assert run.dirc == [0x01, 0xFF, 0x01, 0xFF, 0x01, 0xFF]  # 0 counts as +1
    assert run.negative == [False, True, False, True, False, True]
    # new MAX only when strictly greater (SBC borrows): 5, then 32767
    assert run.new_max == [True, False, False, False, False, True]


def test_phase_sequence_by_hand():
    # Table 16 forwards from index 0: 5, 4, 6; backwards from 0: 9, 8.
    sent = dm.phase_sequences([3, -2, 0, 8, -8, 1], phase_bytes=[0, 0, 0, 0, 0, 7])
    assert sent[0] == [0x05, 0x04, 0x06]
    assert sent[1] == [0x09, 0x08]
    assert sent[2] == []
    assert sent[3] == [0x05, 0x04, 0x06, 0x02, 0x0A, 0x08, 0x09, 0x01]
    assert sent[4] == [0x09, 0x08, 0x0A, 0x02, 0x06, 0x04, 0x05, 0x01]
    assert sent[5] == [0x01], "index 7 + 1 wraps to index 0"


@settings(max_examples=150, deadline=None)
@given(small_vectors, st.lists(st.integers(0, 255), min_size=6, max_size=6))
def test_bytes_model_latch_values_follow_table16(steps, phases):
    run = dm.table17_run(steps, phase_bytes=phases)
    sent = dm.phase_sequences(steps, phase_bytes=phases)
    for motor in range(6):
        got = [value for _, m, _, value in run.latch_writes if m == motor]
        assert got == sent[motor], f"motor {motor}"
        if steps[motor]:
            assert run.phase[motor] == (phases[motor] + steps[motor]) % 8
        else:
            assert run.phase[motor] == phases[motor], "untouched PHASE byte"


def test_first_step_from_uninitialised_phase_bytes():
    # DEFS leaves PHASE as whatever memory held; AND 7 keeps the index in
    # range whatever the byte was (A3H -> index 3 + 1 = 4 -> pattern 02H).
    run = dm.table17_run([1, -1, 0, 0, 0, 0], phase_bytes=[0xA3, 0xA3, 0, 0, 0, 0])
    assert run.latch_writes[0][1:] == (0, 4, 0x02)
    assert run.latch_writes[1][1:] == (1, 2, 0x04)


def test_page_crossing_is_detected_from_tabp_low_byte():
    # TABP low byte FCH: indices 4..7 carry into H (JR NC,ST7 not taken).
    run = dm.table17_run([8, 0, 0, 0, 0, 0], tabp_address=0x7EFC)
    crossed = [k for k, _ in run.page_crossings]
    indices = [index for _, _, index, _ in run.latch_writes]
    assert [indices[k] for k in crossed] == [i for i in indices if i >= 4]
    assert dm.table17_run([8, 0, 0, 0, 0, 0], tabp_address=0x7FB4).page_crossings == []


# ----------------------------------------------------- timing by hand (Zilog)
# Zilog Z80 CPU User Manual counts: LD r,(IX+d) 19, LD (IX+d),r 19,
# ADD A,(IX+d) 19, LD dd,(nn) (ED) 20, LD (nn),dd (ED) 20, LD HL,(nn) 16,
# LD (nn),HL 16, LD IX,nn 14, SBC HL,DE 15, ADD HL,DE 11, PUSH 11, POP 10,
# INC/DEC IX 10, INC/DEC ss 6, LD r,n 7, AND n 7, LD r,(HL) 7, LD rr,nn 10,
# OUT (C),r 12, SRA/RR r 8, JR 12, JR cc 12/7, DJNZ 13/8, RET cc 11/5,
# one-byte register ops 4.

def test_stepping_path_by_hand():
    #        JR NC  LD DE  ADD HL  LD A  ADD A  AND  LD (IX) PUSH LD HL ADD A,L LD L,A
    update = 7 + 20 + 11 + 19 + 19 + 7 + 19 + 11 + 10 + 4 + 4
    #          LD D,(HL) POP  LD A,n SUB B LD C,A OUT  JR
    output = 7 + 10 + 7 + 4 + 4 + 12 + 12
    assert dm.stepping_path_tstates(False) == update + 12 + output == 199
    assert dm.stepping_path_tstates(True) == update + 7 + 4 + output == 198


def test_idle_path_is_not_equal_time():
    # JR NC taken 12, PUSH BC 11, LD B,1 7, DJNZ (B=1, falls through) 8, POP BC 10
    assert dm.idle_path_tstates() == 12 + 11 + 7 + 8 + 10 == 48
    assert dm.step_extra_tstates() == 199 - 48 == 151


def test_pass_period_by_hand():
    header = 4 + 4 + 5 + 11 + 7 + 14                   # ST5 .. LD IX,ARRAY
    head = 19 * 4 + 4 + 15                             # ST6 .. SBC HL,DE
    tail = 19 + 19 + 10 + 10                           # ST10 .. INC IX
    idle_slots = 6 * (head + 48 + tail) + 5 * 13 + 8   # DJNZ ST6 5x taken
    delay_fixed = 20 - 5                               # LD BC,(CONT); last JR NZ 7
    pass_tail = 10 + 6 + 12                            # POP BC, DEC BC, JR ST5
    fixed = header + idle_slots + delay_fixed + pass_tail
    assert fixed == 1367
    assert dm.pass_fixed_tstates() == fixed
    assert dm.delay_iteration_tstates() == 6 + 4 + 4 + 12 == 26
    for cont in (1, 2, 23, 1000, 65535):
        for stepping in range(7):
            assert dm.pass_tstates(cont, stepping) == 1367 + 151 * stepping + 26 * cont
    assert dm.pass_tstates(100, 3, page_crossings=2) == 1367 + 453 + 2600 - 2


def test_cont_zero_runs_65536_delay_iterations():
    assert dm.delay_loop_iterations(0) == 65536
    assert dm.delay_loop_tstates(0) == 20 + 26 * 65536 - 5
    assert dm.delay_loop_tstates(1) == 20 + 6 + 4 + 4 + 7
    assert dm.pass_tstates(0, 1) == 1367 + 151 + 26 * 65536
    with pytest.raises(UserError, match="CONT"):
        dm.delay_loop_tstates(65536)
    with pytest.raises(UserError, match="CONT"):
        dm.delay_loop_tstates(-1)


def test_prepare_by_hand():
    entry = 7 + 10 + 16 + 14
    load = 11 + 19 + 19 + 4 + 4 + 7
    store = 19 + 19 + 19 + 16 + 4 + 15
    nxt = 10 + 10 + 10
    halve = 7 + 16 + 8 + 8
    sums = 6 * (10 + 10 + 19 + 19) + 5 * 13 + 8
    plain = load + 12 + store + 12 + nxt            # n >= 0, MAX unchanged
    zeros = entry + 6 * plain + 5 * 13 + 8 + halve + sums + 20
    assert zeros == 1860
    assert dm.prepare_tstates(dm.table17_run([0] * 6)) == zeros
    # a negative count: JR NC 7 + LD A,D/CPL/LD D,A/LD A,E/CPL/LD E,A 6x4
    # + INC DE 6 + LD A,-1 7 = 44 instead of 12; a new MAX: 7 + 20 = 27, not 12.
    assert dm.prepare_tstates(dm.table17_run([-1, 0, 0, 0, 0, 0])) == zeros + 32 + 15


def test_latch_schedule_one_step_by_hand():
    sched = dm.latch_schedule([1, 0, 0, 0, 0, 0], cont=1, code_address=0x7000)
    prep = 1860 + 15
    out_at = (19 * 4 + 4 + 15) + 7 + (20 + 11 + 19 + 19 + 7 + 19 + 11 + 10 + 4 + 4) \
        + 12 + (7 + 10 + 7 + 4 + 4) + 10
    assert out_at == 280
    assert [(e.tstate, e.motor, e.port, e.value) for e in sched.events] == \
        [(prep + 45 + 280, 0, 0xC8, 0x05)]
    # one pass of 1367 + 151 + 26, then LD A,B / OR C / RET Z taken (4+4+11)
    assert sched.total_tstates == prep + 1544 + 19


def test_latch_schedule_periods_and_ports():
    sched = dm.latch_schedule([-4, 0, 0, 0, 0, 2], cont=10, port=0x98)
    base = [e for e in sched.events if e.motor == 0]
    hand = [e for e in sched.events if e.motor == 5]
    assert {e.port for e in base} == {0x98} and {e.port for e in hand} == {0x9D}
    # passes 2 and 4 (1-based) step both motors: M = 4, hand counter 2-2=0,
    # -2 -> steps on passes 2 and 4.
    assert [e.pass_index for e in hand] == [1, 3]
    gaps = [b.tstate - a.tstate for a, b in zip(base, base[1:])]
    # From one base write to the next is one whole pass, shifted: it holds
    # the hand's extra 151 T only when the hand stepped in the pass of the
    # first write (the hand comes after the base in each pass): passes 2, 4.
    one_motor = 1367 + 151 + 26 * 10
    assert gaps == [one_motor, one_motor + 151, one_motor]
    assert [e.value for e in base] == [0x09, 0x08, 0x0A, 0x02]


def test_latch_schedule_page_crossing_saves_one_tstate():
    plain = dm.latch_schedule([8, 0, 0, 0, 0, 0], cont=5, code_address=0x7000)
    crossing = dm.latch_schedule([8, 0, 0, 0, 0, 0], cont=5, code_address=0x7048)
    # TABP at 70FCH: the look-ups of indices 4..7 (passes 4..7) carry.
    diffs = [c.tstate - p.tstate for p, c in zip(plain.events, crossing.events)]
    assert diffs == [0, 0, 0, -1, -2, -3, -4, -4]
    assert crossing.total_tstates == plain.total_tstates - 4


def test_latch_schedule_rejects_bad_arguments():
    with pytest.raises(UserError, match="code_address"):
        dm.latch_schedule([1] * 6, 1, code_address=0xFFF0)
    with pytest.raises(UserError, match="CONT"):
        dm.latch_schedule([1] * 6, 70000)


# ----------------------------------------------------------- D -> CONT rule

def test_cont_rule_residual_is_at_most_half_a_delay_iteration():
    for delay in list(range(0, 400)) + [1000, 10000, dm.max_delay()]:
        cont = dm.cont_for_delay(delay)
        period = dm.pass_tstates(cont, 1)
        target = dm.manual_delay_ms(delay) / 1000 * dm.CLOCK_HZ
        assert abs(period - target) <= 13, f"D={delay}: CONT {cont}, {period} T vs {target:.1f}"


def test_cont_rule_values_by_hand():
    # T(D) = (1.2 + 0.03 D) ms * 1774083.3 Hz; CONT = round((T(D) - 1518)/26)
    clock = 10_644_500 / 6
    for delay in (0, 20, 50, 100):
        expected = round(((1.2 + 0.03 * delay) / 1000 * clock - 1518) / 26)
        assert dm.cont_for_delay(delay) == expected
    assert [dm.cont_for_delay(d) for d in (0, 20, 50, 100)] == [23, 64, 126, 228]


def test_cont_rule_range_errors():
    with pytest.raises(UserError, match="D"):
        dm.cont_for_delay(dm.max_delay() + 1)
    with pytest.raises(UserError, match="D"):
        dm.cont_for_delay(-20)
    assert dm.cont_for_delay(dm.max_delay()) <= 65535


def test_table3_half_load_rate_matches_delay_50():
    # Table 3: half load 370 half-steps/s at ARMBASIC delay 50.
    rate = 1000 / dm.step_period_ms(dm.cont_for_delay(50))
    assert math.isclose(rate, 370, rel_tol=0.005), rate


def test_clock_is_the_model_one():
    assert dm.CLOCK_HZ == 10_644_500 / 6


# ------------------------------------------------ against the conformance data

def _opcode_file(obj: str) -> str:
    data = bytes.fromhex(obj)
    if data[0] in (0xDD, 0xFD, 0xED, 0xCB):
        return f"{data[0]:02x}_{data[1]:02x}.json.gz"
    return f"{data[0]:02x}.json.gz"


def _branch_taken(obj: str, state: dict) -> bool:
    op = bytes.fromhex(obj)[0]
    flags = state["f"]
    if op == 0x10:                       # DJNZ: taken unless B becomes 0
        return (state["b"] - 1) & 0xFF != 0
    if op == 0x30:                       # JR NC
        return not flags & 0x01
    if op == 0x20:                       # JR NZ
        return not flags & 0x40
    if op == 0xC8:                       # RET Z
        return bool(flags & 0x40)
    raise AssertionError(f"unknown conditional {obj}")


def test_listing_tstates_agree_with_singlestep_cycles(conformance):
    folder = conformance / "singlestep"
    for instr in dm.LISTING:
        tests = json.loads(gzip.open(folder / _opcode_file(instr.obj)).read())
        for case in tests:
            cycles = len(case["cycles"])
            if instr.taken is None:
                expected = instr.tstates
            else:
                expected = instr.taken if _branch_taken(instr.obj, case["initial"]) \
                    else instr.tstates
            assert cycles == expected, (
                f"line {instr.line} {instr.text}: model {expected} T, "
                f"SingleStepTests {case['name']} {cycles} T")


def test_out_c_strobe_offset_agrees_with_singlestep(conformance):
    tests = json.loads(gzip.open(conformance / "singlestep" / "ed_51.json.gz").read())
    for case in tests:
        io = [k for k, (_, _, pins) in enumerate(case["cycles"]) if "i" in pins]
        assert io == [dm.OUT_C_STROBE_OFFSET], f"{case['name']}: I/O at {io}"


# --------------------------------------------------- listing self-consistency

def test_listing_addresses_are_contiguous_and_labels_match():
    addr = 0
    for instr in dm.LISTING:
        assert instr.addr == addr, f"line {instr.line}: {instr.addr:04X} != {addr:04X}"
        addr += instr.length
    assert addr == dm.TABP_OFFSET
    assert dm.TABP_OFFSET + len(dm.PHASE_TABLE) == dm.CODE_LENGTH == 0xBC
    for name, where in dm.LABELS.items():
        if name not in ("STEP", "TABP"):
            assert dm.instruction_at(where).text.startswith(name + ":"), name


def test_relative_branches_land_on_their_labels():
    for instr in dm.LISTING:
        data = bytes.fromhex(instr.obj)
        if data[0] in (0x10, 0x18, 0x20, 0x28, 0x30, 0x38):
            offset = data[1] - 256 if data[1] > 127 else data[1]
            target = instr.addr + 2 + offset
            label = instr.text.split(",")[-1].split()[-1]
            assert target == dm.LABELS[label], f"line {instr.line} {instr.text}"


# ------------------------------------- against emu/z80/isa.py and driver.asm

@pytest.fixture(scope="module")
def assembled_driver():
    import asm
    from emu.z80 import isa
    from tools import assemble
    source = asm.source_path()
    org = 0x7000
    program = assemble.assemble_file(source, defines={"PORT": 0x98}, org=org)
    memory = bytearray(0x10000)
    image = program.flat_image()
    memory[org:org + len(image)] = image
    return isa, program, memory, org


def test_block_sums_agree_with_singlestep_over_the_assembled_driver(assembled_driver, conformance):
    """Each straight block's T-states against an independent count: the
    SingleStepTests cycle lists of the instructions the *assembled* bytes
    decode to (a conditional inside a block counts its not-taken path, the
    shortest of its tests).  The static model sums the instruction table;
    this sums the third-party data."""
    isa, program, memory, org = assembled_driver
    symbols = {k.upper(): v for k, v in program.symbols.items()}
    for name, where in dm.LABELS.items():
        assert symbols[name] == org + where, f"label {name}"
    lengths: dict[str, int] = {}
    for block in dm.BLOCKS.values():
        addr, total = org + block.start, 0
        while addr < org + block.end:
            decoded = isa.decode(memory, addr)
            name = _opcode_file(bytes(memory[addr:addr + decoded.length]).hex())
            if name not in lengths:
                tests = json.loads(gzip.open(conformance / "singlestep" / name).read())
                lengths[name] = min(len(case["cycles"]) for case in tests)
            total += lengths[name]
            addr += decoded.length
        assert addr == org + block.end, f"block {block.name} ends mid-instruction"
        assert total == block.tstates, f"block {block.name} (lines {block.lines})"


def test_assembled_bytes_match_listing_opcodes(assembled_driver):
    _, program, memory, org = assembled_driver
    for instr in dm.LISTING:
        got = bytes(memory[org + instr.addr: org + instr.addr + instr.length])
        want = bytes.fromhex(instr.obj)
        relocated = instr.text.endswith(("(MAX),HL", "(MAX)", "(MAX),DE", "ARRAY",
                                         "(CONT)", "TABP"))
        if relocated:   # the 16-bit operand moves with the origins
            assert got[:-2] == want[:-2], f"line {instr.line} {instr.text}"
        elif "PORT" in instr.text:   # assembled with PORT = 98H: 98H + 6
            assert got == bytes([0x3E, 0x9E]), f"line {instr.line}"
        else:
            assert got == want, f"line {instr.line} {instr.text}: {got.hex()}"


def test_isa_decode_of_the_listing_object_bytes():
    # The object-code column of Table 17 (relocatable operands as printed,
    # origins 0000' / 0000"), decoded by the shared instruction table, gives
    # the instruction the listing's text names and ends where the next
    # listed instruction begins.  (Its T-states are checked against
    # SingleStepTests above, not against the table they come from.)
    from emu.z80 import isa
    memory = bytearray(0x10000)
    for instr in dm.LISTING:
        memory[instr.addr:instr.addr + instr.length] = bytes.fromhex(instr.obj)
    memory[dm.TABP_OFFSET:dm.CODE_LENGTH] = bytes(dm.PHASE_TABLE)
    for instr in dm.LISTING:
        decoded = isa.decode(memory, instr.addr)
        assert decoded.length == instr.length, f"line {instr.line} {instr.text}"
        mnemonic = instr.text.split(":")[-1].split()[0]
        assert decoded.text.split()[0] == mnemonic, f"line {instr.line}: {decoded.text}"


# ------------------------------------------------- helpers for mm5 timing

@pytest.mark.parametrize("motors", range(1, 7))
def test_schedule_intervals_equal_the_period_formula(motors):
    # The schedule walks the blocks pass by pass; the formula adds them up
    # once: with s equal counts every pass has s steppers.
    cont = 37
    sched = dm.latch_schedule(dm.equal_steps_vector(motors, 9), cont)
    for motor in range(motors):
        intervals = dm.step_intervals(dm.motor_tstates(sched.events, motor))
        assert intervals == [1367 + 151 * motors + 26 * cont] * 8, f"motor {motor}"
    for motor in range(motors, 6):
        assert dm.step_intervals(dm.motor_tstates(sched.events, motor)) == []


def test_rule_reproduces_the_manual_line():
    # Fitting the one-motor periods of the D -> CONT rule over D = 0..300
    # must give back VII-A's 1.2 ms + 0.03 ms per unit of D.
    rows = dm.timing_table(range(0, 301), motor_counts=[1])
    intercept, slope = dm.linear_fit([r.delay for r in rows], [r.ms for r in rows])
    assert abs(intercept - 1.2) < 0.005, intercept
    assert abs(slope - 0.03) < 0.00005, slope
    six = dm.timing_table(range(0, 301), motor_counts=[6])
    intercept6, slope6 = dm.linear_fit([r.delay for r in six], [r.ms for r in six])
    assert abs(intercept6 - intercept - 5 * 151 / dm.CLOCK_HZ * 1000) < 1e-9
    assert abs(slope6 - slope) < 1e-12


def test_linear_fit_rejects_degenerate_input():
    with pytest.raises(ValueError):
        dm.linear_fit([1], [2])
    with pytest.raises(ValueError):
        dm.linear_fit([1, 1], [2, 3])
    assert dm.linear_fit([0, 1, 2], [1, 3, 5]) == (1.0, 2.0)


def test_figures_are_written_whole(tmp_path):
    pytest.importorskip("matplotlib")
    sched = dm.latch_schedule([21, 3, 0, 0, 0, 0], dm.cont_for_delay(50))
    target = tmp_path / "fig29.png"
    sa.plot_schedule_timing(sched, target, "Figure 29")
    sa.plot_period_vs_delay(tmp_path / "period.png", delays=range(0, 21))
    for name in ("fig29.png", "period.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig29.png", "period.png"], \
        "a temporary file was left behind"


# ------------------------ the static model against the CPU running the bytes

def _run_driver_on_cpu(steps_calls, cont, org, port=0x98, phase_bytes=None):
    """Assemble asm/driver.asm, CALL STEP once per step vector on a FlatBus,
    and return per call the (port, value, T from STEP's first T-state) of
    every OUT and the T-states to the return."""
    import asm
    from emu.z80 import bus as bus_module
    from emu.z80 import cpu as cpu_module
    from tools import assemble
    program = assemble.assemble_file(asm.source_path(), defines={"PORT": port}, org=org)
    symbols = {k.upper(): v for k, v in program.symbols.items()}
    bus = bus_module.FlatBus()
    bus.load(org, program.flat_image())
    for motor, value in enumerate(phase_bytes or ()):
        # PHASE EQU $-ARRAY+1 (l.33): byte i at ARRAY + PHASE + 2i
        bus.memory[symbols["ARRAY"] + symbols["PHASE"] + 2 * motor] = value
    caller = 0x6000
    bus.load(caller, bytes([0xCD, symbols["STEP"] & 0xFF, symbols["STEP"] >> 8, 0x76]))
    cpu = cpu_module.Z80(bus)
    results = []
    for steps in steps_calls:
        for motor, n in enumerate(steps):
            address = symbols["ARRAY"] + 2 * motor
            bus.memory[address] = n & 0xFF
            bus.memory[address + 1] = (n >> 8) & 0xFF
        bus.memory[symbols["CONT"]] = cont & 0xFF
        bus.memory[symbols["CONT"] + 1] = cont >> 8
        bus.io_writes.clear()
        cpu.set_state({"pc": caller, "sp": 0x5F00, "halted": False})
        cpu.step()                                   # CALL STEP (17 T)
        start = cpu.tstates
        budget = 0
        while cpu.get_state()["pc"] != caller + 3:
            cpu.step()
            budget += 1
            assert budget < 5_000_000, "driver did not return"
        results.append(([(p & 0xFF, v, t - start) for p, v, t in bus.io_writes],
                         cpu.tstates - start))
    return results


@pytest.mark.parametrize("org", [0x7000, 0x7048])   # 7048H: TABP at 70FCH crosses
def test_static_schedule_matches_the_cpu(org):
    calls = [[21, 3, 0, 0, 0, 0], [-7, 5, -5, 0, 2, -1], [3, 3, 3, 3, 3, 3]]
    cont = 4
    measured = _run_driver_on_cpu(calls, cont, org)
    phase = [0] * 6
    for steps, (writes, total) in zip(calls, measured):
        sched = dm.latch_schedule(steps, cont, phase_bytes=phase,
                                  code_address=org, port=0x98)
        assert writes == [(e.port, e.value, e.tstate) for e in sched.events], steps
        assert total == sched.total_tstates, steps
        phase = sched.run.phase          # PHASE carries over to the next call


@pytest.mark.slow
def test_minus_32768_on_the_cpu_loses_one_step():
    # The SRA H case of docs/driver.md section 8 item 4, on the real bytes:
    # 32768 passes, 32767 base steps, and the 1-step shoulder makes none.
    steps = [-32768, 1, 0, 0, 0, 0]
    (writes, total), = _run_driver_on_cpu([steps], 1, 0x7000)
    sched = dm.latch_schedule(steps, 1, code_address=0x7000, port=0x98)
    assert len([w for w in writes if w[0] == 0x98]) == 32767
    assert [w for w in writes if w[0] == 0x99] == []
    assert writes == [(e.port, e.value, e.tstate) for e in sched.events]
    assert total == sched.total_tstates


@settings(max_examples=15, deadline=None)
@given(st.lists(st.integers(-40, 40), min_size=6, max_size=6),
       st.integers(1, 30), st.sampled_from([0x7000, 0x7045, 0x7048, 0x7100]),
       st.lists(st.integers(0, 255), min_size=6, max_size=6))
def test_static_schedule_matches_the_cpu_random(steps, cont, org, phases):
    # Start from arbitrary PHASE bytes (DEFS leaves them undefined).
    (measured,) = _run_driver_on_cpu([steps], cont, org, phase_bytes=phases)
    sched = dm.latch_schedule(steps, cont, phase_bytes=phases, code_address=org,
                              port=0x98)
    writes, total = measured
    assert writes == [(e.port, e.value, e.tstate) for e in sched.events]
    assert total == sched.total_tstates


def test_reference_accepts_numpy_integers():
    import numpy as np
    steps = np.array([5, -3, 0, 0, 0, 1], dtype=np.int16)
    assert dm.dda_reference(steps) == dm.dda_reference([5, -3, 0, 0, 0, 1])


@pytest.mark.parametrize("bad, message", [
    (70000, "CONT: 70000 is outside the driver's 0..65535"),
    (-1, "CONT: -1 is outside the driver's 0..65535"),
    (True, "CONT: not an integer: True"),
    (1.5, "CONT: not an integer: 1.5"),
])
def test_one_cont_check_for_the_model_and_the_runner(bad, message):
    from emu.common.errors import UserError
    from emu.minimover import armbasic, driver_model

    assert armbasic.check_cont is driver_model.check_cont
    with pytest.raises(UserError, match=message.replace(".", r"\.")):
        driver_model.check_cont(bad)
    assert driver_model.check_cont(0) == 0 and driver_model.check_cont(0xFFFF) == 0xFFFF
