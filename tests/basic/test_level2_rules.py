"""Level II's rules as the LEVEL II BASIC Reference Manual (Radio Shack, 1978/79)
gives them, each test quoting the example or rule it checks, and the fuzz
findings of issue 24 (#9-#14) pinned by their behaviour."""

import pytest

from emu.basic import Interpreter
from emu.basic.interpreter import FREE_BYTES, OUTPUT_CAP
from emu.basic.tokens import crunch

from .helpers import run


def out(src, inputs=()):
    r = run(src, inputs)
    assert r.stop in ("end", "input"), r.output
    return r.output


def direct(text, program=""):
    it = Interpreter()
    if program:
        it.load_text(program)
    return it, it.execute_direct(text)


# --- issue 24 #9: a syntax error inside THEN or ELSE -------------------------------------

@pytest.mark.parametrize("src, expected", [
    ('10 IF 1 THEN PRINT )\n', "?SN ERROR IN 10\n"),
    ('10 IF 0 THEN PRINT )\n20 PRINT "NEXT"\n', "NEXT\n"),
    ('10 IF 1 THEN PRINT "A": PRINT )\n', "A\n?SN ERROR IN 10\n"),
    ('10 IF 0 THEN PRINT ) ELSE PRINT "B"\n', "B\n"),
    ('10 IF 0 THEN PRINT 1 ELSE PRINT )\n', "?SN ERROR IN 10\n"),
    ('10 IF 1 THEN PRINT 1 ELSE PRINT )\n', " 1 \n"),
    ('10 IF 0 THEN IF 1 THEN PRINT ) ELSE PRINT "I" ELSE PRINT "O"\n', "O\n"),
    ('10 IF 1 THEN IF 0 THEN PRINT ) ELSE PRINT "I" ELSE PRINT "O"\n', "I\n"),
])
def test_a_syntax_error_in_a_clause_is_an_sn_error_only_when_reached(src, expected):
    """"If the expression is False, control will jump to the matching ELSE
    statement (if there is one) or down to the next program line" (ch. 4, IF):
    a clause that does not run cannot fail; one that runs says ?SN ERROR IN n."""
    r = run(src)
    assert r.output == expected
    assert r.exit_status == (1 if "ERROR" in expected else 0)


# --- issue 24 #10: READ / DEFSTR typed directly, non-ASCII digits ----------------------------

def test_read_typed_directly_reads_the_programs_data():
    """"All LEVEL II statements except INPUT and INPUT # can be used in the
    Command Mode" (ch. 4): READ typed at > reads the program's DATA."""
    it, r = direct("READ A,B: PRINT A+B", "10 DATA 2,3\n")
    assert r.output == " 5 \n" and r.stop == "end"
    _, r = direct("READ A")
    assert r.message == "?OD ERROR"


def test_defstr_typed_directly_types_the_later_statements():
    """"After line 10 is executed, the assignment L1 = "WASHINGTON" will be valid"
    (DEFSTR L-Z, ch. 4), here typed directly."""
    it, r = direct('DEFSTR L-Z: L1="WASHINGTON": PRINT L1')
    assert r.output == "WASHINGTON\n"
    assert it.execute_direct('PRINT L1;"!"').output.endswith("!\n")


@pytest.mark.parametrize("text", ["PRINT \u00b2", "PRINT 1\u00b2", "PRINT \u0665+\uff11",
                                  "X=\u0663: PRINT X"])
def test_non_ascii_digits_are_not_digits(text):
    """Variable names "may be followed by another letter or digit (0-9)" and
    constants are "the numerals 0-9" (ch. 1, Glossary: alphanumeric): ² ٥ １ are
    none of them, so they are ?SN ERROR, never a traceback."""
    _, r = direct(text)
    assert r.message == "?SN ERROR" and r.exit_status == 1


def test_non_ascii_digits_in_program_text_input_and_val():
    """A line number is digits 0-9: ``١٠ PRINT`` is not line 10; INPUT takes
    "a simple numerical constant" (ch. 3) and VAL the leading number (ch. 5)."""
    it = Interpreter()
    with pytest.raises(Exception) as exc:
        it.load_text("\u0661\u0660 PRINT 5\n")
    assert "must start with its line number" in str(exc.value)
    r = run('10 INPUT A: PRINT A\n', inputs=["\u0665", "7"])
    assert r.output == "? \u0665\n?REDO\n? 7\n 7 \n"
    assert out('10 PRINT VAL("\u0665"); VAL("1\u0662")\n') == " 0  1 \n"


