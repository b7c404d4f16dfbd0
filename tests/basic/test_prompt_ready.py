"""Command Mode (Reference Manual ch. 2): what follows each typed line.  A
command's output, then READY on a line of its own; a command with a bad line
range is a syntax error ("SN -- Syntax Error", Appendix B), shown and followed
by READY; a stored line has no READY after it."""

import io

from emu.basic import Interpreter
from emu.basic.prompt import Prompt
from emu.minimover.basic_runner import repl

from .helpers import session


def test_llist_with_a_bad_range_is_a_syntax_error_then_ready():
    _, shown = session(["LLIST X", "LLIST 5-Y"], "10 REM\n")
    assert shown == "READY\n>?SN ERROR\nREADY\n>?SN ERROR\nREADY\n>\n"


def test_command_says_whether_ready_follows():
    """``Prompt.command`` is True when READY follows, False for a stored line
    (the Model I stores a numbered line silently, ch. 2), True again when the
    stored line is refused (its error message, then READY)."""
    prompt = Prompt(Interpreter(), lambda: None)
    assert prompt.command("10 PRINT 1") is False
    assert prompt.command("PRINT 1") is True
    assert prompt.command("65530 PRINT") is True


def test_edit_shows_the_line_then_ready_on_the_next_line():
    """EDIT (ch. 9): the edit's display ends with the ENTER that leaves it, and
    READY follows on the next line (no empty line between), after a change, a
    Q (cancel) or no keys at all."""
    _, shown = session(["EDIT 10", "X:PRINT 2", "LIST"], "10 PRINT 1\n")
    assert shown == "READY\n>10 PRINT 1:PRINT 2\nREADY\n>10 PRINT 1:PRINT 2\nREADY\n>\n"
    for keys in ("Q", ""):
        it, shown = session(["EDIT 10", keys], "10 PRINT 1\n")
        assert shown == "READY\n>10 \nREADY\n>\n" and it.lines == {10: "PRINT 1"}


def test_llist_is_followed_by_ready():
    """LLIST goes to the printer (ch. 10); the screen shows READY after it."""
    printer = []
    it = Interpreter(printer=printer)
    it.load_text("10 REM A\n20 REM B\n")
    stdout = io.StringIO()
    assert repl(it, io.StringIO("LLIST 20-\nPRINT 1\n"), stdout) == 0
    assert stdout.getvalue() == "READY\n>READY\n> 1 \nREADY\n>\n"
    assert printer == ["20 REM B\n"]


def test_auto_numbers_up_to_the_last_line_number_then_ready():
    """AUTO offers 65529, the last line number ("Line numbers allowed: 0 to
    65529", Appendix A); the next one would be past it, so AUTO ends there
    (our choice: the manual does not say) and READY follows."""
    it, shown = session(["AUTO 65529", "REM", "LIST"], "10 END\n")
    assert it.lines == {10: "END", 65529: "REM"}
    assert shown == "READY\n>65529 READY\n>10 END\n65529 REM\nREADY\n>\n"
    it, shown = session(["AUTO 65525,4", "A=1", "B=2", "C=3"])
    assert it.lines == {65525: "A=1", 65529: "B=2"}
    assert shown.startswith("READY\n>65525 65529 READY\n")


def test_list_makes_its_last_line_the_current_line():
    """``.`` is the last line listed (ch. 2: "LIST ." lists the current line):
    after LIST 50-150 it is 150, not the first or the program's last."""
    prog = "".join(f"{n} REM {n}\n" for n in (10, 50, 100, 150, 200))
    _, shown = session(["LIST 50-150", "LIST ."], prog)
    assert shown.endswith(">150 REM 150\nREADY\n>\n")
    it, _ = session(["LIST 100-", "DELETE ."], prog)
    assert sorted(it.lines) == [10, 50, 100, 150]


def test_an_empty_line_at_the_prompt_is_only_a_new_prompt():
    """ENTER on an empty line (or one of blanks) runs nothing: no READY, only
    the next >."""
    _, shown = session(["", "PRINT 1", "   "])
    assert shown == "READY\n>> 1 \nREADY\n>>\n"


def test_auto_stops_at_a_line_that_does_not_fit_with_its_error_then_ready():
    """A line AUTO takes that does not fit in memory is ?OM ERROR ("OM -- Out
    of Memory", Appendix B): AUTO ends there, READY follows, the lines before
    it are kept."""
    fits = "".join(f"{n} REM {'X' * 200}\n" for n in range(1, 75))
    it, shown = session(["AUTO 75", "REM " + "Y" * 150, "REM " + "Y" * 150, "PRINT 1"], fits)
    assert shown == "READY\n>75 85 ?OM ERROR\nREADY\n> 1 \nREADY\n>\n"
    assert 75 in it.lines and 85 not in it.lines


def test_edit_makes_its_line_the_current_line_even_unchanged():
    """``.`` is the line last "entered, edited, listed or in error" (ch. 2):
    after EDIT 10 left with Q or with no change, LIST . lists line 10."""
    for keys in ("Q", "", "2 "):
        _, shown = session(["LIST 20", "EDIT 10", keys, "LIST ."], "10 REM A\n20 REM B\n")
        assert shown.endswith(">10 REM A\nREADY\n>\n"), keys
