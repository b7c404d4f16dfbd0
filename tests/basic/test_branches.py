"""The edges of this round's BASIC code, one behaviour each (memory and string
accounting, error trapping, the prompt, the editor, PRINT USING's fields),
quoting the Reference Manual where it fixes the rule."""

import io

import pytest

from emu.basic import Interpreter
from emu.basic.editor import edit_line
from emu.basic.interpreter import FREE_BYTES, value_bytes
from emu.basic.using import format_using
from emu.basic.values import Dbl
from emu.common.errors import UserError
from emu.minimover.basic_runner import repl

from .helpers import run


def out(src, **kw):
    r = run(src, **kw)
    assert r.stop == "end", r.output
    return r.output


def session(lines, program="", **kw):
    it = Interpreter(**kw)
    if program:
        it.load_text(program)
    stdout = io.StringIO()
    repl(it, io.StringIO("".join(line + "\n" for line in lines)), stdout)
    return it, stdout.getvalue()


# --- memory ------------------------------------------------------------------------------------

def test_each_simple_variable_takes_appendix_as_bytes():
    """"Integer variables: 5 bytes ... Single precision variables: 7 bytes ...
    Double precision variables: 11 bytes ... String variables: 6 bytes minimum"
    (Appendix A); made once, on first assignment."""
    r = out('10 M=MEM: A=1: B%=2: C#=3: D$="X": A=5: PRINT M-MEM\n')
    # M (7: made after MEM was read) + A 7 + B% 5 + C# 11 + D$ 6; A=5 makes nothing
    assert r == " 36 \n"


def test_a_program_too_big_for_memory():
    """A program larger than the 16K machine's memory does not load (?OM ERROR),
    named with the file and line; typed at the prompt it is ?OM ERROR."""
    big = "".join(f"{n} REM {'X' * 200}\n" for n in range(1, 80))
    with pytest.raises(UserError) as exc:
        Interpreter().load_text(big, source="big.bas")
    assert "big.bas:" in str(exc.value) and "?OM ERROR" in str(exc.value)
    fits = "".join(f"{n} REM {'X' * 200}\n" for n in range(1, 75))
    it, shown = session([f"75 REM {'Y' * 150}", f"76 REM {'Y' * 150}"], fits)  # 204 free
    assert shown.count("?OM ERROR") == 1 and 75 in it.lines and 76 not in it.lines


def test_replacing_a_line_counts_only_the_difference():
    it = Interpreter()
    it.enter_line(10, "PRINT 1")
    before = it.program_bytes
    it.enter_line(10, "PRINT 12")
    assert it.program_bytes == before + 1
    it.enter_line(10, "")
    assert it.program_bytes == 0 and it.lines == {}


def test_editing_the_program_clears_the_variables():
    """Level II's variables sit above the program text: a line entered clears
    them (and CONT is no longer possible)."""
    it, shown = session(["A=5", "PRINT A", "20 REM", "PRINT A"], "10 REM\n")
    assert " 5 \n" in shown and shown.endswith("> 0 \nREADY\n>\n")


def test_return_and_next_give_back_their_bytes():
    """"Each active FOR-NEXT loop requires 16 bytes; each active (non-returned)
    GOSUB requires 6 bytes" -- active only: 3000 returned GOSUBs and finished
    loops leave MEM as it was."""
    # (I, J and M made first: variables keep their bytes)
    assert out("10 I=0: J=0: M=0: M=MEM: FOR I=1 TO 3000: GOSUB 100: NEXT: PRINT MEM-M: END\n"
               "100 FOR J=1 TO 2: NEXT J: RETURN\n") == " 0 \n"
    assert out("10 I=0: M=0: M=MEM: FOR I=1 TO 1: PRINT M-MEM: NEXT\n") == " 16 \n"
    assert out("10 M=0: M=MEM: GOSUB 100: END\n100 PRINT M-MEM: RETURN\n") == " 6 \n"