# --- issue 24 #13: memory -----------------------------------------------------------------

def test_output_goes_to_the_sink_as_it_is_printed():
    """Printed text is streamed, not held: the sink sees each PRINT before the
    run ends, and the result keeps none of it."""
    seen = []
    it = Interpreter(sink=seen.append, max_statements=30)
    it.load_text('10 PRINT "X";: GOTO 10\n')
    r = it.run()
    assert "".join(seen).startswith("X" * 15 + "\nBREAK IN 10") and r.output == ""
    assert r.stop == "max-statements"


def test_kept_output_is_capped():
    """Without a sink the transcript is kept for the result, up to OUTPUT_CAP
    characters; past it the run stops (a budget), not MemoryError."""
    r = run('10 A$=STRING$(255,"A")\n20 PRINT A$;: GOTO 20\n'.replace("10 ", "5 CLEAR 300\n10 "),
            max_statements=10 ** 7)
    assert r.stop == "output" and len(r.output) <= OUTPUT_CAP + 200
    assert r.output.rstrip().endswith("characters)")


def test_arrays_count_against_memory():
    """"Array variables: 12 bytes minimum (3 for variable name, 2 for size, 1 for
    number of dimensions, 2 for each dimension, and 2, 3, 4 or 8 ... for each
    element)" (Appendix A); "OM -- Out of Memory ... very large matrix
    dimensions" (Appendix B)."""
    # "PRINT MEM": 5 bytes of line, PRINT and MEM one byte each, the space one
    assert out("10 PRINT MEM\n") == f" {FREE_BYTES - 50 - (5 + 3)} \n"
    free = FREE_BYTES - 50 - (5 + 11)          # DIM A%(9):PRINT MEM crunched: 11 bytes
    assert out("10 DIM A%(9):PRINT MEM\n") == f" {free - (3 + 2 + 1 + 2 + 10 * 2)} \n"
    r = run("10 DIM A(4000)\n")
    assert r.message == "?OM ERROR IN 10"
    r = run("10 DIM A(3000),B(1000)\n")
    assert r.message == "?OM ERROR IN 10"
    assert out("10 DIM A(3000): PRINT FRE(0)=MEM\n") == "-1 \n"


def test_fre_of_a_string_is_the_string_space_left():
    """"FRE(string) ... returns the amount of string storage space currently
    available" (ch. 5); "When you turn on the Computer a CLEAR 50 is executed
    automatically" (ch. 2)."""
    assert out('10 PRINT FRE(A$)\n') == " 50 \n"
    assert out('10 A$=STRING$(20,"*"): PRINT FRE(""); FRE(A$)\n') == " 30  30 \n"
    assert out('10 CLEAR 100: A$="CONSTANT": PRINT FRE(A$)\n') == " 100 \n"


def test_gosub_without_return_runs_out_of_memory():
    """"Each active (non-returned) GOSUB requires 6 bytes" (Appendix A); OM may
    occur with "nested branches such as GOTO, GOSUB, and FOR-NEXT loops"."""
    r = run("10 GOSUB 10\n")
    assert r.message == "?OM ERROR IN 10" and r.statements < FREE_BYTES // 6 + 10


# --- issue 24 #14: Ctrl-C ------------------------------------------------------------------

def test_ctrl_c_is_break_and_keeps_what_was_printed(monkeypatch):
    """"BREAK -- Stops execution" (Special Function Keys, ch. 1): a Ctrl-C prints
    BREAK IN line after what is on the screen, and the run's status is that of
    an interrupt (emu.common.errors.INTERRUPTED)."""
    from emu.common.errors import INTERRUPTED
    seen = []
    it = Interpreter(sink=seen.append)
    it.load_text('10 PRINT "A"\n20 PRINT "B";\n30 X=RND(1)\n40 PRINT "C"\n')

    def interrupt(v):
        raise KeyboardInterrupt
    monkeypatch.setattr(it, "rnd", interrupt)
    r = it.run()
    assert "".join(seen) == "A\nB\nBREAK IN 30\n"
    assert r.stop == "interrupted" and r.exit_status == INTERRUPTED


# --- issue 22, first section ---------------------------------------------------------------

