"""``mm5 run``: run a raw binary or a /CMD file until HALT (or its T-state budget)."""

from __future__ import annotations

# start-up: this module imports the library inside its functions, so that
# `mm5 --help` and an argument error import no emulator (docs/architecture.md).

import argparse
import json
import sys

from emu.tracing import (FLAG_NAMES, REGISTER_PAIRS, SHADOW_REGISTERS, WORD_REGISTERS,  # noqa: F401
                         flag_text, register_lines, screen_lines, where_text)
from emu.common.files import input_path, output_path
from emu.common.numbers import address_arg as parse_address, tstates_arg as parse_budget

NAME = "run"
HELP = """Run a raw binary (or a TRS-80 /CMD file) until HALT; print the final registers and T-states:
  mm5 run prog.bin --org 4200H --machine model1 --card 1 --json
  mm5 run driver.bin --org 7000H --symbols driver.sym --break ST7 --until 7100H

The run ends at HALT (exit 0), at --until (exit 0), when its T-state budget is
spent (the registers, then an error: exit 2, as mm5 trace), or on Ctrl-C (the
registers, exit 130).  Each --break prints the registers where it stops and
the run goes on.  The budget counts whole instructions: a HALT that ends past
it is a spent budget too."""

DEFAULT_MAX_TSTATES = 10**9
MACHINES = ("bare", "model1")
RAM_CHOICES = (4, 16, 48)




