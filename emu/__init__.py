"""MiniMover-5 on an emulated TRS-80 Model I.

The package is laid out like the machine, in wings that import only the
wings below them (docs/architecture.md; the contract is in pyproject.toml):

* ``emu.commands``, ``emu.ui``, ``emu.cli`` -- the faces: mm5's subcommands,
  the monitor and the lab;
* ``emu.minimover`` -- the MiniMover-5 / ARMBASIC application;
* ``emu.basic`` -- Level II BASIC (the arm reaches it only through a host);
* (the top-level ``peripherals`` and ``tools`` packages: the hardware on the
  I/O bus, and the assembler family);
* ``emu.debugger``, ``emu.tracing``, ``emu.cpm`` -- the debugger core, traces,
  CP/M for the exercisers;
* ``emu.trs80`` -- the Model I: memory map, I/O bus, clock; composes the CPU;
* ``emu.machine``, ``emu.scheduler`` -- the machine protocol every machine
  offers (load, run, call a routine, the I/O record), the bare 64K machine
  and the T-state event heap;
* ``emu.z80`` -- the Z-80 CPU; it knows nothing of the TRS-80 and reaches
  the world only through its bus interface (``emu.z80.bus``);
* ``emu.common`` -- errors, files written whole, number arguments, progress.

The public API is importable from here (docs/api.md)::

    from emu import Z80, Bus, FlatBus, BareMachine, Model1, assemble, disassemble
    from emu import StepRunner, Debugger, SourceMap, UserError

The names are imported on first use, so ``import emu`` stays cheap.
"""

__version__ = "0.1.0"

#: public name -> (module, attribute)
_EXPORTS = {
    "Z80": ("emu.z80.cpu", "Z80"),
    "Bus": ("emu.z80.bus", "Bus"),
    "FlatBus": ("emu.z80.bus", "FlatBus"),
    "Machine": ("emu.machine", "Machine"),
    "BareMachine": ("emu.machine", "BareMachine"),
    "IOEvent": ("emu.machine", "IOEvent"),
    "Model1": ("emu.trs80.model1", "Model1"),
    "CLOCK_HZ": ("emu.trs80.clock", "CLOCK_HZ"),
    "assemble": ("tools.assemble", "assemble_source"),
    "assemble_file": ("tools.assemble", "assemble_file"),
    "disassemble": ("emu.z80.disasm", "disassemble"),
    "disassemble_one": ("emu.z80.disasm", "disassemble_one"),
    "StepRunner": ("emu.minimover.armbasic", "StepRunner"),
    "StepCall": ("emu.minimover.armbasic", "StepCall"),
    "delay_to_cont": ("emu.minimover.armbasic", "delay_to_cont"),
    "MiniMoverCard": ("peripherals.minimover_card", "MiniMoverCard"),
    "MiniMoverArm": ("peripherals.arm", "MiniMoverArm"),
    "Debugger": ("emu.debugger", "Debugger"),
    "SourceMap": ("emu.debugger", "SourceMap"),
    "Breakpoint": ("emu.debugger", "Breakpoint"),
    "Stop": ("emu.debugger", "Stop"),
    "CpmHarness": ("emu.cpm", "CpmHarness"),
    "UserError": ("emu.common.errors", "UserError"),
    "BudgetExceeded": ("emu.common.errors", "BudgetExceeded"),
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name):
    try:
        module_name, attribute = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'emu' has no attribute {name!r}") from None
    import importlib  # start-up: `import emu` stays cheap; a name is imported on first use

    value = getattr(importlib.import_module(module_name), attribute)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