def test_then_is_optional():
    """"100 IF X>127 PRINT "OUT OF RANGE": END ... NOTE: THEN is optional in the
    above and similar statements" (ch. 4, IF)."""
    assert out('10 X=200\n20 IF X>127 PRINT "OUT OF RANGE": END\n30 PRINT "NO"\n') == \
        "OUT OF RANGE\n"
    assert out('10 X=2\n20 IF X>127 PRINT "OUT OF RANGE": END\n30 PRINT "NO"\n') == "NO\n"


def test_the_manuals_read_data_example():
    """READ/DATA (ch. 3): the minors' names, with ``IF N$="END" PRINT ...``.
    (The manual's listing shows 15 at column 16; "Positive numbers are printed
    with a leading blank" (ch. 3) puts the blank there and the digits after.)"""
    src = ('50 PRINT "NAME", "AGE"\n100 READ N$\n110 IF N$="END" PRINT "END OF LIST":END\n'
           '120 READ AGE\n130 IF AGE < 18 PRINT N$, AGE\n140 GOTO 100\n'
           '150 DATA "SMITH, JOHN", 30, "ANDERSON, T. M.", 20\n'
           '160 DATA "JONES, BILL", 15, "DOE, SALLY", 21\n170 DATA "COLLINS, W. P.", 17, END\n')
    assert out(src) == ("NAME            AGE\nJONES, BILL      15 \nCOLLINS, W. P.   17 \n"
                        "END OF LIST\n")


@pytest.mark.parametrize("a, b, expected", [(1, 2, " 1 IS SMALLER\n"), (2, 1, " 1 IS SMALLER\n"),
                                            (3, 3, "NEITHERIS SMALLER\n")])
def test_nested_if_else_the_manuals_smaller_of_two(a, b, expected):
    """"20 IF A<=B THEN IF A<B PRINT A; ELSE PRINT "NEITHER"; : ELSE PRINT B;"
    "The program picks out and prints the smaller of any two numbers" (ch. 4, ELSE)."""
    src = ('10 INPUT "ENTER TWO NUMBERS"; A,B\n'
           '20 IF A<=B THEN IF A<B PRINT A; ELSE PRINT "NEITHER"; : ELSE PRINT B;\n'
           '30 PRINT "IS SMALLER"\n')
    r = run(src, inputs=[f"{a},{b}"])
    assert r.output.split("\n", 1)[1] == expected


def test_an_else_belongs_to_the_innermost_open_if():
    """"IF-THEN-ELSE statements may be nested, but you have to take care to match
    up the IFs and ELSEs" (ch. 4)."""
    assert out('10 IF 1=2 THEN IF 1=1 THEN PRINT "A" ELSE PRINT "B" ELSE PRINT "C"\n') == "C\n"
    assert out('10 IF 1=1 THEN IF 1=2 PRINT "A" ELSE PRINT "B"\n') == "B\n"
    assert out('10 IF 1=1 THEN IF 1=1 PRINT "A" ELSE PRINT "B" ELSE PRINT "C"\n') == "A\n"
    # one ELSE, taken by the inner IF: the outer's false test goes to the next line
    assert out('10 IF 1=2 THEN IF 1=1 THEN PRINT "A" ELSE PRINT "B"\n20 PRINT "D"\n') == "D\n"
    assert out('10 IF 0 THEN 20 ELSE PRINT "E"\n20 END\n') == "E\n"


def test_left_bracket_is_the_exponent_operator():
    """"Some TRS-80's generate a [ character instead of the up-arrow ... Either
    character is accepted as the exponentiation operator" (ch. 1)."""
    assert out("10 PRINT 2[3; 2^3; 6*2[(1/3)=6*2^(1/3)\n") == " 8  8 -1 \n"


def test_apostrophe_is_colon_rem():
    """"an apostrophe ' (SHIFT 7) may be used as an abbreviation for :REM" (ch. 4)."""
    assert out("10 PRINT \"C\" ' MORE\n100 ' THIS TOO IS A REMARK\n") == "C\n"
    assert out("10 IF 0 THEN PRINT 1 ' X\n20 PRINT 2\n") == " 2 \n"


def test_tab_past_63_goes_on_to_the_next_lines():
    """"Moves the cursor to the specified position on the current line (or on
    succeeding lines if you specify TAB positions greater than 63)" (ch. 3)."""
    r = out('10 PRINT "AB";TAB(70);"X";POS(0)\n')
    assert r == "AB" + " " * 68 + "X 7 \n"
    assert out('10 PRINT "AB";TAB(1);"X"\n') == "ABX\n"     # "TAB cannot ... move the cursor to the left"
    assert out('10 PRINT TAB(63);"X"\n') == " " * 63 + "X\n"
    assert run("10 PRINT TAB(256)\n").message == "?FC ERROR IN 10"


