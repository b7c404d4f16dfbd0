"""The ``mm5`` console script and ``python -m emu``.

Kept apart from :mod:`emu.cli` and importing almost nothing at the top, so that a
Ctrl-C which arrives while the command modules are still importing (the first
tenth of a second) is reported like one during a run -- one line, status 130
-- and not as a KeyboardInterrupt traceback.
"""

import sys

# The exit status of a Ctrl-C; emu.common.errors imports nothing, so the window
# before the guard below is in place stays a fraction of a millisecond.
from emu.common.errors import INTERRUPTED


def main(argv=None) -> int:
    try:
        # start-up: inside the Ctrl-C guard, so an early Ctrl-C is one line, not a traceback
        from emu.cli import main as cli_main
        return cli_main(argv)
    except KeyboardInterrupt:
        try:
            sys.stderr.write("mm5: interrupted\n")
        except (OSError, ValueError, KeyboardInterrupt):
            pass
        return INTERRUPTED