def test_a_string_released_frees_its_space_and_arrays_count():
    assert out('10 A$=STRING$(30,"A"): A$="": B$=STRING$(40,"B"): PRINT FRE(B$)\n') == \
        " 10 \n"
    assert run('10 A$=STRING$(30,"A"): A$=STRING$(30,"B")\n').message == "?OS ERROR IN 10"
    assert run('10 DIM A$(2): A$(1)=STRING$(30,"X"): A$(2)=STRING$(30,"X")\n').message == \
        "?OS ERROR IN 10"
    assert out('10 DIM A$(2): A$(1)=STRING$(30,"X"): A$(1)="": A$(2)=STRING$(30,"X"): '
               'PRINT FRE("")\n') == " 20 \n"


def test_only_a_quoted_constant_alone_stays_in_the_program_text():
    """A constant assigned alone stays in the program text; anything computed,
    even ``"..."+""`` or LEFT$ of it, takes string space; READ's items too stay."""
    assert run('10 CLEAR 10: A$="ABCDEFGHIJK"\n').stop == "end"
    assert run('10 CLEAR 10: A$="ABCDEFGHIJK"+""\n').message == "?OS ERROR IN 10"
    assert run('10 CLEAR 5: A$="ABCDEFGH": B$=LEFT$(A$,6)\n').message == "?OS ERROR IN 10"
    assert out('10 CLEAR 5: READ A$: PRINT A$;FRE(A$)\n20 DATA ABCDEFGH\n') == "ABCDEFGH 5 \n"
    assert run('10 CLEAR 5\n20 INPUT A$\n', inputs=["ABCDEF"]).message == "?OS ERROR IN 20"


def test_dim_past_memory_is_om_before_any_list_is_built():
    assert run("10 DIM A(200,200)\n").message == "?OM ERROR IN 10"
    assert run("10 DIM A(-1)\n").message == "?FC ERROR IN 10"


# --- error trapping ---------------------------------------------------------------------------

def test_on_error_goto_0_outside_a_handler_turns_the_trap_off():
    assert run("10 ON ERROR GOTO 100: ON ERROR GOTO 0: X=1/0\n100 PRINT 1\n").message == \
        "?/0 ERROR IN 10"
    assert run("10 ON ERROR 100\n").message == "?SN ERROR IN 10"


def test_a_trap_to_a_missing_line_reports_the_error_itself():
    """Our choice: ON ERROR GOTO to a line that does not exist leaves the error
    as it was (the manual does not say)."""
    assert run("10 ON ERROR GOTO 500: X=1/0\n").message == "?/0 ERROR IN 10"


def test_a_data_error_is_trapped_with_the_data_line_as_erl():
    assert out('10 ON ERROR GOTO 100: READ A\n20 DATA "Q"\n100 PRINT ERL; ERR/2+1: END\n') == \
        " 20  2 \n"


def test_error_255_is_unprintable_and_256_illegal():
    assert run("10 ERROR 255\n").message == "?UE ERROR IN 10"
    assert run("10 ERROR 256\n").message == "?FC ERROR IN 10"


def test_next_across_a_gosub_is_next_without_for():
    """RETURN discards the FORs opened inside; a NEXT in the subroutine cannot
    close the caller's FOR: ?NF ERROR."""
    assert run("10 FOR I=1 TO 2: GOSUB 100\n100 NEXT I\n").message == "?NF ERROR IN 100"


def test_run_as_a_statement_clears():
    """RUN in a program "also executes a CLEAR" (ch. 2): A is 0 each time."""
    r = run('5 PRINT "S";\n10 PRINT A;: A=A+1: IF A<3 THEN RUN 10\n', max_statements=12)
    assert r.output.startswith("S 0  0  0 \nBREAK") and "1" not in r.output.split("BREAK")[0]
    assert run("10 RUN 99\n").message == "?UL ERROR IN 10"


# --- the prompt -------------------------------------------------------------------------------

def test_the_budget_stop_of_a_line_typed_directly_names_no_line():
    it, shown = session(["FOR I=1 TO 1E9: NEXT"], max_statements=20)
    assert "BREAK (--max-statements 20 reached)" in shown


def test_input_at_the_end_of_the_terminal_stops_the_run():
    it, shown = session(["10 INPUT A", "20 PRINT 5", "RUN"])
    assert shown.endswith(">>>? \nREADY\n>\n") and " 5 " not in shown