def test_string_space_clear_n_and_os_error():
    """"When the TRS-80 is turned on, 50 bytes are automatically set aside for
    strings ... otherwise an Out of String Space error will occur" (ch. 4, CLEAR n);
    the manual's own ``10 CLEAR 75`` before a 37-character C$ (ch. 5)."""
    assert run('10 A$=STRING$(255,"A")\n').message == "?OS ERROR IN 10"
    assert run('10 A$=STRING$(50,"A")\n').stop == "end"
    assert run('10 A$=STRING$(51,"A")\n').message == "?OS ERROR IN 10"
    assert out('10 CLEAR 255: A$=STRING$(255,"A"): PRINT LEN(A$)\n') == " 255 \n"
    assert out('10 CLEAR 75\n20 A$="A ROSE"\n30 B$=" IS A ROSE"\n40 C$=A$+B$+B$+B$+"."\n'
               '50 PRINT C$\n') == "A ROSE IS A ROSE IS A ROSE IS A ROSE.\n"
    # the constants stay in the program text; only C$ takes string space
    assert run('10 A$="A ROSE"\n20 B$=" IS A ROSE"\n30 C$=A$+B$+B$+B$+B$+"."\n').stop == "end"
    assert run('10 A$="A ROSE"\n20 B$=" IS A ROSE"\n30 C$=A$+B$+B$+B$+B$+B$+"."\n'
               ).message == "?OS ERROR IN 30"
    assert run("10 CLEAR -1\n").message == "?FC ERROR IN 10"
    assert run("10 CLEAR 20000\n").message == "?OM ERROR IN 10"


def test_error_n_simulates_the_error():
    """"100 ERROR 1 / RUN / ?NF ERROR IN 100" (ch. 4, ERROR); an invalid code is
    "UE -- Unprintable Error" (Appendix B)."""
    assert run("100 ERROR 1\n").message == "?NF ERROR IN 100"
    assert run("100 ERROR 23\n").message == "?L3 ERROR IN 100"
    assert run("100 ERROR 24\n").message == "?UE ERROR IN 100"
    assert run("100 ERROR 0\n").message == "?FC ERROR IN 100"


def test_on_error_goto_resume_and_erl():
    """The manual's ERL example (ch. 8): "1000 IF ERL=20 THEN 1010 ELSE IF ERL=30
    THEN 1020 ... 1025 RESUME 30", entering zero when asked for a number."""
    src = ('5 ON ERROR GOTO 1000\n10 CLEAR 10\n20 INPUT "ENTER YOUR MESSAGE"; M$\n'
           '30 INPUT "NOW ENTER A NUMBER"; N : N=1/N\n40 PRINT "DONE";N: END\n'
           '1000 IF ERL=20 THEN 1010 ELSE IF ERL=30 THEN 1020\n1005 ON ERROR GOTO 0\n'
           '1010 PRINT "TRY AGAIN-KEEP MESSAGE UNDER 11 CHARACTERS"\n1015 RESUME 20\n'
           '1020 PRINT "FORGOT TO MENTION: NUMBER MUST NOT BE ZERO"\n1025 RESUME 30\n')
    r = run(src, inputs=["HELLO", "0", "4"])
    assert r.output.count("FORGOT TO MENTION") == 1 and r.output.endswith("DONE .25 \n")


def test_err_and_resume_next():
    """The ERR example (ch. 8): "1000 IF ERR/2+1=4 RESUME 50 ... 4 is the error
    code for Out of Data"; "RESUME NEXT causes the Computer to branch to the
    statement following the point at which the error occurred" (ch. 4)."""
    src = ('10 ON ERROR GOTO 1000\n20 DIM A(15) : I = 1\n30 READ A(I)\n40 I=I+1 : GOTO 30\n'
           '50 PRINT I; A(6): END\n100 DATA 2,3,5,7,11,13\n999 END\n'
           '1000 IF ERR/2+1=4 RESUME 50\n1010 ON ERROR GOTO 0\n')
    assert out(src) == " 7  13 \n"
    assert out('10 ON ERROR GOTO 100\n20 X=1/0: PRINT "NEXT"\n30 END\n'
               '100 PRINT ERR; ERL: RESUME NEXT\n') == " 20  20 \nNEXT\n"


