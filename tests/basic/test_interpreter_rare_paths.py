"""The interpreter's and compiler's rarer paths (issue 24, test strength): each
test pins one behaviour a planted bug survived, quoting the rule from the
LEVEL II BASIC Reference Manual (1978) or the project's documented choice."""

import pytest

from emu.basic import Interpreter
from emu.basic import interpreter as interpreter_module
from emu.minimover.basic_arm import open_host

from .helpers import run


def out(src, inputs=()):
    r = run(src, inputs)
    assert r.stop == "end", r.output
    return r.output


# --- the output kept in memory and the printer's, up to OUTPUT_CAP characters ----------

def test_output_of_exactly_the_cap_is_kept_and_one_more_stops(monkeypatch):
    """Without a sink the transcript is kept "up to OUTPUT_CAP characters"
    (the Interpreter's docstring): exactly the cap is still kept, one more
    character stops the run, the BREAK line on a line of its own.  (Bugs: the
    cap counted with >=; the cursor column taken from the text not kept, so
    the BREAK line ran on after "ABCDEFGHIJ".)"""
    monkeypatch.setattr(interpreter_module, "OUTPUT_CAP", 10)
    r = run('10 PRINT "ABCDEFGHI"\n')             # 9 characters and the newline
    assert r.stop == "end" and r.output == "ABCDEFGHI\n"
    r = run('10 PRINT "ABCDEFGHIJ"\n')              # the newline is the 11th
    assert r.stop == "output"
    assert r.output == ("ABCDEFGHIJ\nBREAK IN 10 (the printed output kept in memory "
                        "reached 10 characters)\n")
    r = run('10 PRINT "ABCDEFGH";\n20 PRINT "XYZ"\n')  # XYZ not kept, mid-line
    assert r.output.startswith("ABCDEFGH\nBREAK IN 20 (")


def test_printer_output_of_exactly_the_cap_is_kept_and_one_more_stops(monkeypatch):
    """The printer's output has the same cap: exactly OUTPUT_CAP characters
    are printed, one more stops the run.  (Bug: >= for >.)"""
    monkeypatch.setattr(interpreter_module, "OUTPUT_CAP", 10)
    paper = []
    r = run('10 LPRINT "ABCDEFGHI"\n', printer=paper)
    assert r.stop == "end" and "".join(paper) == "ABCDEFGHI\n"
    paper = []
    r = run('10 LPRINT "ABCDEFGHIJ"\n', printer=paper)
    assert r.stop == "output" and "printer's output" in r.message


# --- RunResult.statements -------------------------------------------------------------

def test_the_statements_run_are_counted_to_the_end_or_the_error():
    """RunResult.statements counts the statements run: to the program's end,
    or to the error, the one in error included.  (Bug: the count left at 0.)"""
    r = run("10 A=1\n20 B=2: C=1/0\n")
    assert r.message == "?/0 ERROR IN 20" and r.statements == 3
    r = run("10 A=1\n20 FOR I=1 TO 3: NEXT\n")
    assert r.stop == "end" and r.statements == 1 + 1 + 3


# --- NEW ------------------------------------------------------------------------------

def test_new_resets_the_variables_and_keeps_the_string_space():
    """"NEW: Erases all program lines, sets numeric variables to zero and string
    variables to null. It does not change the string space allocated by a
    previous CLEAR n statement" (ch. 2).  (Bug: NEW kept the variables.)"""
    it = Interpreter()
    it.load_text("10 PRINT 1\n")
    it.execute_direct('CLEAR 80: A=5: B$=STRING$(3,"X")')
    it.execute_direct("NEW")
    r = it.execute_direct('PRINT A; "<" B$ ">"; FRE("")')
    assert r.output.endswith(" 0 <> 80 \n") and it.lines == {}


# --- string space accounting ----------------------------------------------------------

def test_a_string_replaced_by_a_constant_gives_its_space_back_for_good():
    """A string made at run time takes its length of string space; replaced by
    a quoted constant (which stays in the program text) it gives the space
    back, and a later string takes only its own length: FRE("") is 50 - 5.
    (Bug: the freed string's cost kept, so the next store counted against it
    and FRE("") said 55, more than CLEAR 50 set aside.)"""
    assert out('10 A$=STRING$(10,"X"): A$="": A$=STRING$(5,"Y"): PRINT FRE("")\n') == \
        " 45 \n"
    assert out('10 A$=STRING$(10,"X"): A$="Q": A$=STRING$(5,"Y"): PRINT FRE("")\n') == \
        " 45 \n"


# --- CSNG and CDBL (ch. 7) --------------------------------------------------------------

