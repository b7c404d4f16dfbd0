"""mm5 close: ARMBASIC's @CLOSE on the emulated Model I."""

# start-up: this module imports the library inside its functions, so that
# `mm5 --help` and an argument error import no emulator (docs/architecture.md).

from emu.commands import _armbasic_cli as cli

NAME = "close"
HELP = """ARMBASIC's @CLOSE D (VII-B): close the hand until the grip switch closes.
Runs asm/armbasic.asm's CLOSE: one hand step per Table 17 STEP call, the grip switch
(IN base+7, D7) tested before each; BREAK (in --keys) gives up, as II-E step 10 says.

example:  mm5 close 50 --box A=5,0,0.8,0.8,0.4 --start 5,0,0.2,-90,0,1.2
          mm5 close --grip-fault open --keys BREAK@3000
"""


def add_arguments(parser) -> None:
    cli.add_delay_argument(parser)
    cli.add_keys_argument(parser, "keys held during @CLOSE (BREAK ends it)")
    cli.add_common_arguments(parser)


def run(args) -> int:
    from emu.minimover.keyscript import parse_key_script
    from emu.minimover.requests import close_request
    keys = None if args.keys is None else parse_key_script(args.keys)
    request = close_request(args.delay, keys=keys)
    return cli.run_one(args, lambda session: session.execute(request))
