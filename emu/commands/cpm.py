"""``mm5 cpm``: run a CP/M .COM program (e.g. ZEXDOC) with the two BDOS print calls.

The CP/M console is a byte stream: a program may print bytes above 7FH (E9H
is 'é' in Latin-1).  They are written as Latin-1 characters, and where the
terminal's encoding has no such character (PYTHONIOENCODING=ascii) as a
``\\xe9`` escape, never a UnicodeEncodeError.
"""

from __future__ import annotations

import argparse
import sys

from emu.commands._options import add_engine_argument, add_max_tstates_argument, add_quiet_argument
from emu.common.files import input_path

# start-up: this module imports the library inside its functions, so that
# `mm5 --help` and an argument error import no emulator (docs/architecture.md).



NAME = "cpm"
HELP = """Run a CP/M .COM program at 0100h (BDOS 2 and 9 print), stream its output, end with the T-states:
  mm5 cpm ../shared/conformance/zex/prelim.com --max-tstates 100000000"""

#: The command's default budget: 1e9 T-states, about 9.4 minutes of emulated
#: time and a minute or two of host time -- what a person waits for.  A whole
#: ZEXDOC or ZEXALL needs about 4.7e10 (an hour or more): ask for it.
DEFAULT_MAX_TSTATES = 10**9
ZEX_FULL_RUN_TSTATES = 47_000_000_000


def _zex_item(text: str):
    return int(text) if text.isascii() and text.isdigit() else text


def _jobs_arg(text: str) -> int:
    from emu.common.numbers import parse_decimal

    try:
        value = parse_decimal(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from None
    if not 1 <= value <= 64:
        raise argparse.ArgumentTypeError(f"{text!r}: give a number of processes 1..64")
    return value


def _run_parallel(args, program: bytes, out) -> int:
    # start-up: the emulator is imported only once a run is asked for (mm5 --help)
    from emu.common.errors import UserError
    from emu.cpm import run_zex_tests_in_parallel, zex_indices, zex_summary

    try:
        indices = zex_indices(program, args.zex_test) if args.zex_test else None
    except UserError as exc:
        raise UserError(f"--zex-test: {exc} (mm5 cpm {args.file} --zex-list shows the table)") from None

    def show(result):
        out.write(result.line + "\n")
        out.flush()

    results = run_zex_tests_in_parallel(program, indices, jobs=args.jobs, engine=args.engine,
                                        max_tstates=args.max_tstates, on_result=show)
    out.write(zex_summary(results, args.jobs) + "\n")
    return 0 if all(result.ok for result in results) else 1


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE.com", type=input_path, help="the CP/M program")
    add_engine_argument(parser)
    add_max_tstates_argument(parser, DEFAULT_MAX_TSTATES,
                             help=f"T-state budget (default {DEFAULT_MAX_TSTATES:.0e}, about 9 "
                                  "minutes emulated; a whole ZEXDOC/ZEXALL needs about 4.7e10: "
                                  "give --max-tstates 1e11); 1e9 style accepted")
    parser.add_argument("--zex-test", action="append", type=_zex_item, metavar="NAME|INDEX",
                        help="ZEXDOC/ZEXALL only: run just this test (its printed name or 0-based "
                             "table index, see --zex-list); repeatable")
    parser.add_argument("--zex-list", action="store_true",
                        help="ZEXDOC/ZEXALL only: list the test table (index and name) and exit")
    parser.add_argument("--jobs", "-j", type=_jobs_arg, metavar="N",
                        help="ZEXDOC/ZEXALL only: run each test on its own machine, N worker "
                             "processes at a time (same lines as one whole run; --max-tstates "
                             "is then each test's budget)")
    add_quiet_argument(parser)


def _console(stream):
    """``stream`` set to escape what its encoding cannot write (see the docstring)."""
    reconfigure = getattr(stream, "reconfigure", None)
    if reconfigure is not None:
        try:
            reconfigure(errors="backslashreplace")
        except (ValueError, OSError):
            pass
    return stream


def run(args) -> int:
    # start-up: the emulator is imported only once a run is asked for (mm5 --help)
    from emu.common.errors import BudgetExceeded, UserError
    from emu.common.progress import Progress
    from emu.cpm import cpm_harness, load_com, zex_tests

    program = load_com(args.file)
    out = _console(sys.stdout)
    if args.zex_list:
        for index, name in enumerate(zex_tests(program)):
            out.write(f"{index:3d} {name}\n")
        return 0
    if args.jobs is not None:
        return _run_parallel(args, program, out)
    harness = cpm_harness(program, out, args.engine)
    if args.zex_test:
        try:
            harness.select_zex_tests(args.zex_test)
        except UserError as exc:
            raise UserError(f"--zex-test: {exc}"
                            + f" (mm5 cpm {args.file} --zex-list shows the table)") from None
    bar = Progress("mm5 cpm", args.max_tstates, unit=" T", quiet=args.quiet)
    try:
        result = harness.run(args.max_tstates, progress=bar.update if bar.enabled else None)
    except BudgetExceeded as exc:
        bar.close()
        if harness.output_chars:
            out.write("\n")
            out.flush()
        hint = (f"; raise it with --max-tstates (default {DEFAULT_MAX_TSTATES:.0e}; a whole "
                f"ZEXDOC or ZEXALL needs about {ZEX_FULL_RUN_TSTATES:.1e})")
        raise BudgetExceeded(f"{exc}{hint}") from None
    finally:
        bar.close()
    if harness.output_chars:
        out.write("\n")
    if result.stop == "halt":
        out.write(f"stopped: HALT at {result.pc:04X}h (not a CP/M exit)\n")
        out.write(f"{result.tstates} T-states\n")
        return 1
    out.write(f"{result.tstates} T-states\n")
    return 0
