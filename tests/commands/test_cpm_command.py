"""``mm5 cpm``: the budget a person waits for, the console encoding, the
ZEX selection message, the progress line."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from emu.cli import main

# LD C,2 / LD E,0E9H / CALL 5 / RET: BDOS 2 prints the byte E9H, then 0000h.
PRINT_E9 = bytes([0x0E, 0x02, 0x1E, 0xE9, 0xCD, 0x05, 0x00, 0xC9])
# JR $: never returns to CP/M.
FOREVER = bytes([0x18, 0xFE])


def test_byte_e9_on_an_ascii_console_is_escaped_not_a_traceback(tmp_path):
    program = tmp_path / "e9.com"
    program.write_bytes(PRINT_E9)
    env = dict(os.environ, PYTHONIOENCODING="ascii")
    result = subprocess.run([sys.executable, "-m", "emu", "cpm", str(program)],
                            capture_output=True, text=True, timeout=120, env=env)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    assert result.stdout.splitlines()[0] == "\\xe9"


def test_byte_e9_on_a_utf8_console_is_latin_1(tmp_path):
    program = tmp_path / "e9.com"
    program.write_bytes(PRINT_E9)
    env = dict(os.environ, PYTHONIOENCODING="utf-8")
    result = subprocess.run([sys.executable, "-m", "emu", "cpm", str(program)],
                            capture_output=True, text=True, timeout=120, env=env)
    assert result.returncode == 0 and result.stdout.splitlines()[0] == "\u00e9"


def test_default_budget_is_one_a_person_waits_for_and_says_how_to_raise_it(tmp_path, capsys):
    from emu.commands import cpm
    assert cpm.DEFAULT_MAX_TSTATES == 10**9     # ~9.4 emulated minutes, a minute or two here
    program = tmp_path / "loop.com"
    program.write_bytes(FOREVER)
    assert main(["cpm", str(program), "--max-tstates", "2000"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "budget of 2000 spent" in err and "raise it with --max-tstates" in err
    assert "4.7e+10" in err


def test_unknown_zex_test_points_to_zex_list(conformance, capsys):
    zexdoc = conformance / "zex" / "zexdoc.com"
    assert main(["cpm", str(zexdoc), "--zex-test", "bogus"]) == 2
    err = capsys.readouterr().err
    assert "--zex-test: no ZEX test named 'bogus'" in err and "--zex-list" in err
    assert "zex_tests()" not in err


def test_progress_line_only_on_a_terminal(tmp_path, capsys, monkeypatch):
    """Not a terminal (capsys): no progress; a terminal: a line that is wiped."""
    import io

    from emu import cpm as cpm_module
    from emu.common.progress import Progress

    program = tmp_path / "loop.com"
    program.write_bytes(FOREVER)
    assert main(["cpm", str(program), "--max-tstates", "30000"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("mm5 cpm: error: ") and "\r" not in err

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    screen = Terminal()
    monkeypatch.setattr(cpm_module, "PROGRESS_TSTATES", 10_000)
    harness = cpm_module.CpmHarness(FOREVER, io.StringIO())
    seen = []
    bar = Progress("mm5 cpm", 30_000, unit=" T", stream=screen)
    with pytest.raises(cpm_module.BudgetExceeded):
        harness.run(30_000, progress=lambda done, total: (seen.append(done),
                                                          bar.update(done)))
    bar.close()
    assert len(seen) >= 3 and seen[-1] >= 30_000
    assert "mm5 cpm: " in screen.getvalue() and screen.getvalue().endswith("\r")


def test_chunked_run_is_the_same_run(tmp_path):
    """The progress callback splits the run at instruction boundaries only:
    same output, same T-states as one uninterrupted run."""
    import io

    from emu import cpm as cpm_module
    program = bytes([0x06, 0x00,             # LD B,0
                     0x10, 0xFE,             # DJNZ $ (256 times)
                     0x0E, 0x02, 0x1E, 0x41, 0xCD, 0x05, 0x00,   # print 'A'
                     0xC9])
    one, two = io.StringIO(), io.StringIO()
    plain = cpm_module.CpmHarness(program, one).run(10**6)
    cpm_module_chunk = cpm_module.PROGRESS_TSTATES
    try:
        cpm_module.PROGRESS_TSTATES = 7
        chunked = cpm_module.CpmHarness(program, two).run(10**6, progress=lambda d, t: None)
    finally:
        cpm_module.PROGRESS_TSTATES = cpm_module_chunk
    assert (plain.stop, plain.tstates) == (chunked.stop, chunked.tstates)
    assert one.getvalue() == two.getvalue() == "A"


def test_jobs_runs_the_chosen_zex_tests_in_table_order(conformance, capsys):
    zexdoc = str(conformance / "zex" / "zexdoc.com")
    code = main(["cpm", zexdoc, "--jobs", "2", "--zex-test", "ld (nnnn),hl",
                 "--zex-test", "ld hl,(nnnn)"])
    out = capsys.readouterr().out.splitlines()
    assert code == 0
    assert [line.split(".")[0] for line in out[:2]] == ["ld (nnnn),hl", "ld hl,(nnnn)"]
    assert all(line.endswith("OK") for line in out[:2])
    assert out[2].startswith("2 of 2 OK; ") and out[2].endswith("2 at a time")


@pytest.mark.parametrize("argv, message", [
    (["--jobs", "0"], "--jobs/-j: '0': give a number of processes 1..64"),
    (["--jobs", "two"], "--jobs/-j: 'two'"),
    (["--jobs", "2", "--zex-test", "no such test"], "--zex-test: no ZEX test named 'no such test'"),
])
def test_jobs_bad_input_is_one_line(conformance, capsys, argv, message):
    zexdoc = str(conformance / "zex" / "zexdoc.com")
    try:
        code = main(["cpm", zexdoc, *argv])
    except SystemExit as exc:          # argparse's own usage errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