def test_on_error_goto_0_in_the_handler_reports_the_error():
    """"If you use this inside an error-trapping routine, BASIC will handle the
    current error normally" (ch. 4, ON ERROR GOTO)."""
    r = run("10 ON ERROR GOTO 100\n20 X=1/0\n100 ON ERROR GOTO 0\n")
    assert r.message == "?/0 ERROR IN 20"


def test_resume_without_error_no_resume_and_an_error_in_the_handler():
    """Appendix B: "RW -- RESUME without ERROR", "NR -- No RESUME: End of program
    reached in error-trapping mode"; an error in the handler stops the run."""
    assert run("10 RESUME\n").message == "?RW ERROR IN 10"
    assert run("10 ON ERROR GOTO 100\n20 X=1/0\n100 PRINT 1\n").message == "?NR ERROR IN 100"
    # END is not running off the end: the handler may end the program
    assert run("10 ON ERROR GOTO 100\n20 X=1/0\n100 PRINT ERR: END\n").output == " 20 \n"
    assert run("10 ON ERROR GOTO 100\n20 X=1/0\n100 Y=1/0\n").message == "?/0 ERROR IN 100"
    # RESUME (and RESUME 0) go back to the statement in error
    assert out("10 ON ERROR GOTO 100\n20 D=0\n30 X=1/D: PRINT X: END\n"
               "100 D=4: RESUME 0\n") == " .25 \n"


def test_erl_and_err_before_any_error_and_in_direct_mode():
    """"If no error has occurred when ERL is called, line number 0 is returned
    ... If the error occurred in direct mode, 65535 is returned" (ch. 8, ERL)."""
    it = Interpreter()
    assert it.execute_direct("PRINT ERL; ERR").output == " 0  0 \n"
    it.execute_direct("X=1/0")
    assert it.execute_direct("PRINT ERL; ERR").output.endswith(" 65535  20 \n")


def test_run_as_a_statement_starts_over():
    """"RUN may be used inside a program as a statement" (ch. 2): it CLEARs."""
    r = run('10 PRINT A: A=A+1: IF A<3 THEN RUN 10\n', max_statements=20)
    assert r.output == " 0 \n" * 20 or r.output.startswith(" 0 \n 0 \n")


@pytest.mark.parametrize("src", ['10 PRINT .#\n', '10 A=.%\n', '10 "CVS"##.#"\n'])
def test_a_point_without_a_digit_is_a_syntax_error(src):
    """A constant is digits with at most one point (ch. 4, "Typing of
    Constants"): ``.#`` has no digit, ?SN ERROR (it raised TypeError)."""
    r = run(src)
    assert r.message == "?SN ERROR IN 10"
    it = Interpreter()
    it.load_text(src)                    # loading counts the line's bytes: no error there
    # ... as they are stored: its reserved words crunched, though a constant is bad
    assert it.program_bytes == 5 + len(crunch(src[3:].rstrip("\n")))


def test_tron_shows_each_line_started():
    """"Each time the program advances to a new program line, that line number is
    displayed inside a pair of brackets" (ch. 2, TRON): NEXT going back into line
    20 does not start it again; TROFF turns it off."""
    assert out("10 TRON\n20 FOR I=1 TO 2: PRINT I;\n30 NEXT\n40 TROFF: GOTO 50\n50 END\n") == \
        "<20> 1 <30> 2 <30><40>"
    assert out("10 TRON: GOTO 30\n20 END\n30 IF A<1 THEN A=1: GOTO 30\n") == "<30><30>"


def test_list_and_new_as_statements():
    """"All of these commands -- except CONT -- may also be used inside your
    program as statements" (ch. 2)."""
    it = Interpreter()
    it.load_text('10 LIST\n20 NEW\n30 PRINT "NOT REACHED"\n')
    r = it.run()
    assert r.output == '10 LIST\n20 NEW\n30 PRINT "NOT REACHED"\n' and it.lines == {}


def test_ctrl_c_while_the_text_goes_out_still_ends_the_line():
    """A Ctrl-C that arrives while PRINT's text is being written: the text is out,
    so BREAK IN line starts a line of its own after it."""
    seen = []

    def sink(text):
        seen.append(text)
        if len(seen) == 3:
            raise KeyboardInterrupt
    it = Interpreter(sink=sink)
    it.load_text('10 PRINT "A": PRINT "B";: PRINT "C"\n')
    r = it.run()
    assert "".join(seen) == "A\nB\nBREAK IN 10\n" and r.stop == "interrupted"
