"""mm5 read: ARMBASIC's @READ on the emulated Model I."""

# start-up: this module imports the library inside its functions, so that
# `mm5 --help` and an argument error import no emulator (docs/architecture.md).

from emu.commands import _armbasic_cli as cli

NAME = "read"
HELP = """ARMBASIC's @READ (VII-D): the six position registers (steps commanded to J1..J6).
Runs asm/armbasic.asm's READ; give the commands that moved the arm with --before.

example:  mm5 read --before '@STEP 50,21,3' --before '@SET 50 1@0-300 0@400'
"""


def add_arguments(parser) -> None:
    cli.add_common_arguments(parser)


def run(args) -> int:
    return cli.run_one(args, lambda session: session.read())
