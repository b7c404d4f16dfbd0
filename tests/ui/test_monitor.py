"""mm5 monitor, scripted (--commands FILE / stdin), as a user would drive it."""

from __future__ import annotations

import io
import os
import re
import signal
import threading

from emu.cli import main
from emu.minimover.armbasic import StepRunner
from emu.ui.monitor import Monitor, run_monitor
from emu.ui.session import Session


def transcript(session, text):
    out = io.StringIO()
    status = run_monitor(session, commands=io.StringIO(text), stdout=out)
    return status, out.getvalue()


def test_breakpoint_on_the_out_line_step_card_arm_and_stopwatch():
    reference = StepRunner().step(50, 21, 3)
    status, out = transcript(Session.for_step(50, [21, 3]), """\
# Figure 29: the first base step
break line 140
continue
step
card
cycles
arm
continue
stopwatch
cycles
""")
    assert status == 1                      # the last 'cycles' (after a run) is an error
    assert "breakpoint #1 exec 7F91H at 7F91H ST7+6 (line 140)" in out
    stops = [int(t) for t in re.findall(r"^breakpoint at .* T=(\d+)", out, re.M)]
    # the OUT starts 10 T before its strobe; the strobes are the runner's latch times
    latch = [reference.start_tstate + t for t, motor, _ in reference.latch_writes if motor == 0]
    assert stops == [latch[0] - 10, latch[1] - 10]
    assert "base         latch 05H  windings on: 1 and 3" in out
    assert "J1 base             +1 half-steps" in out
    assert f"{stops[1] - (stops[0] + 12)} T" in out          # stopwatch between the last two stops
    assert "=> 7F91H ST7+6    ED51     OUT (C),D" in out
    assert f"  T={latch[0]:<10} 0698 05 -w-i--" in out          # the strobe, as the card stamped it
    assert "error: no bus cycles" in out


def test_next_finish_until_watch_and_memory_edit():
    status, out = transcript(Session.for_step(50, [21, 3]), """\
step
watch {CONT}
watch [ARRAY+PHASE]
until ST5
finish
mem CONT 2
poke CONT 7 0
mem CONT 2
reset
next
regs
""")
    assert status == 0
    assert "watch 1: {CONT} = 007EH (126)" in out            # CONT for D = 50
    assert "reached at" in out and "ST5" in out
    assert "return at 7FE7H" in out                           # back in the stub: HALT next
    assert "7FBC  7E 00" in out and "7FBC  07 00" in out
    assert "step at 7FE7H" in out.split("(mm5) reset")[1]          # next runs CALL STEP to its end
    assert re.search(r"PC=7FE7\*", out)


def test_memory_port_tstate_breakpoints_and_delete():
    reference = StepRunner().step(50, 21, 3)
    shoulder = [t for t, motor, _ in reference.latch_writes if motor == 1][0]
    status, out = transcript(Session.for_step(50, [21, 3]), """\
break out 99H
break write MAX
break tstate 100000
breaks
continue
delete 2
continue
delete #1
continue
delete
breaks
""")
    assert status == 0
    assert "breakpoint #1 out port 99H" in out and "#2 write 7FE2H (MAX)" in out
    assert re.search(r"^watch at .*\[write 7FE2H=00H", out, re.M)     # LD (MAX),HL
    assert f"[out 99H=05H at T={reference.start_tstate + shoulder}" in out
    assert re.search(r"^tstate at .* T=1000\d\d", out, re.M)
    assert "deleted 1 breakpoint(s)" in out and out.rstrip().endswith("no breakpoints")


def test_errors_are_lines_and_the_status_says_so():
    status, out = transcript(Session.for_step(50, [21, 3]), "break NOWHERE\nfly\nmem\nclock\n")
    assert status == 1
    assert "error: 'NOWHERE': undefined symbol NOWHERE" in out
    assert "error: unknown command 'fly'" in out
    assert "T=0 (0.000 ms)" in out


def test_screen_and_a_source_file(tmp_path, capsys):
    source = tmp_path / "hello.asm"
    source.write_text(" ORG 4200H\nGO LD HL,MSG\n LD DE,3C40H\n LD BC,5\n LDIR\n HALT\n"
                      "MSG DEFM 'HELLO'\n END GO\n")
    commands = tmp_path / "cmds.txt"
    commands.write_text("dis GO 2\ncontinue\nscreen\nhistory\n")
    assert main(["monitor", str(source), "--commands", str(commands)]) == 0
    out = capsys.readouterr().out
    assert "GO:      LD HL,MSG" in out
    assert "halt at" in out
    assert "|HELLO" + " " * 59 + "|" in out.splitlines()[out.splitlines().index("+" + "-" * 64 + "+") + 2]
    assert "   2  continue" in out


def test_ctrl_c_stops_a_run_and_returns_to_the_prompt():
    out = io.StringIO()
    monitor = Monitor(Session.for_step(50, [30000]), stdin=io.StringIO(""), stdout=out)
    # Ctrl-C once the monitor's SIGINT handler is in place (the run is next or
    # under way; a stop asked before the run ends it at its first boundary),
    # not after a guessed delay: on a loaded machine a fixed timer could fire
    # before the handler and interrupt the test run itself.
    before = signal.getsignal(signal.SIGINT)
    done = threading.Event()

    def press_ctrl_c():
        while not done.is_set():
            if signal.getsignal(signal.SIGINT) is not before:
                os.kill(os.getpid(), signal.SIGINT)
                return
            done.wait(0.01)

    presser = threading.Thread(target=press_ctrl_c)
    presser.start()
    try:
        monitor.onecmd("continue")
    finally:
        done.set()
        presser.join()
    assert out.getvalue().startswith("stopped at ")
    monitor.onecmd("clock")
    assert "T=" in out.getvalue().splitlines()[-1]


def test_world_command(tmp_path, capsys):
    commands = tmp_path / "cmds.txt"
    commands.write_text("world\n")
    assert main(["monitor", "--step", "50", "1", "--box", "A=5,0,0.8,0.8,0.4",
                 "--commands", str(commands)]) == 0
    assert "  A: x 4.60..5.40 y -0.40..0.40 z 0.00..0.40 in" in capsys.readouterr().out


def test_bad_command_file_is_a_one_line_error(capsys):
    assert main(["monitor", "--step", "50", "21", "--commands", "/nonexistent/cmds"]) == 2
    assert "--commands /nonexistent/cmds: cannot read it" in capsys.readouterr().err


def test_commands_on_a_pipe():
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "emu", "monitor", "--step", "50", "1"],
                          input="until ST5\nclock\n", capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "(mm5) until ST5\nreached at " in done.stdout
    assert re.search(r"\(mm5\) clock\nT=\d+ \(\d+\.\d{3} ms\)", done.stdout)


def test_dis_around_pc_from_the_core():
    status, out = transcript(Session.for_step(50, [21, 3]), "until ST7\ndis\n")
    rows = out.split("(mm5) dis\n")[1].splitlines()[:12]
    assert len(rows) == 12 and rows[4].startswith("=>7F8B  56        ST7:     LD D,(HL)")
    assert rows[2].split()[2:4] == ["JR", "NC,ST7"] and rows[10].split()[2:4] == ["JR", "ST10"]