def test_csng_rounds_a_double_to_six_digits():
    """"CSNG(.6666666666666667) is returned as .666667;
    CSNG(.3333333333333333) is returned as .333333" (ch. 7, CSNG)."""
    assert out("10 PRINT CSNG(.6666666666666667); CSNG(.3333333333333333)\n") == \
        " .666667  .333333 \n"


def test_cdbl_forces_double_precision():
    """"CDBL may be useful when you want to force an operation to be done in
    double precision ... CDBL(I%)/J% will return a fraction with 17 digits of
    precision" (ch. 7): 1/CDBL(3) prints 16 digits where 1/3 prints 6."""
    assert out("10 I%=3: PRINT 1/CDBL(I%); 1/I%; CDBL(5)\n") == \
        " .3333333333333333  .333333  5 \n"


# --- ERR after an error that is not trapped --------------------------------------------

def test_err_and_erl_after_an_untrapped_error():
    """ERR "returns a value related to the code of the error" of the last error
    (ch. 8; Appendix B: NR is 18, CN 17): after ?NR ERROR (the handler ran
    to the program's end) ERR/2+1 is 18, not the trapped error's 5; after a
    CONT with nothing to continue, 17 with ERL 65535 (direct mode).  (Bug: the
    error that ended the run not recorded for ERR.)"""
    it = Interpreter()
    it.load_text("10 ON ERROR GOTO 100\n20 ERROR 5\n100 PRINT ERR/2+1\n")
    assert it.run().output == " 5 \n?NR ERROR IN 100\n"
    assert it.execute_direct("PRINT ERR/2+1; ERL").output.endswith(" 18  100 \n")
    it = Interpreter()
    assert it.cont().message == "?CN ERROR"
    assert it.execute_direct("PRINT ERR/2+1; ERL").output.endswith(" 17  65535 \n")


# --- VARPTR of simple variables --------------------------------------------------------

def test_varptr_steps_over_two_letter_variables_by_their_type():
    """The simple variables lie in the order they were made, each 3 bytes of
    type and name and its value: an integer's 5 bytes in all, a single's 7
    (Appendix A).  (Bug: the type read from the name's second letter.)"""
    assert out("10 AB%=1: CD!=2: EF#=3: PRINT VARPTR(CD!)-VARPTR(AB%); "
               "VARPTR(EF#)-VARPTR(CD!)\n") == " 5  7 \n"



@pytest.mark.parametrize("argument", ["5", '"A"', "(A)"])
def test_varptr_of_anything_but_a_variable_is_a_syntax_error(argument):
    """VARPTR takes a "variable name" (ch. 8), not an expression: a number, a
    string or a parenthesised name is ?SN ERROR.  (Bug: the token taken as a
    name.)"""
    assert run(f"10 A=1: PRINT VARPTR({argument})\n").message == "?SN ERROR IN 10"

# --- VARPTR of array elements ----------------------------------------------------------

def test_varptr_of_a_two_dimensional_element_first_subscript_fastest():
    """The elements of an array lie with the first subscript varying fastest
    (the TRS-80 Model 4 BASIC manual, VARPTR; see Interpreter.varptr): in
    DIM A%(2,3), A%(1,0) is one element (2 bytes) after A%(0,0), A%(0,1) three
    (3 elements per column), A%(2,3) the last of 12.  (Bugs: the last
    subscript taken as the fastest; the second subscript not read.)"""
    # K made first: a new simple variable moves the arrays up by its 7 bytes
    assert out("10 K=0: DIM A%(2,3): K=VARPTR(A%(0,0))\n"
               "20 PRINT VARPTR(A%(1,0))-K; VARPTR(A%(0,1))-K; VARPTR(A%(2,3))-K\n") == \
        " 2  6  22 \n"
    # the second array starts after the first's header (6 bytes and 2 per
    # dimension) and its 12 elements
    assert out("10 DIM A%(2,3), B!(1): PRINT VARPTR(B!(0))-VARPTR(A%(0,0))\n") == \
        f" {12 * 2 + 6 + 2 * 1} \n"
    assert run("10 DIM A%(2,3): PRINT VARPTR(A%(3,0))\n").message == "?BS ERROR IN 10"


# --- CLEAR and CLEAR n (ch. 2) -----------------------------------------------------------

def test_clear_alone_resets_the_variables_and_keeps_the_string_space():
    """"When used without an argument ... this command resets all numeric
    variables to zero, and all string variables to null" (ch. 2, CLEAR): the
    string space stays what it was (here CLEAR 60's, all of it free again)."""
    assert out('10 CLEAR 60: A=5: A$=STRING$(3,"X"): CLEAR: PRINT A; FRE(""); LEN(A$)\n') == \
        " 0  60  0 \n"


