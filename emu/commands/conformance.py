"""``mm5 conformance``: run third-party conformance suites against the Z-80 core."""

from __future__ import annotations

import argparse
import sys

from emu.commands._options import add_engine_argument

# start-up: this module imports the library inside its functions, so that
# `mm5 --help` and an argument error import no emulator (docs/architecture.md).



NAME = "conformance"
HELP = """Run conformance suites on the Z-80 core, e.g. SingleStepTests files or folders:
  mm5 conformance singlestep ../shared/conformance/singlestep --max-failures 20"""


def _non_negative(text: str) -> int:
    try:
        value = int(text, 0)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0: {text!r}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="suite", metavar="SUITE", required=True)
    single = sub.add_parser(
        "singlestep",
        help="SingleStepTests per-opcode JSON files (.json or .json.gz) or folders of them",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "Run every test in the SingleStepTests files (a folder means every .json/.json.gz\n"
            "in it, sorted): one instruction per test, comparing registers, all flag bits, WZ,\n"
            "Q, P, EI, IFF1/2, IM, R, I, RAM, port traffic, T-states = len(cycles) and the\n"
            "T-state of each I/O access; with --cycles also every T-state's bus entry.\n"
            "Prints each failing test's differences and ends with\n"
            "'N passed, M failed'; exit status 0 iff nothing failed.\n\n"
            "Example: mm5 conformance singlestep ../shared/conformance/singlestep/ed_b2.json.gz"
        ),
    )
    single.add_argument("paths", nargs="+", metavar="PATH", help="test file or folder")
    single.add_argument("--cycles", action="store_true",
                        help="run on the cycle-level bus engine and check every test's 'cycles' "
                             "entry by entry (address, data where the test gives one, pins) too")
    single.add_argument("--quiet", "-q", action="store_true",
                        help="print only the final 'N passed, M failed' line")
    add_engine_argument(single)
    single.add_argument("--max-failures", type=_non_negative, default=None, metavar="N",
                        help="print at most N failing tests (all are still run and counted)")


def _run_singlestep(args) -> int:
    # start-up: the Z-80 core is imported only once a suite runs (mm5 --help)
    from emu.common.progress import Progress
    from emu.conformance_data import singlestep_results
    from emu.z80.singlestep import find_test_files, format_difference

    files = find_test_files(args.paths)  # bad paths fail before anything runs
    out = sys.stdout
    passed = failed = 0
    shown = 0
    limit = args.max_failures
    bar = Progress("mm5 conformance", len(files), unit=" files", quiet=args.quiet)
    for done, path in enumerate(files):
        bar.update(done, path.name)
        try:
            results = singlestep_results(path, args.engine, args.cycles)
        except BaseException:
            bar.close()
            raise
        for result in results:
            if result.passed:
                passed += 1
                continue
            failed += 1
            if args.quiet or (limit is not None and shown >= limit):
                continue
            shown += 1
            out.write(f"FAIL {path.name}: {result.name}\n")
            for difference in result.differences:
                out.write(f"    {format_difference(difference)}\n")
    bar.close()
    if not args.quiet and limit is not None and failed > shown:
        out.write(f"({failed - shown} more failing tests not shown)\n")
    out.write(f"{passed} passed, {failed} failed\n")
    out.flush()
    return 0 if failed == 0 else 1


def run(args) -> int:
    if args.suite == "singlestep":
        return _run_singlestep(args)
    raise AssertionError(f"unknown suite {args.suite!r}")  # argparse restricts the choice
