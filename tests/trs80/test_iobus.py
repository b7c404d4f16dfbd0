"""The I/O bus (issue 5 point 2): A0-A7 decoding, claims, FFH from unclaimed ports,
unclaimed OUTs recorded with their T-state, port FF minimal."""

import pytest

from emu.common.errors import UserError
from emu.trs80.iobus import CassettePortFF, IOBus


class Recorder:
    name = "recorder"

    def __init__(self, value=0x42):
        self.value = value
        self.reads, self.writes = [], []

    def io_read(self, port, tstate):
        self.reads.append((port, tstate))
        return self.value

    def io_write(self, port, value, tstate):
        self.writes.append((port, value, tstate))


def test_ports_decode_on_a0_a7_only():
    bus, device = IOBus(), Recorder()
    bus.attach(device, [0x98])
    bus.io_write(0x1298, 0x0A, 100)   # OUT (C),r with B=12H: A8-A15 ignored
    bus.io_write(0xFF98, 0x05, 200)
    assert bus.io_read(0xAB98, 300) == 0x42
    assert device.writes == [(0x98, 0x0A, 100), (0x98, 0x05, 200)]
    assert device.reads == [(0x98, 300)]
    assert bus.unclaimed_writes == []


def test_unclaimed_in_reads_ff_and_unclaimed_out_is_recorded():
    bus = IOBus()
    assert bus.io_read(0x0010, 5) == 0xFF
    bus.io_write(0x34C8, 0x09, 1234)
    bus.io_write(0x00C9, 0x01, 1246)
    assert bus.unclaimed_writes == [(0xC8, 0x09, 1234), (0xC9, 0x01, 1246)]


def test_a_port_claimed_twice_is_a_clear_error():
    bus = IOBus()
    bus.attach(Recorder(), [0x98, 0x99])
    with pytest.raises(UserError, match=r"port 99H \(153\) is claimed by both"):
        bus.attach(Recorder(), [0x99, 0x9A])
    assert bus.device_at(0x9A) is None, "a failed attach must claim nothing"


def test_ports_outside_0_255_are_refused():
    with pytest.raises(UserError, match="not an 8-bit port"):
        IOBus().attach(Recorder(), [0x100])


def test_port_ff_minimal():
    port = CassettePortFF()
    assert port.io_read(0xFF, 0) == 0x7F          # 64-char mode, no cassette data
    port.io_write(0xFF, 0x0C, 10)                 # motor on, 32-char mode
    assert port.cassette_motor and port.wide_characters
    assert port.io_read(0xFF, 20) == 0x3F         # bit 6 = inverted mode select
    port.cassette_latch = True
    assert port.io_read(0xFF, 30) & 0x80
    port.io_write(0xFF, 0x00, 40)                 # OUTSIG* resets the input latch
    assert port.io_read(0xFF, 50) == 0x7F


def test_a_device_may_resolve_its_port_writers_at_attach():
    """``io_writer(port)`` is asked once per port when the device attaches; OUTs
    then go to what it returned, traffic is still recorded, and a detached
    port is unclaimed again."""

    class PerPort(Recorder):
        def __init__(self):
            super().__init__()
            self.asked = []

        def io_writer(self, port):
            self.asked.append(port)
            if port == 0x99:
                return lambda p, value, tstate: self.writes.append(("latch", p, value, tstate))
            return self.io_write

    bus, device = IOBus(), PerPort()
    bus.attach(device, [0x98, 0x99])
    bus.traffic = []
    bus.io_write(0x1299, 0x0A, 100)
    bus.io_write(0x0098, 0x05, 200)
    assert device.asked == [0x98, 0x99]
    assert device.writes == [("latch", 0x99, 0x0A, 100), (0x98, 0x05, 200)]
    assert bus.traffic == [("w", 0x99, 0x0A, 100), ("w", 0x98, 0x05, 200)]
    bus.detach(device)
    bus.io_write(0x0099, 0x01, 300)
    assert bus.unclaimed_writes == [(0x99, 0x01, 300)] and len(device.writes) == 2


def test_the_model1_memory_map_hands_port_accesses_to_its_io_bus():
    from emu.trs80.memory_map import Model1Memory
    memory = Model1Memory()
    device = Recorder(0x5A)
    memory.io.attach(device, [0x98])
    memory.io_write(0x0198, 0x07, 10)
    assert memory.io_read(0x0098, 20) == 0x5A
    assert device.writes == [(0x98, 0x07, 10)] and device.reads == [(0x98, 20)]