def test_the_current_line_is_the_one_in_error():
    """"`.` for the last line entered, listed, edited, or in which an error
    occurred" (ch. 1, Abbreviations)."""
    it, shown = session(["RUN", "LIST ."], "10 PRINT 1\n20 X=1/0\n30 END\n")
    assert shown.endswith("?/0 ERROR IN 20\nREADY\n>20 X=1/0\nREADY\n>\n")
    it, shown = session(["EDIT ."])
    assert "?FC ERROR" in shown


def test_delete_and_edit_and_auto_argument_errors():
    it, shown = session(["DELETE", "EDIT", "AUTO 10,0", "AUTO X"], "10 REM\n")
    assert shown.count("?SN ERROR") == 3 and shown.count("?FC ERROR") == 1
    it, shown = session(["AUTO ,5", "A=1", ""])
    assert sorted(it.lines) == [10]
    it, shown = session(["AUTO 65520,5", "A=1", "B=2", "C=3"])
    assert sorted(it.lines) == [65520, 65525]


def test_llist_at_the_prompt():
    printer = []
    session(["LLIST 20-"], "10 REM A\n20 REM B\n", printer=printer)
    assert "".join(printer) == "20 REM B\n"
    it, shown = session(["LLIST"], "10 REM A\n")
    assert "no printer attached" in shown


# --- the editor -------------------------------------------------------------------------------

def test_editor_left_search_kill_and_change_at_the_edges():
    """n<- moves left; "If character c is not found, the cursor goes to the end of
    the line" (nSc); nKc deletes up to it; nC stops at the line's end."""
    assert edit_line(10, "ABC", "3 {BS}IX{ESC}")[0] == "ABXC"
    assert edit_line(10, "ABC", "9{BS}IX")[0] == "XABC"
    assert edit_line(10, "ABC", "S#IZ")[0] == "ABCZ"
    assert edit_line(10, "A:B:C", "2S:IQ")[0] == "A:BQ:C"
    assert edit_line(10, "ABC", "K#")[0] == ""
    assert edit_line(10, "ABC", "2 5CXYZ")[0] == "ABX"
    assert edit_line(10, "ABC", "HX{ESC}E I!")[0] == "X"
    assert edit_line(10, "ABC", "2DL")[1] == "10 !AB!C\n10 \n"


# --- PRINT USING's fields ---------------------------------------------------------------------

@pytest.mark.parametrize("fmt, values, shown", [
    ("$", [1], None), ("+", [1], None), (",#", [5], ",5"), ("#,", [5], " 5"),
    ("+#.#[[[[", [-0.0125], "-1.3E-02"), ("#.#[[[[-", [5], "5.0E+00 "), ("##", [-5], "-5"),
    ("#", [-5], "%-5"), ("**$##", [5], "***$5"), ("##.##", [Dbl(0.125)], " 0.13"),
])
def test_print_using_field_edges(fmt, values, shown):
    if shown is None:
        with pytest.raises(Exception):
            format_using(fmt, values)
    else:
        assert format_using(fmt, values) == shown


def test_value_bytes_of_integers_and_doubles():
    """VARPTR's integer "(K) = LSB ... (K+1) = MSB (two's complement)"; a double
    "(K) = LSB ... (K+6) = MSB, (K+7) = exponent"."""
    assert value_bytes("%", -2) == bytes([254, 255])
    assert value_bytes("#", Dbl(-0.5)) == bytes([0] * 6 + [128, 128])
    assert value_bytes("#", Dbl(4)) == bytes([0] * 7 + [131])
    assert FREE_BYTES == 15572


# --- pinned after planting bugs in this round's code ---------------------------------------------

def test_an_error_typed_directly_is_trapped_with_erl_65535():
    """"If the error occurred in direct mode, 65535 is returned" (ERL, ch. 8),
    also when the program's ON ERROR GOTO traps it; RESUME NEXT goes on in the
    typed line."""
    it = Interpreter()
    it.load_text("10 ON ERROR GOTO 100: END\n100 PRINT ERL: RESUME NEXT\n")
    it.run()
    assert it.execute_direct("X=1/0: PRINT 7").output.endswith(" 65535 \n 7 \n")


def test_varptr_counts_from_the_end_of_the_program():
    """VARPTR(A%) of the first variable: the program from 42E9H, its 00 00 end,
    then A%'s 3 bytes of type and name, then its value."""
    it = Interpreter()
    it.load_text("10 A%=1: PRINT VARPTR(A%)\n")
    assert it.run().output == f" {0x42E9 + it.program_bytes + 2 + 3} \n"


