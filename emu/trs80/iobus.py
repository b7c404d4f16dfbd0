"""The Model I's I/O bus: ports decoded on A0-A7 only.

The Z-80 puts a full 16-bit address on the bus for IN and OUT (A8-A15 carry A
for IN A,(n)/OUT (n),A and B for the (C) forms), but the Model I and the
peripherals on its 40-pin expansion bus decode only A0-A7 (MAME's Model I I/O
map uses ``global_mask(0xff)``; xtrs passes the 8-bit port): so the bus keeps a
table of 256 ports.  A device claims the ports it answers with ``attach``; a
second claim of the same port is a configuration error.  An IN from a port
nobody claims reads FFH (the bus floats high; xtrs, sdltrs and MAME all read
FFH), and an OUT to one is recorded as (port, value, tstate) in
``unclaimed_writes`` so a user can see that a program wrote where nothing
listens.  T-states are the absolute T-states the CPU passes: the instruction's
start plus the offset of the I/O cycle inside it.

Each port's writer is resolved when a device attaches: the device's
``io_writer(port)`` if it offers one (a callable taking ``(port, value,
tstate)``, as io_write does; the MiniMover card gives each motor port its
latch), else its ``io_write``.  So an OUT costs one table look-up on the bus
and no decoding the device already did at attach time.
"""

from __future__ import annotations

from typing import Iterable, Protocol

from emu.common.errors import UserError

PORT_COUNT = 256
OPEN_BUS = 0xFF


class IODevice(Protocol):
    def io_read(self, port: int, tstate: int) -> int: ...
    def io_write(self, port: int, value: int, tstate: int) -> None: ...


def device_name(device: object) -> str:
    return getattr(device, "name", None) or type(device).__name__


class IOBus:
    """256 ports, each claimed by at most one device."""

    def __init__(self) -> None:
        self._devices: list[IODevice | None] = [None] * PORT_COUNT
        #: per port, what io_write calls (resolved at attach: _writer)
        self._writers = [self._unclaimed_write] * PORT_COUNT
        self.unclaimed_writes: list[tuple[int, int, int]] = []
        self.unclaimed_reads = 0
        #: When a list (a tracer sets it), every access is appended to it as
        #: (direction 'r' or 'w', 8-bit port, value, tstate); None costs nothing.
        self.traffic: list[tuple[str, int, int, int]] | None = None

    def attach(self, device: IODevice, ports: Iterable[int]) -> None:
        """Give ``device`` the 8-bit ``ports``; any port already claimed is an error."""
        ports = list(ports)
        for port in ports:
            if not (isinstance(port, int) and 0 <= port < PORT_COUNT):
                raise UserError(f"{device_name(device)}: port {port!r} is not an 8-bit port "
                                "(0-255); the Model I decodes A0-A7 only")
        for port in ports:
            holder = self._devices[port]
            if holder is not None:
                raise UserError(f"port {port:02X}H ({port}) is claimed by both "
                                f"{device_name(holder)} and {device_name(device)}")
        for port in ports:
            self._devices[port] = device
            self._writers[port] = self._writer(device, port)

    def detach(self, device: IODevice) -> None:
        self._devices = [None if holder is device else holder for holder in self._devices]
        self._writers = [self._unclaimed_write if holder is None else writer
                         for holder, writer in zip(self._devices, self._writers)]

    @staticmethod
    def _writer(device: IODevice, port: int):
        """What an OUT to ``port`` calls: the device's ``io_writer(port)`` if it
        has one, else its ``io_write``."""
        io_writer = getattr(device, "io_writer", None)
        return device.io_write if io_writer is None else io_writer(port)

    def _unclaimed_write(self, port: int, value: int, tstate: int) -> None:
        self.unclaimed_writes.append((port, value, tstate))

    def device_at(self, port: int) -> IODevice | None:
        return self._devices[port & 0xFF]

    def claimed_ports(self) -> dict[int, str]:
        return {port: device_name(holder) for port, holder in enumerate(self._devices)
                if holder is not None}

    # -- the Bus contract's I/O side (full 16-bit address in, A0-A7 decoded) ----------
    def io_read(self, port: int, tstate: int) -> int:
        device = self._devices[port & 0xFF]
        if device is None:
            self.unclaimed_reads += 1
            value = OPEN_BUS
        else:
            value = device.io_read(port & 0xFF, tstate) & 0xFF
        if self.traffic is not None:
            self.traffic.append(("r", port & 0xFF, value, tstate))
        return value

    def io_write(self, port: int, value: int, tstate: int) -> None:
        port &= 0xFF
        self._writers[port](port, value, tstate)
        if self.traffic is not None:
            self.traffic.append(("w", port, value, tstate))


class CassettePortFF:
    """Port FFH, minimal: the cassette output bits, the motor relay, the 32/64 mode.

    OUT FFH: bits 0-1 the cassette output level, bit 2 the cassette motor
    relay, bit 3 the 32-character mode.  IN FFH: bit 7 the cassette input
    latch (no tape is modelled, so it stays 0; any OUT to FFH resets it, as
    OUTSIG* does), bit 6 the inverted mode select (1 in 64-character mode),
    bits 5-0 read 1 (xtrs trs_io.c; MAME port_ff_r; the Model I tech manual).
    """

    name = "Model I cassette/video port FFH"
    PORT = 0xFF

    def __init__(self) -> None:
        self.cassette_level = 0
        self.cassette_motor = False
        self.wide_characters = False   # bit 3: 32 characters per line
        self.cassette_latch = False
        self.writes: list[tuple[int, int]] = []  # (value, tstate)

    def io_read(self, port: int, tstate: int) -> int:
        value = 0x3F if self.wide_characters else 0x7F
        return value | (0x80 if self.cassette_latch else 0)

    def io_write(self, port: int, value: int, tstate: int) -> None:
        self.cassette_level = value & 0x03
        self.cassette_motor = bool(value & 0x04)
        self.wide_characters = bool(value & 0x08)
        self.cassette_latch = False
        self.writes.append((value, tstate))
