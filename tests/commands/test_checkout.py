"""``mm5 checkout``: Section II-C on the emulated Model I, with the manual's numbers."""

from emu.cli import main
from emu.minimover.checkout import run_checkout


def test_arm_1_passes_with_the_manuals_numbers(capsys):
    assert main(["checkout"]) == 0
    out = capsys.readouterr().out
    assert "FOR I=152 TO 157: OUT I,10: NEXT I" in out
    assert "FOR I=152 TO 157: OUT I,0: NEXT I" in out
    assert "PRINT INP(159)" in out
    assert "      15    (the manual expects 15;" in out
    assert "      143    (the manual expects 143;" in out
    assert out.count("latch 0AH  windings 2 and 4 on") == 6     # 10 = 0AH: D1 and D3
    assert "(4) the six drive gears are locked and resist turning  OK" in out
    assert "(6) the six drive gears are free to turn again  OK" in out
    # The hand, opened to 2 in, closes on itself after 2 x 309 half-steps (VIII-E: 309 per inch).
    assert "click after 618 half-steps by hand" in out
    assert "check-out passed" in out


def test_arm_2_uses_184_to_191(capsys):
    assert main(["checkout", "--arm", "2"]) == 0
    out = capsys.readouterr().out
    assert "FOR I=184 TO 189: OUT I,10: NEXT I" in out and "PRINT INP(191)" in out


def test_wrong_jumper_fails_and_says_why(capsys):
    assert main(["checkout", "--arm", "2", "--card", "1"]) == 1
    out = capsys.readouterr().out
    assert "255    (the manual expects 15;" in out
    assert "184, 185, 186, 187, 188, 189" in out and "check-out FAILED" in out
    assert "turns freely: base, shoulder, elbow, wrist right, wrist left, hand" in out


def test_result_steps():
    result = run_checkout(1)
    assert [step.number for step in result.steps] == [3, 4, 5, 6, 7, 8]
    assert result.passed and result.unclaimed_writes == []


def test_programs_assembled_from_source_are_the_zilog_encodings():
    """asm/checkout_*.asm, assembled with the arm's ports, give the bytes the
    Zilog manual's encodings give for the same instructions (typed here from
    UM0080, not from our assembler)."""
    from emu.minimover.checkout import in_program, out_loop_program

    assert out_loop_program(0x98, 10) == bytes([
        0x0E, 0x98,   # LD C,98H
        0x06, 0x06,   # LD B,6
        0x3E, 0x0A,   # LD A,10
        0xED, 0x79,   # OUT (C),A
        0x0C,         # INC C
        0x10, 0xFB,   # DJNZ -5 (back to the OUT)
        0x76])        # HALT
    assert out_loop_program(0xB8, 0)[:6] == bytes([0x0E, 0xB8, 0x06, 0x06, 0x3E, 0x00])
    assert in_program(0xBF) == bytes([0xDB, 0xBF, 0x32, 0x00, 0x43, 0x76])


def test_checkout_sources_ship_beside_the_driver():
    import asm
    for name in ("checkout_out.asm", "checkout_in.asm"):
        assert asm.source_path(name).is_file()
