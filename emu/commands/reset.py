"""mm5 reset: ARMBASIC's @RESET on the emulated Model I."""

# start-up: this module imports the library inside its functions, so that
# `mm5 --help` and an argument error import no emulator (docs/architecture.md).

from emu.commands import _armbasic_cli as cli

NAME = "reset"
HELP = """ARMBASIC's @RESET (VII-D): the position registers to zero, all six motor currents off
(the arm can then be back-driven).  Runs asm/armbasic.asm's RESET on the emulated Model I.

example:  mm5 reset --before '@STEP 50,21,3'
"""


def add_arguments(parser) -> None:
    cli.add_common_arguments(parser)


def run(args) -> int:
    return cli.run_one(args, lambda session: session.reset())
