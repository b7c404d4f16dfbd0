"""The Model I memory map (issue 5 point 1) against trs80-model1-notes.md section 1."""

from pathlib import Path

import pytest

from emu.common.errors import UserError
from emu.trs80.memory_map import LATCH_HEARTBEAT, RAM_START, ROM_SIZE, Model1Memory, check_ram_size
from emu.trs80.video import render_text


def cpu_write(bus, addr, value):
    """Store as the CPU does under the Bus contract: direct in write_floor..write_ceiling."""
    if bus.write_floor <= addr < bus.write_ceiling:
        bus.memory[addr] = value
    else:
        bus.write(addr, value)


def cpu_read(bus, addr):
    """A data read as the CPU does it under the Bus contract."""
    if bus.read_hook_lo <= addr < bus.read_hook_hi:
        return bus.read(addr)
    return bus.memory[addr]


@pytest.mark.parametrize("ram_kb, expansion_interface, top", [
    (4, False, 0x4FFF), (16, False, 0x7FFF), (48, True, 0xFFFF), (4, True, 0x4FFF),
])
def test_ram_spans_4000_to_its_size_and_above_reads_ff(ram_kb, expansion_interface, top):
    bus = Model1Memory(ram_kb, expansion_interface)
    assert bus.ram_end - RAM_START == ram_kb * 1024
    for addr in (RAM_START, top):
        cpu_write(bus, addr, 0x5A)
        assert cpu_read(bus, addr) == 0x5A, f"RAM at {addr:04X}H did not hold a write"
    if top < 0xFFFF:
        for addr in (top + 1, 0xFFFF):
            cpu_write(bus, addr, 0x12)
            assert cpu_read(bus, addr) == 0xFF, f"{addr:04X}H above {ram_kb}K RAM is not open bus"


@pytest.mark.parametrize("ram_kb, ei", [(0, False), (8, False), (32, True), (64, True), (48, False)])
def test_ram_sizes_not_offered_are_one_clear_error(ram_kb, ei):
    with pytest.raises(UserError) as info:
        Model1Memory(ram_kb, ei)
    assert f"{ram_kb}K" in str(info.value) and "\n" not in str(info.value)


def test_48k_needs_the_expansion_interface_and_says_so():
    with pytest.raises(UserError, match="Expansion Interface"):
        check_ram_size(48, False)


def test_write_window_is_ram_so_other_writes_go_through_write():
    # The CPU stores directly into RAM only (4000H to the top of RAM); ROM,
    # video RAM, the EI registers and the space above a 4K/16K RAM are decoded
    # by write() (so above RAM stays FFH and ignored_writes counts them).
    for ram_kb, ei, ceiling in ((48, True, 0x10000), (16, False, 0x8000), (4, False, 0x5000)):
        bus = Model1Memory(ram_kb, ei)
        assert (bus.write_floor, bus.write_ceiling) == (0x4000, ceiling)


@pytest.mark.parametrize("engine", ["blocks", "closures"])
def test_cpu_writes_above_16k_ram_are_ignored_and_counted(engine):
    # LD HL,7FFFH ; LD (HL),12H ; INC HL ; LD (HL),34H ; LD SP,8001H ; PUSH HL ; HALT
    from emu.trs80.model1 import Model1
    machine = Model1(ram_kb=16, engine=engine)
    machine.load(0x4200, bytes([0x21, 0xFF, 0x7F, 0x36, 0x12, 0x23, 0x36, 0x34,
                                0x31, 0x01, 0x80, 0xE5, 0x76]))
    machine.set_entry(0x4200)
    assert machine.run(1000) == "halt"
    memory = machine.memory.memory
    # 7FFFH (RAM) took 12H, then PUSH HL's low byte (00H); 8000H (LD (HL) and
    # PUSH HL's high byte, the fast path's window straddling the top) stayed FFH
    assert memory[0x7FFF] == 0x00 and memory[0x8000] == 0xFF
    assert machine.memory.ignored_writes == 2


def test_rom_without_image_reads_ff_and_ignores_writes():
    bus = Model1Memory()
    assert set(bus.memory[0x0000:0x3000]) == {0xFF}
    cpu_write(bus, 0x0000, 0x00)
    cpu_write(bus, 0x2FFF, 0x00)
    assert bus.memory[0x0000] == 0xFF and bus.memory[0x2FFF] == 0xFF


