"""The progress line: only on a terminal, never with --quiet, wiped at the end."""

import io

from emu.common.progress import Progress, wanted


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_not_a_terminal_or_quiet_means_no_line():
    plain = io.StringIO()
    with Progress("x", 10, stream=plain) as bar:
        bar.update(5)
    assert plain.getvalue() == "" and not wanted(plain)
    screen = Terminal()
    with Progress("x", 10, stream=screen, quiet=True) as bar:
        bar.update(5)
    assert screen.getvalue() == "" and not wanted(screen, quiet=True) and wanted(screen)


def test_terminal_line_is_drawn_and_wiped():
    screen = Terminal()
    with Progress("mm5 timing", 4, unit=" measurements", stream=screen) as bar:
        bar.update(4)
    text = screen.getvalue()
    assert text.startswith("\rmm5 timing: 4/4 measurements (100%)")
    assert text.endswith("\r") and text.rstrip("\r ").endswith("(100%)")


def test_big_counts_are_short():
    screen = Terminal()
    bar = Progress("mm5 cpm", 10**9, unit=" T", stream=screen)
    bar.update(5 * 10**8)
    assert "5e+08/1e+09 T (50%)" in screen.getvalue()
