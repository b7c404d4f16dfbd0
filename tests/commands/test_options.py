"""emu/commands/_options.py: the shared option groups, their copies of the library's
choices, the parsers built without the emulator, and peripherals/machines.py behind them."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest

from emu.commands import _options
from emu.common.errors import UserError


def test_the_copied_choices_are_the_librarys():
    from emu.commands import disasm
    from emu.z80.cpu import DEFAULT_ENGINE, ENGINES
    from peripherals import machines
    from tools import objformats

    assert _options.ENGINES == ENGINES and _options.DEFAULT_ENGINE == DEFAULT_ENGINE
    assert _options.IMAGE_FORMATS == objformats.IMAGE_FORMATS
    assert _options.MACHINES == machines.MACHINES and _options.RAM_CHOICES == machines.RAM_CHOICES
    assert disasm.MAX_IMAGE_FILE_BYTES == objformats.MAX_IMAGE_FILE_BYTES


def test_building_the_parsers_imports_no_emulator():
    """run, trace, disasm, cpm, conformance: their parsers need emu.common only."""
    code = """
import argparse, importlib, json, sys
for name in ("run", "trace", "disasm", "cpm", "conformance"):
    module = importlib.import_module("emu.commands." + name)
    module.add_arguments(argparse.ArgumentParser())
heavy = sorted(m for m in sys.modules if m.split(".")[0] in ("peripherals", "tools")
               or m.startswith(("emu.z80", "emu.trs80", "emu.machine", "emu.debugger",
                                "emu.tracing", "emu.minimover", "emu.cpm")))
print(json.dumps(heavy))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == []


def test_run_and_trace_take_the_same_run_options():
    from emu.commands import run, trace

    def options(module):
        parser = argparse.ArgumentParser()
        module.add_arguments(parser)
        return [a.dest for a in parser._actions]

    run_options, trace_options = options(run), options(trace)
    assert trace_options[:len(run_options)] == run_options
    assert {"org", "entry", "sp", "format", "machine", "card", "engine", "vcd", "breaks",
            "until", "symbols"} <= set(run_options)


def _machine_args(argv):
    parser = argparse.ArgumentParser()
    _options.add_run_arguments(parser)
    return parser.parse_args(["x.bin"] + argv)


def test_machine_options_and_their_checks():
    from peripherals.machines import build_machine

    options = _options.machine_options(_machine_args(["--card", "2", "--card", "0B0H"]))
    assert options.machine == "bare" and options.cards == ["2", "0B0H"]
    with pytest.raises(UserError, match=r"^--card: only with --machine model1$"):
        build_machine(options, [], 0)
    for flag, name in (["--ei"], "--ei"), (["--screen"], "--screen"), (["--no-card"], "--no-card"), \
            (["--grip-closed"], "--grip-closed"), (["--ram", "4"], "--ram"):
        with pytest.raises(UserError, match=f"^{name}: only with --machine model1$"):
            build_machine(_options.machine_options(_machine_args(flag)), [], 0)
    with pytest.raises(UserError, match="--no-card and --card contradict"):
        build_machine(_options.machine_options(_machine_args(
            ["--machine", "model1", "--no-card", "--card", "1"])), [], 0x4200)


def test_model1_defaults_one_card_and_ram():
    from peripherals.machines import MachineOptions, build_machine

    machine = build_machine(MachineOptions("model1"), [(0x4200, b"\x76")], 0x4200)
    assert [card.base for card in machine.cards] == [0x98]
    assert machine.cpu.get_state()["pc"] == 0x4200
    two = build_machine(MachineOptions("model1", cards=["1", "2"], grip_closed=True), [], 0x4200)
    assert [card.base for card in two.cards] == [0x98, 0xB8]
    assert all(card.grip_switch for card in two.cards)
    assert build_machine(MachineOptions("model1", no_card=True), [], 0x4200).cards == []


def test_run_report_lists_port_writes_past_eight(tmp_path, capsys):
    """The text report shows 8 port writes, then '...'; JSON has them all."""
    from emu.cli import main

    # LD B,9 / loop: OUT (10H),A / DJNZ loop / HALT
    path = tmp_path / "outs.bin"
    path.write_bytes(bytes([0x06, 0x09, 0xD3, 0x10, 0x10, 0xFC, 0x76]))
    assert main(["run", str(path), "--org", "4200H"]) == 0
    text = capsys.readouterr().out
    line = next(line for line in text.splitlines() if "port writes:" in line)
    assert line.startswith("9 port writes: 10H<-") and line.endswith(" ...")
    assert line.count("<-") == 8
    assert main(["run", str(path), "--org", "4200H", "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["unclaimed_port_writes"]) == 9