def test_clear_0_leaves_no_string_space():
    """CLEAR n "makes the specified number of bytes available for string
    storage": CLEAR 0 makes none, so a string made at run time is ?OS ERROR
    (Appendix B: "OS -- Out of String Space").  (Bug: n = 0 taken as no
    argument, leaving the 50 bytes of power-up.)"""
    assert run('10 CLEAR 0: PRINT FRE(""): A$="AB"+"C"\n').output == \
        " 0 \n?OS ERROR IN 10\n"


# --- USR without the emulated machine ---------------------------------------------------

def test_usr_on_a_host_without_a_z80_is_fc_error():
    """USR runs Z-80 code, which only the emulated machine's host can: on an
    arm host without one (no ``usr``), as with no host, USR is ?FC ERROR
    (Appendix B's "FC ... a USR call without first POKEing the entry point"),
    not a Python error.  (Bug: a missing ``usr`` taken as present.)"""
    class ArmOnly:                      # an arm host with no machine behind it
        def step(self, d, joints):
            return None
    r = run("10 X=USR(0)\n", host=ArmOnly())
    assert r.message == "?FC ERROR IN 10"


# --- the screen, brought up to date when looked at ---------------------------------------

def _screen_after(lines: int, batches: int, bottom_row: bool = False) -> list[str]:
    """15 rows of X's (and with ``bottom_row`` graphics blocks on the 16th,
    SET leaving the cursor where it is), the cursor sent home, then PRINT 1 ..
    PRINT ``lines`` in ``batches`` direct statements (the screen looked at
    after each)."""
    it = Interpreter()
    it.execute_direct('CLS: FOR I=1 TO 15: PRINT STRING$(20,"X"): NEXT')
    if bottom_row:
        it.execute_direct("FOR X=0 TO 39: SET(X,45): NEXT")
    it.execute_direct('PRINT @ 0, "";')
    step = -(-lines // batches)
    for first in range(1, lines + 1, step):
        it.execute_direct(f"FOR I={first} TO {min(first + step - 1, lines)}: PRINT I: NEXT")
    return [row.rstrip() for row in it.screen.lines()]


@pytest.mark.parametrize("lines", [3, 20, 30, 31, 40])
def test_the_screen_does_not_depend_on_when_it_was_looked_at(lines):
    """Printed text reaches the screen when the screen is looked at; a long run
    of lines is written as its last 16 on a cleared screen only when the run
    scrolls all that was there away.  A new line does not blank the rest of
    the row (Screen.put), so the X's to the right of short lines stay until
    scrolled off: one batch and one line at a time give the same screen.
    (Bugs: the screen not cleared before the last 16 lines; cleared when rows
    below the cursor were still on it.)"""
    assert _screen_after(lines, 1) == _screen_after(lines, lines)


@pytest.mark.parametrize("lines", [29, 30, 31, 32])
def test_all_16_rows_below_the_cursor_need_31_lines_to_scroll_away(lines):
    """From the top row over 16 rows of old text, 30 lines leave the 16th
    row's old blocks on the top row, past " 16"; 31 scroll everything away.
    (Bug: the run taken as scrolling all away one line too early.)"""
    one, each = _screen_after(lines, 1, True), _screen_after(lines, lines, True)
    assert one == each
    assert (len(one[0]) > 3) == (lines <= 30)          # old text past the number


def test_a_long_run_of_lines_over_old_rows():
    """20 lines printed from the top row over 15 rows of X's: 5 scrolls; the
    rows written over the old ones keep their X's past the number."""
    rows = _screen_after(20, 1)
    assert rows[0] == " 6 " + "X" * 17 and rows[9] == " 15 " + "X" * 16
    assert rows[10] == " 16" and rows[14] == " 20" and rows[15] == ""
    rows = _screen_after(40, 1)
    assert rows[0] == " 26" and rows[14] == " 40" and "X" not in "".join(rows)


# --- round 5 -----------------------------------------------------------------------------

def test_a_string_array_element_keeps_what_is_stored():
    """A$(n)= stores the string in the element (ch. 6), a made one taking its
    length of string space, a quoted constant none.  (Bug: the element not
    stored.)"""
    assert out('10 DIM A$(2): A$(1)="AB": A$(2)=A$(1)+"C": PRINT A$(1); A$(2); FRE("")\n') == \
        "ABABC 47 \n"


def test_else_followed_by_a_line_number_goes_there():
    """"IF ... THEN ... ELSE line": a line number after ELSE is a GOTO (ch. 4,
    IF-THEN-ELSE).  (Bug: the ELSE line ignored, the run falling into the next
    line.)"""
    assert out('10 IF 0 THEN PRINT "T" ELSE 30\n20 PRINT "X"\n30 PRINT "E"\n') == "E\n"
    assert out('10 IF 1 THEN PRINT "T" ELSE 30\n20 PRINT "X"\n30 PRINT "E"\n') == "T\nX\nE\n"


def test_next_of_an_outer_loop_ends_the_inner_one():
    """NEXT I with a FOR J inside still open ends the J loop: a later NEXT J is
    "NF -- NEXT without FOR" (Appendix B), and the J loop's 16 bytes are free
    again (Appendix A).  (Bug: the inner loop's entry left on the stack.)"""
    r = run("10 FOR I=1 TO 2: FOR J=1 TO 3: PRINT I;J;: NEXT I\n20 NEXT J\n")
    assert r.output == " 1  1  2  1 \n?NF ERROR IN 20\n"
    # after NEXT I went round, a plain NEXT is I's (the J loop is gone)
    assert out("10 FOR I=1 TO 3\n20 IF I=1 THEN FOR J=1 TO 9: NEXT I\n30 PRINT I;: NEXT\n") == \
        " 2  3 "
    assert out("10 M=0: I=0: J=0: M=MEM: FOR I=1 TO 2: FOR J=1 TO 3: NEXT I: PRINT M-MEM\n") \
        == " 0 \n"


def test_new_turns_the_error_trap_off():
    """NEW erases the program the ON ERROR GOTO belonged to: a later program's
    line of that number does not catch an error typed directly.  (Bug: the
    trap kept across NEW.)"""
    it = Interpreter()
    it.load_text("10 ON ERROR GOTO 100\n100 END\n")
    it.run()
    it.execute_direct("NEW")
    it.enter_line(100, 'PRINT "TRAPPED": RESUME NEXT')
    assert it.execute_direct("X=1/0").message == "?/0 ERROR"


def test_point_needs_both_coordinates():
    """POINT(x,y) takes two arguments (ch. 8), as SET and RESET do: one alone
    is the same error as SET's, not a Python error."""
    set_message = run("10 SET(5)\n").message
    assert set_message.endswith("ERROR IN 10")
    assert run("10 PRINT POINT(5)\n").message == set_message


def test_a_lines_trailing_blanks_are_not_kept():
    """A line is stored without the blanks after its last character (our
    choice: a program file's trailing whitespace is not program text): LIST
    shows none and MEM does not count them."""
    it = Interpreter()
    it.load_text("10 PRINT 1   \n")
    plain = Interpreter()
    plain.load_text("10 PRINT 1\n")
    assert it.listing() == plain.listing() == "10 PRINT 1\n"
    assert it.free_bytes() == plain.free_bytes()


# --- round 6 -----------------------------------------------------------------------------

@pytest.mark.parametrize("resume", ["RESUME", "RESUME 0"])
def test_resume_alone_runs_the_statement_in_error_again(resume):
    """RESUME (or RESUME 0) goes back to the statement that caused the error
    (ch. 4, RESUME): with A fixed by the handler, B=1/(A-1) now works.
    (Bug: a bare RESUME taken as RESUME to a line number.)"""
    src = f"10 ON ERROR GOTO 100\n20 A=A+1: B=1/(A-1): PRINT A;B: END\n100 A=5: {resume}\n"
    assert out(src) == " 5  .25 \n"


def test_print_using_ends_the_line_after_a_last_value_following_a_separator():
    """PRINT USING ends with a new line unless a separator is last (ch. 3):
    ``PRINT USING "##"; 5; 6`` ends its line.  (Bug: the ``;`` between the
    values left the line open.)"""
    assert out('10 PRINT USING "##"; 5; 6\n20 PRINT "X"\n') == " 5 6\nX\n"
    assert out('10 PRINT USING "##"; 5; 6;\n20 PRINT "X"\n') == " 5 6X\n"


def test_usr_code_sees_what_print_put_on_the_screen():
    """A USR routine reading video RAM (3C00H, Appendix D) finds PRINT's
    text there: the screen is brought up to date before the Z-80 code runs.
    LD A,(3C00H) / LD L,A / LD H,0 / JP 0A9AH returns the top-left character."""
    code = [0x3A, 0x00, 0x3C, 0x6F, 0x26, 0x00, 0xC3, 0x9A, 0x0A]
    pokes = ": ".join(f"POKE {20000 + i},{b}" for i, b in enumerate(code))
    r = run(f"10 {pokes}: POKE 16526,32: POKE 16527,78\n"
            '20 CLS: PRINT "A";: X=USR(0): PRINT X\n', host=open_host())
    assert r.output == f"A {ord('A')} \n"


def test_a_poke_into_video_ram_lands_on_what_print_put_there():
    """POKE into video RAM (3C00H-3FFFH, Appendix D) after PRINT overwrites the
    printed character: the screen is brought up to date before the POKE, so
    the printed text cannot land on it afterwards."""
    r = run('10 CLS: PRINT "AC";: POKE 15361,66: PRINT PEEK(15360); PEEK(15361)\n',
            host=open_host())
    assert r.output == f"AC {ord('A')}  {ord('B')} \n"
