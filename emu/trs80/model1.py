"""The TRS-80 Model I: the Z-80, its memory map, its I/O bus and its clock.

``Model1(ram_kb=16, expansion_interface=False, rom=None)`` composes

* ``cpu``: the Z-80 (emu.z80.cpu.Z80), attached to
* ``memory``: the Bus (memory_map.Model1Memory) -- the 64K map and, through
  ``memory.io``, the I/O bus;
* ``io``: the IOBus (iobus.py), with port FFH claimed by the Model I itself;
* ``scheduler``: the T-state event scheduler that drives everything that
  happens on its own, which on a Model I is only the Expansion Interface's
  25 ms heartbeat.

Time is the CPU's T-state count; nothing here reads the wall clock.  ``run``
runs the CPU up to the next scheduled event with ``cpu.run(until=...)``, fires
the events that are due and goes on, so a run is a pure function of the
program, the options and the inputs given to it (keys, the grip switch).

The heartbeat (EI only; off by default so that the arm's timing never depends
on it unless asked for): every 44,352 T-states (CLOCK_HZ / 40) the EI sets D7
of its interrupt latch, and /INT is asserted while the latch is set.  The CPU
is level-triggered and samples /INT at instruction boundaries, so the
interrupt is accepted (in IM 1: RST 38H) at the first boundary at or after the
tick's T-state where IFF1 allows it.  Reading 37E0H clears the latch and /INT
drops.  Ticks are scheduled at k * 44,352 from power-on, never from where the
CPU happened to stop, so they do not drift.
"""

from __future__ import annotations

import os

from emu.common.errors import UserError
from emu.machine import HALT_OPCODE, HALT_TSTATES, IOEvent, Machine
from emu.scheduler import EventScheduler
from emu.trs80.clock import CLOCK_HZ, HEARTBEAT_TSTATES
from emu.trs80.iobus import CassettePortFF, IOBus
from emu.trs80.memory_map import LATCH_HEARTBEAT, RAM_START, Model1Memory
from emu.z80.cpu import Z80

HEARTBEAT_EVENT = "EI heartbeat"
__all__ = ["Model1", "HALT_OPCODE", "HALT_TSTATES", "HEARTBEAT_EVENT"]


class Model1(Machine):
    """A TRS-80 Model I (Level II), optionally with the Expansion Interface.

    It implements the machine protocol of emu/machine.py (``bus`` is
    ``memory``, the Model I memory map)."""

    def __init__(self, ram_kb: int = 16, expansion_interface: bool = False,
                 rom: bytes | bytearray | str | os.PathLike | None = None,
                 heartbeat: bool | None = None, engine: str | None = None) -> None:

        self.io = IOBus()
        self.memory = Model1Memory(ram_kb, expansion_interface, rom, io=self.io)
        self.bus = self.memory
        self.cpu = Z80(self.memory, engine=engine)   # engine: emu.z80.cpu.ENGINES
        self.ram_kb = ram_kb
        self.expansion_interface = expansion_interface
        self.port_ff = CassettePortFF()
        self.io.attach(self.port_ff, [CassettePortFF.PORT])
        self.cards: list = []
        self.scheduler = EventScheduler()
        self.interrupt_latch = self.memory.interrupt_latch
        self.interrupt_latch.on_change = self._set_int_line
        #: (tstate, event) record of the machine's own happenings: heartbeat ticks
        #: and their acknowledgement by a read of 37E0H are visible through the latch.
        self.heartbeat_ticks: list[int] = []
        if heartbeat is None:
            heartbeat = expansion_interface
        if heartbeat and not expansion_interface:
            raise UserError("the 40 Hz heartbeat comes from the Expansion Interface: "
                            "it needs expansion_interface=True (--ei)")
        self.heartbeat = heartbeat
        if heartbeat:
            self.scheduler.schedule(self.cpu.tstates + HEARTBEAT_TSTATES, HEARTBEAT_EVENT,
                                    self._heartbeat_tick, period=HEARTBEAT_TSTATES)

    # -- wiring -------------------------------------------------------------------------
    @property
    def unclaimed_writes(self) -> list[tuple[int, int, int]]:
        """(port, value, tstate) of every OUT to a port no device claims."""
        return self.io.unclaimed_writes

    @property
    def keyboard(self):
        return self.memory.keyboard

    @property
    def clock_hz(self) -> float:
        return CLOCK_HZ

    def attach_card(self, card) -> None:
        """Put a MiniMover-5 card (or any device with ``ports()``) on the I/O bus."""
        self.io.attach(card, card.ports())
        self.cards.append(card)

    def _set_int_line(self, asserted: bool) -> None:
        self.cpu.int_line = asserted

    def _heartbeat_tick(self, tstate: int) -> None:
        self.heartbeat_ticks.append(tstate)
        self.interrupt_latch.raise_bits(LATCH_HEARTBEAT)

    # -- loading and running ------------------------------------------------------------
    def load(self, addr: int, data: bytes | bytearray) -> None:
        """Load bytes into RAM (or video RAM); outside it is a clear error."""
        self.memory.load(addr, data)

    def set_entry(self, pc: int, sp: int | None = None) -> None:
        """Start executing at ``pc``; ``sp`` defaults to the top of RAM (stack grows down)."""
        state = {"pc": pc & 0xFFFF, "halted": False}
        state["sp"] = (self.memory.ram_end if sp is None else sp) & 0xFFFF
        self.cpu.set_state(state)

    def render_screen(self, graphics_char: str = "#") -> str:
        """The screen as text: 16 lines of 64 (or, in 32-character mode, 32) characters."""
        return self.memory.render_screen(graphics_char, self.port_ff.wide_characters)

    def press_reset_button(self) -> None:
        """The reset button at the rear of the keyboard: an NMI on the Model I (MAME
        nmigate; xtrs trs_reset_button_interrupt), taken at the next instruction boundary."""
        self.cpu.nmi()

    # step, run_until, run_checked, run, run_to_trap, call, request_stop: emu/machine.py

    def writable(self, addr: int) -> bool:
        return self.memory.ram_end > addr >= RAM_START

    # -- the I/O event record -----------------------------------------------------------
    def record_io(self, on: bool = True) -> None:
        """Record every port access (the IOBus's ``traffic``); off costs nothing."""
        self.io.traffic = [] if on else None

    def take_io_events(self) -> list[IOEvent]:
        """The port accesses recorded since the last call (8-bit ports: A0-A7)."""
        traffic = self.io.traffic or []
        if self.io.traffic is not None:
            self.io.traffic = []
        return [IOEvent(*access) for access in traffic]

    # -- reporting ----------------------------------------------------------------------
    def describe(self) -> str:
        ei = "with Expansion Interface" if self.expansion_interface else "no Expansion Interface"
        return (f"TRS-80 Model I, {self.ram_kb}K RAM (4000H-{self.memory.ram_end - 1:04X}H), {ei}, "
                f"ROM {'loaded' if self.memory.rom_loaded else 'absent (reads FFH)'}")


__all__ = ["Model1", "HEARTBEAT_EVENT", "RAM_START"]
