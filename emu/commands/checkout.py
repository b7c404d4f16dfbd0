"""``mm5 checkout``: the interface check-out of Section II-C on the emulated Model I.

A thin face over :func:`emu.minimover.checkout.run_checkout` (which explains what is
run and why): parse the arm and the card, run, print each step.
"""

from __future__ import annotations

import argparse
import sys

# start-up: this module imports the library inside its functions, so that
# `mm5 --help` and an argument error import no emulator (docs/architecture.md).


NAME = "checkout"
HELP = """The interface check-out of Section II-C on the emulated Model I with the card:
  mm5 checkout            (arm 1: ports 152-159)      mm5 checkout --arm 2   (184-191)
  mm5 checkout --system   Section II-E through ARMBASIC: @SET on a scripted keyboard, @CLOSE
  mm5 checkout --system --grip-fault open|shorted     (II-E step 10's faults)"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--arm", type=int, choices=(1, 2), default=1,
                        help="the ports the check-out uses: 1 = 152-159 (J1 E1-E2), "
                             "2 = 184-191 (J1 E1-E3); default 1")
    parser.add_argument("--card", metavar="1|2|BASE",
                        help="where the emulated card really is (default: jumpered for --arm); "
                             "a mismatch shows what II-C looks like with the wrong jumper")
    parser.add_argument("--system", action="store_true",
                        help="run Section II-E (the system check-out) through ARMBASIC instead")
    parser.add_argument("--grip-fault", choices=("open", "shorted"), default=None,
                        help="with --system: fault the grip switch (II-E step 10)")


def run(args) -> int:
    from emu.minimover.checkout import run_checkout
    from peripherals.minimover_card import parse_card_spec

    if args.system:
        from emu.common.errors import UserError
        from emu.minimover.system_checkout import report, run_system_checkout
        if args.card is not None:
            raise UserError("--card: not with --system (ARMBASIC addresses the arm by @ARM)")
        check = run_system_checkout(args.arm, grip_fault=args.grip_fault)
        sys.stdout.write(report(check))
        return 0 if check.passed else 1
    if args.grip_fault is not None:
        from emu.common.errors import UserError
        raise UserError("--grip-fault: only with --system")

    base = parse_card_spec(args.card) if args.card is not None else None
    result = run_checkout(args.arm, base)
    out = sys.stdout
    out.write(f"MiniMover-5 interface check-out (Section II-C), arm {result.arm}: "
              f"ports {result.first_port}-{result.first_port + 7}; "
              f"card at {result.card_base}-{result.card_base + 7}\n")
    for step in result.steps:
        verdict = "" if step.number in (3, 5) else ("  OK" if step.ok else "  FAILED")
        out.write(f"({step.number}) {step.text}{verdict}\n")
        for line in step.details:
            out.write(f"      {line}\n")
    if result.unclaimed_writes:
        ports = sorted({port for port, _, _ in result.unclaimed_writes})
        out.write(f"no device answered the OUTs to port(s) {', '.join(map(str, ports))}: "
                  "is the card's jumper J1 where the check-out expects it (VI-B)?\n")
    out.write(f"check-out {'passed' if result.passed else 'FAILED'} "
              f"({result.tstates} T-states emulated)\n")
    return 0 if result.passed else 1