def test_rom_image_is_loaded_and_read_only(tmp_path):
    image = bytes((i * 7 + 3) & 0xFF for i in range(ROM_SIZE))
    path = tmp_path / "level2.rom"
    path.write_bytes(image)
    for rom in (image, str(path), path):
        bus = Model1Memory(rom=rom)
        assert bytes(bus.memory[0:0x3000]) == image
        cpu_write(bus, 0x1234, image[0x1234] ^ 0xFF)
        assert bus.memory[0x1234] == image[0x1234]


def test_rom_image_wrong_size_or_unreadable_is_one_clear_error(tmp_path):
    short = tmp_path / "short.rom"
    short.write_bytes(b"\x00" * 4096)
    with pytest.raises(UserError, match=r"short\.rom.*4096 bytes.*12288"):
        Model1Memory(rom=short)
    with pytest.raises(UserError, match=r"missing\.rom: cannot read"):
        Model1Memory(rom=tmp_path / "missing.rom")
    with pytest.raises(UserError, match="more than 12288"):
        Model1Memory(rom=b"\x00" * (ROM_SIZE + 1))
    with pytest.raises(UserError, match="cannot read"):
        Model1Memory(rom=tmp_path)   # a folder is not an image


def test_unused_3000_37df_reads_ff_and_ignores_writes():
    for ei in (False, True):
        bus = Model1Memory(16, ei)
        for addr in (0x3000, 0x37DF):
            cpu_write(bus, addr, 0)
            assert cpu_read(bus, addr) == 0xFF


def test_ei_registers_absent_without_the_expansion_interface():
    bus = Model1Memory(16, expansion_interface=False)
    assert bus.read_hook_lo == bus.read_hook_hi, "no hooked range without the EI"
    bus.interrupt_latch.raise_bits(LATCH_HEARTBEAT)
    assert cpu_read(bus, 0x37E0) == 0xFF


def test_ei_interrupt_latch_reads_bit7_and_the_read_clears_it():
    bus = Model1Memory(16, expansion_interface=True)
    assert bus.read_hook_lo <= 0x37E0 and 0x37EF < bus.read_hook_hi
    levels = []
    bus.interrupt_latch.on_change = levels.append
    assert cpu_read(bus, 0x37E0) == 0x00
    bus.interrupt_latch.raise_bits(LATCH_HEARTBEAT)
    assert levels == [True]
    assert cpu_read(bus, 0x37E0) == 0x80
    assert levels == [True, False], "/INT must drop when 37E0H is read"
    assert cpu_read(bus, 0x37E0) == 0x00, "the read must have reset the latch"
    # 37E1-37E3 are the same latch (A0-A1 not decoded).
    bus.interrupt_latch.raise_bits(LATCH_HEARTBEAT)
    assert cpu_read(bus, 0x37E3) == 0x80


def test_ei_register_writes_are_kept_not_stored_in_memory():
    bus = Model1Memory(16, expansion_interface=True)
    cpu_write(bus, 0x37E0, 0x01)   # drive select
    assert bus.ei_register_writes == {0x37E0: 0x01}
    assert bus.memory[0x37E0] == 0xFF


def test_keyboard_is_read_only():
    bus = Model1Memory()
    cpu_write(bus, 0x3801, 0xAA)
    assert bus.memory[0x3801] == 0x00


def test_video_ram_and_render_text_64_by_16():
    bus = Model1Memory()
    text = "MINIMOVER-5 READY"
    for i, ch in enumerate(text):
        cpu_write(bus, 0x3C00 + 64 * 2 + 5 + i, ord(ch))
    cpu_write(bus, 0x3FFF, ord("Z"))
    screen = render_text(bus.memory).split("\n")
    assert len(screen) == 16 and all(len(line) == 64 for line in screen)
    assert screen[2][5:5 + len(text)] == text
    assert screen[15][63] == "Z"
    assert screen[0] == " " * 64
    cpu_write(bus, 0x3C00, 0x01)           # code 01H shows as 'A' on a Model I
    cpu_write(bus, 0x3C01, 0xBF)           # all six graphics pixels
    cpu_write(bus, 0x3C02, 0x80)           # no pixel
    assert render_text(bus.memory)[:3] == "A# "


def test_load_into_ram_and_refuse_outside(tmp_path):
    bus = Model1Memory(16)
    bus.load(0x4000, b"\x3E\x01")
    assert bus.memory[0x4000:0x4002] == b"\x3E\x01"
    bus.load(0x3FFE, b"\x41\x42\x43")     # video RAM runs into RAM: contiguous
    with pytest.raises(UserError, match="not inside RAM"):
        bus.load(0x7FFF, b"\x00\x00")
    with pytest.raises(UserError, match="not inside RAM"):
        bus.load(0x0000, b"\x00")