def test_a_false_if_skips_an_if_inside_its_broken_clause_when_finding_else():
    """Level II's scan for the matching ELSE counts the IFs it passes: the
    inner IF's ELSE is not the outer one's."""
    assert out('10 IF 0 THEN PRINT ): IF 1 THEN PRINT "A" ELSE PRINT "B" ELSE PRINT "C"\n') \
        == "C\n"


def test_a_computed_string_counts_even_when_it_fits():
    assert run('10 CLEAR 10: A$="ABCDEF"+"": B$="ABCDEF"+""\n').message == "?OS ERROR IN 10"
    assert run('10 CLEAR 10: A$="ABCDEF": B$="ABCDEF": C$="ABCD"+""\n').stop == "end"


def test_print_using_rounds_a_single_on_its_printed_digits():
    """A single prints as 6 digits (2.675 is 2.675 on the screen), so ##.## rounds
    that to 2.68 (the binary value is 2.67499995...)."""
    from emu.basic.values import f32
    assert format_using("##.##", [f32(2.675)]) == " 2.68"
    # the same binary value as a double shows its 16 digits, 2.674999952316284
    assert format_using("##.##", [Dbl(f32(2.675))]) == " 2.67"


def test_editor_search_starts_after_the_cursor_and_backspace_counts():
    assert edit_line(10, ":A:B", "S:IQ")[0] == ":AQ:B"
    assert edit_line(10, "ABCD", "3 2{BS}IX")[0] == "AXBCD"


def test_usr_returning_by_ret_gives_n_even_if_4121h_changed():
    """Only JP 0A9AH passes a value back; a routine that writes 4121H and RETs
    still gives N ("If no value is passed, X is assigned the value of the
    argument N")."""
    from emu.minimover.basic_arm import open_host
    host = open_host()
    # LD HL,99 / LD (4121H),HL / RET at 20000
    code = [33, 99, 0, 34, 0x21, 0x41, 201]
    pokes = ": ".join(f"POKE {20000 + i},{b}" for i, b in enumerate(code))
    it = Interpreter()
    it.host = host
    it.load_text(f"10 {pokes}: POKE 16526,32: POKE 16527,78: PRINT USR(5)\n")
    assert it.run().output == " 5 \n"


def test_a_string_replaced_gives_its_old_space_to_the_new_one():
    """INPUT into a string that already holds one: the old string's bytes are free
    for the new (Level II's garbage collection reclaims them)."""
    r = run("10 CLEAR 15: INPUT A$: INPUT A$: PRINT A$;FRE(A$)\n",
            inputs=["ABCDEFGHIJ", "KLMNOPQRST"])
    assert r.stop == "end" and r.output.endswith("KLMNOPQRST 5 \n")


def test_stop_typed_during_a_break_leaves_the_programs_cont():
    """STOP typed at the prompt during a break does not replace where CONT goes on."""
    it, shown = session(["RUN", "STOP", "CONT"], '10 STOP\n20 PRINT "ON"\n')
    assert shown.endswith(">ON\nREADY\n>\n")


def test_clear_n_may_take_all_memory_and_no_more():
    """CLEAR n takes n bytes for strings from free memory (the old string space
    given back first): CLEAR MEM+50 leaves MEM 0 and CLEAR MEM+51 is ?OM."""
    assert out("10 CLEAR MEM+50: PRINT MEM\n") == " 0 \n"
    assert run("10 CLEAR MEM+51\n").message == "?OM ERROR IN 10"


def test_print_using_sign_and_exponent_edges():
    assert format_using("+$$##", [12]) == " +$12"
    assert format_using("#.#[[[[", [Dbl(9.96)]) == "1.0E+01"


def test_list_moves_the_current_line_and_edit_q_keeps_the_line():
    it, shown = session(["LIST 10", "LIST ."], "10 REM A\n20 REM B\n")
    assert shown.endswith(">10 REM A\nREADY\n>10 REM A\nREADY\n>\n")
    it, shown = session(["EDIT 10", "5DQ", "LIST"], "10 REM ABCDEF\n")
    assert it.lines == {10: "REM ABCDEF"}
