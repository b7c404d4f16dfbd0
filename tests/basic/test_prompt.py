"""The ">" prompt (Command Mode, Reference Manual ch. 2) and its editor (ch. 9),
driven by scripted lines; and ``mm5 basic``'s streaming, INPUT and Ctrl-C."""

import io

from emu.basic.editor import edit_line
from emu.cli import main

from .helpers import session


def test_goto_typed_directly_runs_from_the_line_without_clear_and_stops():
    """"You can also use GOTO in the Command Mode: GOTO line number causes
    execution to begin at the specified line number, without an automatic
    CLEAR" (ch. 4): it ends at the program's end, it does not run again."""
    it, shown = session(["A=5", "GOTO 20"], '10 A=1\n20 PRINT A\n')
    assert shown == "READY\n>READY\n> 5 \nREADY\n>\n"


def test_the_statement_budget_is_per_command():
    """Each command has the budget to itself: once spent it does not answer
    every later command with BREAK."""
    it, shown = session(["RUN", "PRINT 7"], "10 GOTO 10\n", max_statements=50)
    assert "BREAK IN 10 (--max-statements 50 reached)" in shown
    assert shown.endswith("> 7 \nREADY\n>\n")


def test_input_typed_directly_is_illegal_direct():
    """"ID -- Illegal Direct: The use of INPUT as a direct command" (Appendix B)."""
    it, shown = session(["INPUT A"])
    assert shown == "READY\n>?ID ERROR\nREADY\n>\n"


def test_a_programs_input_reads_the_terminal():
    """Without --input a program's INPUT reads the same terminal as the prompt."""
    it, shown = session(["10 INPUT A", "20 PRINT A*2", "RUN", "21"])
    assert shown == "READY\n>>>? 21\n 42 \nREADY\n>\n"


def test_cont_after_stop_and_its_limits():
    """STOP: "The command CONT can then be used to re-start execution at the point
    where it left off. (If the program itself is altered during a break, CONT
    cannot be used.)"; "CN -- Can't Continue" (Appendix B)."""
    prog = '10 X=RND(10)\n15 STOP\n20 PRINT "ON";X\n'
    it, shown = session(["RUN", "X=99", "CONT", "CONT"], prog)
    assert "BREAK IN 15\nREADY\n>READY\n>ON 99 \nREADY\n>?CN ERROR\nREADY\n" in shown
    it, shown = session(["RUN", "25 REM", "CONT"], prog)
    assert shown.endswith(">?CN ERROR\nREADY\n>\n")
    it, shown = session(["RUN", "CONT"], "10 GOTO 10\n", max_statements=5)
    assert shown.count("BREAK IN 10") == 2     # after a BREAK (the budget) CONT goes on


def test_list_ranges():
    """"LIST 50 / LIST 50-150 / LIST 50- / LIST . / LIST -50" (ch. 2)."""
    prog = "".join(f"{n} REM {n}\n" for n in (10, 50, 100, 150, 200))
    for arg, lines in [("50", [50]), ("50-150", [50, 100, 150]), ("50-", [50, 100, 150, 200]),
                       ("-50", [10, 50]), ("", [10, 50, 100, 150, 200]), ("60", [])]:
        it, shown = session([f"LIST {arg}"], prog)
        assert shown == "READY\n>" + "".join(f"{n} REM {n}\n" for n in lines) + "READY\n>\n"
    it, shown = session(["LIST \u00b2", "LIST 5-X"], prog)
    assert shown.count("?SN ERROR") == 2


def test_delete_and_the_current_line():
    """"DELETE 5 ' erases line 5 (error if line 5 not used) / DELETE 11-18 /
    DELETE . ' deletes the current line (just entered or edited)" (ch. 2)."""
    prog = "".join(f"{n} REM\n" for n in (5, 11, 15, 18, 20))
    it, _ = session(["DELETE 11-18"], prog)
    assert sorted(it.lines) == [5, 20]
    it, shown = session(["DELETE 7"], prog)
    assert "?FC ERROR" in shown and len(it.lines) == 5
    it, _ = session(["30 PRINT", "DELETE ."], prog)
    assert 30 not in it.lines and len(it.lines) == 5


def test_auto_numbers_the_lines():
    """"AUTO 100,25 ' 100, 125, 150, ..." and "When AUTO brings up a line number
    which is already being used, an asterisk will appear" (ch. 2); an empty
    line stands for the BREAK key that ends it."""
    it, shown = session(["AUTO 100,25", "PRINT 1", "PRINT 2", "", "LIST"], "125 END\n")
    assert it.lines == {100: "PRINT 1", 125: "PRINT 2"}
    assert shown.startswith("READY\n>100 125*150 \nREADY\n")
    it, _ = session(["AUTO", "A=1", "B=2", ""])
    assert sorted(it.lines) == [10, 20]