def add_engine_argument(parser: argparse.ArgumentParser) -> None:
    """--engine blocks|closures: which Z-80 engine runs the code (emu/z80/cpu.py ENGINES)."""
    from emu.z80.cpu import DEFAULT_ENGINE, ENGINES

    parser.add_argument("--engine", choices=ENGINES, default=None,
                        help=f"Z-80 engine (default {DEFAULT_ENGINE}); both are exact to the T-state")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", type=input_path, help="raw binary, Intel HEX file or /CMD load module")
    parser.add_argument("--org", type=parse_address, metavar="ADDR",
                        help="load address of a raw binary: 4200H, 0x4200, $4200 (hex) or 16896 (decimal)")
    parser.add_argument("--entry", type=parse_address, metavar="ADDR",
                        help="start address (default: --org, or the /CMD transfer address)")
    parser.add_argument("--sp", type=parse_address, metavar="ADDR",
                        help="initial SP (default: model1 the top of RAM; bare the CPU's power-on SP)")
    parser.add_argument("--format", choices=("auto", "raw", "hex", "cmd"), default="auto",
                        help="file format (auto: Intel HEX or /CMD when the content is one, "
                             "else a raw binary loaded at --org)")
    parser.add_argument("--max-tstates", type=parse_budget, default=DEFAULT_MAX_TSTATES, metavar="N",
                        help=f"T-state budget (default {DEFAULT_MAX_TSTATES:.0e}); spent = error")
    parser.add_argument("--quiet", action="store_true",
                        help="no progress line on stderr (it shows only when stderr is a terminal)")
    parser.add_argument("--machine", choices=MACHINES, default="bare",
                        help="bare: the CPU on 64K of flat RAM; model1: the TRS-80 Model I "
                             "with the MiniMover-5 card(s) (default bare)")
    parser.add_argument("--card", action="append", metavar="1|2|BASE",
                        help="model1: a MiniMover-5 card, 1 = J1 E1-E2 (ports 152-159), "
                             "2 = J1 E1-E3 (184-191), or a base port (decimal, or B8H / 0xB8); "
                             "repeatable; default one card at 1")
    parser.add_argument("--no-card", action="store_true", help="model1: no card at all")
    parser.add_argument("--ram", type=int, choices=RAM_CHOICES, default=None, metavar="K",
                        help="model1: RAM size 4, 16 or 48 K (48 needs --ei; default 16, or 48 with --ei)")
    parser.add_argument("--ei", action="store_true",
                        help="model1: fit the Expansion Interface (40 Hz heartbeat on /INT)")
    parser.add_argument("--rom", metavar="FILE", type=input_path,
                        help="model1: a 12K Level II ROM image (else FFH)")
    parser.add_argument("--grip-closed", action="store_true",
                        help="model1: the grip switch is closed (IN base+7 bit 7 reads 1)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    add_engine_argument(parser)
    parser.add_argument("--vcd", metavar="FILE.vcd", type=output_path,
                        help="run on the cycle-level engine and write the Z-80 bus pins "
                             "(A0-A15, D0-D7, /M1 /MREQ /IORQ /RD /WR /RFSH; one sample per "
                             "T-state, ns at the Model I clock) as a VCD for GTKWave / PulseView")
    parser.add_argument("--screen", action="store_true",
                        help="model1: show the 64x16 video screen (3C00H-3FFFH) at the end")
    add_debug_arguments(parser)


def add_debug_arguments(parser: argparse.ArgumentParser) -> None:
    """--break, --until, --symbols (run and trace)."""
    parser.add_argument("--break", dest="breaks", action="append", default=[],
                        metavar="ADDR|LABEL",
                        help="stop where PC reaches ADDR or LABEL, print the registers, go on "
                             "(repeatable)")
    parser.add_argument("--until", metavar="ADDR|LABEL",
                        help="end the run (exit 0) where PC reaches ADDR or LABEL")
    parser.add_argument("--symbols", metavar="FILE", type=input_path,
                        help="symbol file (NAME EQU value lines, as mm5 asm --symbols writes) "
                             "for labels in --break/--until and at the stops")



def bus_recorder(args):
    """A BusRecorder when ``--vcd`` was given (its path checked first), else None."""
    from emu.common.errors import UserError

    if not getattr(args, "vcd", None):
        return None
    if args.vcd != "-" and not args.vcd.lower().endswith(".vcd"):
        raise UserError(f"--vcd {args.vcd}: the file name must end in .vcd")
    from emu.z80.vcd import BusRecorder

    return BusRecorder()


def write_bus(args, recorder, end_tstate: int) -> None:
    """Write the --vcd file of a run that recorded the bus."""
    if recorder is None:
        return
    from emu.trs80.clock import CLOCK_HZ
    from emu.z80.vcd import write_bus_vcd

    write_bus_vcd(args.vcd, recorder, CLOCK_HZ, end_tstate=end_tstate)
    print(f"bus pins, {end_tstate - (recorder.first or 0)} T-states (VCD, ns) -> {args.vcd}",
          file=sys.stderr)


def load_program(args) -> tuple[list[tuple[int, bytes]], int]:
    """The (address, bytes) blocks to load and the entry address, or one clear error."""
    from emu.common.errors import UserError
    from tools.objformats import load_image

    image = load_image(args.file, args.format, args.org)
    entry = args.entry if args.entry is not None else (
        image.entry if image.format != "raw" else args.org)
    if entry is None:
        raise UserError(f"{args.file}: the {image.format.upper()} file has no start address: "
                        "give --entry")
    return image.blocks, entry


MODEL1_ONLY = (("--card", "card"), ("--ram", "ram"), ("--ei", "ei"), ("--rom", "rom"),
               ("--no-card", "no_card"), ("--grip-closed", "grip_closed"),
               ("--screen", "screen"))


def build_machine(args, blocks, entry):
    """The machine the options ask for, loaded and started at ``entry``."""
    from emu.common.errors import UserError
    from emu.machine import BareMachine

    if args.machine == "bare":
        given = [name for name, field in MODEL1_ONLY if getattr(args, field)]
        if given:
            raise UserError(f"{', '.join(given)}: only with --machine model1")
        from functools import partial

        from emu.z80.cpu import Z80
        machine = BareMachine(cpu_class=partial(Z80, engine=getattr(args, "engine", None)))
    else:
        machine = build_model1(args)
    for addr, data in blocks:
        machine.load(addr, data)
    machine.set_entry(entry, args.sp)
    return machine


def debug_targets(args):
    """(SourceMap, --break addresses, --until address or None), or one clear error."""
    from emu.debugger import SourceMap

    source = SourceMap.from_symbol_file(args.symbols) if args.symbols else SourceMap()
    breaks = [source.resolve(text, "--break") for text in args.breaks]
    until = None if args.until is None else source.resolve(args.until, "--until")
    return source, breaks, until


def build_model1(args):
    from emu.common.errors import UserError
    from emu.trs80.model1 import Model1
    from peripherals.minimover_card import MiniMoverCard, parse_card_spec

    ram = args.ram if args.ram is not None else (48 if args.ei else 16)
    machine = Model1(ram_kb=ram, expansion_interface=args.ei, rom=args.rom,
                     engine=getattr(args, "engine", None))
    if args.no_card and args.card:
        raise UserError("--no-card and --card contradict each other")
    specs = [] if args.no_card else (args.card or ["1"])
    for spec in specs:
        card = MiniMoverCard(parse_card_spec(spec))
        card.grip_switch = args.grip_closed
        machine.attach_card(card)
    return machine


def card_lines(card_state: dict) -> list[str]:
    from peripherals.minimover_card import winding_list

    where = (f"J1 {card_state['jumper']}" if card_state["jumper"] else "rewired")
    ports = card_state["ports"]
    head = f"card at {card_state['base']:02X}H ({where}, ports {ports[0]}-{ports[-1]}):"
    latches = " ".join(f"{name}={value:02X}H" for name, value in card_state["motor_latches"].items())
    windings = "; ".join(f"{name} {winding_list(mask)}"
                         for name, mask in card_state["windings_energised"].items())
    grip = "closed" if card_state["grip_switch_closed"] else "open"
    lines = [head, f"  latches {latches} aux-out={card_state['aux_output']:02X}H",
             f"  windings on: {windings}", f"  grip switch {grip}"]
    for anomaly in card_state["anomalies"][:5]:
        lines.append(f"  T={anomaly['tstate']}: {anomaly['description']}")
    if len(card_state["anomalies"]) > 5:
        lines.append(f"  ... {len(card_state['anomalies']) - 5} more patterns outside Table 16")
    return lines


def run(args) -> int:
    from emu.debugger import Debugger, interrupt_on_sigint
    from emu.common.errors import BudgetExceeded, UserError

    blocks, entry = load_program(args)
    source, breaks, until = debug_targets(args)
    recorder = bus_recorder(args)
    if recorder is not None and (breaks or until is not None):
        raise UserError("--vcd: not with --break/--until (the bus is recorded on the plain run)")
    machine = build_machine(args, blocks, entry)
    cpu = machine.cpu
    if recorder is not None:
        from emu.z80.cycles import CycleEngine
        machine.cycle_engine = CycleEngine(cpu, sink=recorder)
    start = cpu.tstates
    limit = start + args.max_tstates
    out = sys.stdout
    stops = []
    with interrupt_on_sigint(machine):
        if not breaks and until is None:
            reason = _plain_run(machine, limit, args)   # the plain, check-free loop
        else:
            debugger = Debugger(machine, source)
            for address in breaks:
                debugger.add_breakpoint("exec", address)
            while True:
                left = limit - cpu.tstates
                if left <= 0:
                    reason = "until"
                    break
                stop = (debugger.run(left) if until is None
                        else debugger.run_to(until, left))
                if stop.reason != "breakpoint":
                    reason = {"budget": "until", "reached": "reached"}.get(stop.reason,
                                                                           stop.reason)
                    break
                stops.append(stop)
                if not args.json:
                    out.write(f"-- break at {where_text(source, stop.pc)}, T={stop.tstates}: "
                              f"{stop.location['instruction']}\n")
                    for line in register_lines(stop.state):
                        out.write("   " + line + "\n")
    write_bus(args, recorder, cpu.tstates)
    state = cpu.get_state()
    spent = state["tstates"] - start
    late_halt = reason == "halt" and spent > args.max_tstates
    if late_halt:
        reason = "until"                    # the HALT ended past the budget
    stop_name = {"until": "budget", "reached": "until"}.get(reason, reason)
    report(args, machine, state, stop_name, stops, source)
    if stop_name == "budget":
        raise BudgetExceeded(budget_message(args.max_tstates, state, spent, late_halt,
                                            None if until is None else where_text(source, until)))
    if stop_name == "stopped":
        sys.stderr.write(f"mm5 run: interrupted at PC={state['pc']:04X}H after {spent} "
                         "T-states\n")
        return 130
    return 0


#: How far a run goes between two redraws of its progress line.  The run is
#: cut only at instruction boundaries the plain loop stops at anyway, so a
#: run with the line ends at the same T-state, in the same state, as one
#: without it.
PROGRESS_CHUNK_TSTATES = 20_000_000


def _plain_run(machine, limit: int, args) -> str:
    """machine.run_until(limit), with a progress line when stderr is a terminal."""
    from emu.common.progress import Progress

    cpu = machine.cpu
    start = cpu.tstates
    bar = Progress("mm5 run", limit - start, unit=" T", quiet=getattr(args, "quiet", False))
    if not bar.enabled:
        return machine.run_until(limit)
    with bar:
        while True:
            reason = machine.run_until(min(limit, cpu.tstates + PROGRESS_CHUNK_TSTATES))
            bar.update(cpu.tstates - start)
            if reason != "until" or cpu.tstates >= limit:
                return reason


def budget_message(budget: int, state: dict, spent: int, late_halt: bool,
                   until_text: str | None) -> str:
    """The one error line of a spent budget (run and trace say the same)."""
    if late_halt:
        return (f"T-state budget of {budget} spent: the HALT at "
                f"{(state['pc'] - 1) & 0xFFFF:04X}H ended after {spent} T-states; "
                "raise --max-tstates")
    goal = "HALT" if until_text is None else f"--until {until_text}"
    return (f"T-state budget of {budget} spent without reaching {goal} "
            f"(PC={state['pc']:04X}H after {spent} T-states); raise --max-tstates")


def report(args, machine, state: dict, stop: str, stops: list, source) -> None:
    """The end of a run: how it stopped, the registers, the cards, unclaimed writes."""
    if args.machine == "bare":
        cards = []
        unclaimed = [{"port": port & 0xFF, "address": port, "value": value, "tstate": tstate}
                     for port, value, tstate in machine.bus.io_writes]
    else:
        cards = [card.state() for card in machine.cards]
        unclaimed = [{"port": port, "value": value, "tstate": tstate}
                     for port, value, tstate in machine.unclaimed_writes]
    registers = {key: value for key, value in state.items() if key not in ("tstates",)}
    if args.json:
        result = {"machine": args.machine, "stop": stop, "tstates": state["tstates"],
                  "registers": registers, "cards": cards, "unclaimed_port_writes": unclaimed}
        if stops or args.breaks or args.until is not None:
            result["breaks"] = [s.as_dict() for s in stops]
        if args.screen:
            result["screen"] = machine.render_screen().split("\n")
        json.dump(result, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return
    out = sys.stdout
    pc = state["pc"]
    if stop == "halt":
        out.write(f"HALT executed at {(pc - 1) & 0xFFFF:04X}H (PC={pc:04X}H) "
                  f"after {state['tstates']} T-states\n")
    elif stop == "until":
        out.write(f"--until reached: PC={where_text(source, pc)} after {state['tstates']} "
                  "T-states\n")
    elif stop == "budget":
        out.write(f"T-state budget spent: PC={where_text(source, pc)} after "
                  f"{state['tstates']} T-states\n")
    else:
        out.write(f"interrupted: PC={where_text(source, pc)} after {state['tstates']} "
                  "T-states\n")
    for line in register_lines(state):
        out.write(line + "\n")
    for card_state in cards:
        for line in card_lines(card_state):
            out.write(line + "\n")
    if unclaimed:
        label = "port writes" if args.machine == "bare" else "writes to unclaimed ports"
        out.write(f"{len(unclaimed)} {label}:" + "".join(
            f" {w['port']:02X}H<-{w['value']:02X}H@T{w['tstate']}" for w in unclaimed[:8])
            + (" ..." if len(unclaimed) > 8 else "") + "\n")
    if args.screen:
        for line in screen_lines(machine):
            out.write(line + "\n")
