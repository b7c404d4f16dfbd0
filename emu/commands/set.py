"""mm5 set: ARMBASIC's @SET (manual mode) on the emulated Model I."""

# start-up: this module imports the library inside its functions, so that
# `mm5 --help` and an argument error import no emulator (docs/architecture.md).

from emu.commands import _armbasic_cli as cli

NAME = "set"
HELP = """ARMBASIC's @SET D (VII-C): manual mode on a scripted keyboard until the 0 key.
Keys 1/Q base, 2/W shoulder, 3/E elbow, 4/R pitch, 5/T roll, 6/Y hand (II-E); several at
once move several joints; both keys of a joint cancel.  Runs asm/armbasic.asm's SET.

example:  mm5 set 50 --keys '1@0-500 2+3@100-300 0@600'
"""


def add_arguments(parser) -> None:
    cli.add_delay_argument(parser)
    cli.add_keys_argument(parser, "the keyboard script")
    cli.add_common_arguments(parser)


def run(args) -> int:
    from emu.minimover.keyscript import parse_key_script
    from emu.minimover.requests import set_request
    keys = None if args.keys is None else parse_key_script(args.keys)
    request = set_request(args.delay, keys=keys)
    return cli.run_one(args, lambda session: session.execute(request))