def test_run_n_new_and_a_line_number_past_65529():
    """"RUN 100 ' execution begins at line 100" (ch. 2); "Line numbers allowed:
    0 to 65529" (Appendix A); NEW "Erases all program lines"."""
    it, shown = session(["RUN 20", "65530 PRINT", "NEW", "LIST"], '10 PRINT 1\n20 PRINT 2\n')
    assert shown == "READY\n> 2 \nREADY\n>?SN ERROR\nREADY\n>READY\n>READY\n>\n"


def test_edit_with_the_manuals_subcommands():
    """EDIT (ch. 9) on the manual's line 100: X and an insert at the end ("type :
    PRINT"DONE" at the end of the line"), then space over and I to make .5 into
    .25, then nC, nSc and nKc as the chapter does them."""
    line = "FOR I = 1 TO 10 STEP .5 : PRINT I,I[2,I[3 : NEXT"
    new, shown = edit_line(100, line, 'X : PRINT"DONE"')
    assert new == line + ' : PRINT"DONE"' and shown.startswith("100 FOR I")
    new, _ = edit_line(100, new, "22 I2{ESC}L")
    assert new.startswith("FOR I = 1 TO 10 STEP .25 :")
    new, shown = edit_line(100, new, "S:2 18D")      # the manual's 19D counts its blanks
    assert new == 'FOR I = 1 TO 10 STEP .25 : NEXT : PRINT"DONE"' and "!PRINT I" in shown
    new, _ = edit_line(100, new, "2S:2 HEND")
    assert new == "FOR I = 1 TO 10 STEP .25 : NEXT : END"
    new, _ = edit_line(100, new, "14 C5")
    assert new == "FOR I = 1 TO 15 STEP .25 : NEXT : END"
    new, _ = edit_line(100, new, "2S:INEXT I{ESC}")   # cursor before the 2nd colon, insert
    assert new == "FOR I = 1 TO 15 STEP .25 : NEXT NEXT I: END"
    new, shown = edit_line(100, "FOR I = 1 : NEXT I : END", "2K:D")
    assert new == " END" and shown == "100 !FOR I = 1 : NEXT I !!:!\n"
    assert edit_line(100, line, "5DQ") == (None, "100 !FOR I!\n")
    assert edit_line(100, line, "5DA")[0] == line
    assert edit_line(100, "AB", "9 XC{BS}{BS}")[0] == "A"


def test_edit_at_the_prompt():
    """"EDIT line-number ... If the line number is not in use, an FC error
    occurs" (ch. 9); the next line holds the keystrokes."""
    it, shown = session(["EDIT 10", "X:PRINT 2", "RUN", "EDIT 20"], "10 PRINT 1\n")
    assert it.lines[10] == "PRINT 1:PRINT 2" and " 1 \n 2 \n" in shown
    assert shown.endswith("?FC ERROR\nREADY\n>\n")


# --- mm5 basic -------------------------------------------------------------------------------

def test_ctrl_c_during_mm5_basic_keeps_the_output_and_exits_130(capsys, tmp_path, monkeypatch):
    """Ctrl-C (the BREAK key) during a run: what was printed stays, then one line,
    and the exit status is emu.common.errors.INTERRUPTED."""
    from emu.basic.interpreter import Interpreter as Interp
    from emu.common.errors import INTERRUPTED
    prog = tmp_path / "p.bas"
    prog.write_text('10 PRINT "A"\n20 PRINT "B";\n30 X=RND(1)\n')

    def interrupt(self, v):
        raise KeyboardInterrupt
    monkeypatch.setattr(Interp, "rnd", interrupt)
    assert main(["basic", str(prog)]) == INTERRUPTED
    captured = capsys.readouterr()
    assert captured.out == "A\nB\nBREAK IN 30\n" and captured.err == ""


def test_mm5_basic_without_input_reads_stdin(capsys, tmp_path, monkeypatch):
    """A program's INPUT reads the terminal when no --input is given."""
    prog = tmp_path / "p.bas"
    prog.write_text('10 INPUT "N"; N: PRINT N+1\n')
    monkeypatch.setattr("sys.stdin", io.StringIO("41\n"))
    assert main(["basic", str(prog)]) == 0
    assert capsys.readouterr().out == "N? 41\n 42 \n"


def test_a_typed_line_number_followed_by_a_non_ascii_digit():
    """Issue 24 #10: ``1² PRINT`` typed at the prompt raised ValueError; the line
    number is the ASCII digits (1), and ``²`` is then a syntax error when run."""
    it, shown = session(["1\u00b2 PRINT", "RUN", "\u00b2"])
    assert it.lines == {1: "\u00b2 PRINT"}
    assert shown == "READY\n>>?SN ERROR IN 1\nREADY\n>?SN ERROR\nREADY\n>\n"
