"""The instruction table's T-states against SingleStepTests (independent source).

For every encoding that has a file in ../shared/conformance/singlestep, each of
its tests must take exactly the table's count: ``tstates`` when a conditional
instruction's condition is false (or a block instruction finishes), and
``tstates_taken`` when it is true (or the block instruction repeats).  The
test's length in T-states is ``len(cycles)`` (conformance README).
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import pytest

from emu.conformance_data import conformance_dir
from emu.z80 import isa

FLAG_S, FLAG_Z, FLAG_PV, FLAG_C = 0x80, 0x40, 0x04, 0x01
CONDITION_TRUE = {
    "NZ": lambda f: not f & FLAG_Z, "Z": lambda f: bool(f & FLAG_Z),
    "NC": lambda f: not f & FLAG_C, "C": lambda f: bool(f & FLAG_C),
    "PO": lambda f: not f & FLAG_PV, "PE": lambda f: bool(f & FLAG_PV),
    "P": lambda f: not f & FLAG_S, "M": lambda f: bool(f & FLAG_S),
}


def _files():
    folder = conformance_dir()
    if folder is None:
        return ["<missing>"]
    return sorted(p.name for p in (folder / "singlestep").glob("*.json.gz"))


def _memory(state) -> bytearray:
    mem = bytearray(65536)
    for addr, value in state["ram"]:
        mem[addr] = value
    return mem


def _taken(enc: isa.Encoding, test, offset: int) -> bool:
    """Was the branch taken / did the block instruction repeat, in this test?"""
    initial, final = test["initial"], test["final"]
    if enc.mnemonic in isa.BLOCK.values():
        return final["pc"] == initial["pc"]  # a repeat sets PC back to the start
    if enc.mnemonic == "DJNZ":
        return (initial["b"] - 1) & 0xFF != 0
    cond = next((k for k in enc.operands if k in CONDITION_TRUE), None)
    assert cond is not None, f"{enc.describe()}: conditional without a condition"
    return CONDITION_TRUE[cond](initial["f"])


@pytest.mark.parametrize("name", _files())
def test_tstates_match_singlestep(conformance, name):
    tests = json.loads(gzip.decompress((Path(conformance) / "singlestep" / name).read_bytes()))
    first = tests[0]
    mem = _memory(first["initial"])
    pc = first["initial"]["pc"]
    decoded = isa.decode(mem, pc)
    prefix_t = 0
    if decoded.encoding is None:  # ignored DD/FD prefix: 4 T, then the opcode
        prefix_t = decoded.tstates
        decoded = isa.decode(mem, pc + 1)
    enc = decoded.encoding
    # the file name is the encoding's opcode bytes (dd_cb____06 = DD CB d 06)
    expected_key = bytes.fromhex(name.split(".")[0].replace("_", ""))
    got_key = (bytes([mem[pc]]) if prefix_t else b"") + enc.key
    assert got_key == expected_key, f"{name}: decoded {got_key.hex()} ({decoded.text})"
    mismatches = []
    for test in tests:
        taken = enc.tstates_taken is not None and _taken(enc, test, prefix_t)
        want = prefix_t + (enc.tstates_taken if taken else enc.tstates)
        if len(test["cycles"]) != want:
            mismatches.append(f"{test['name']}: table {want} T ({'taken' if taken else 'not taken'})"
                              f", SingleStepTests {len(test['cycles'])} T")
    assert not mismatches, f"{decoded.text}: " + "; ".join(mismatches[:5])


JUMPS = {"JP", "JR", "DJNZ", "CALL", "RET", "RETI", "RETN", "RST", "HALT"}


@pytest.mark.parametrize("name", _files())
def test_lengths_match_singlestep(conformance, name):
    """Where an instruction does not jump, PC advances by the table's length."""
    tests = json.loads(gzip.decompress((Path(conformance) / "singlestep" / name).read_bytes()))
    checked = 0
    for test in tests:
        mem = _memory(test["initial"])
        pc = test["initial"]["pc"]
        decoded = isa.decode(mem, pc)
        length = decoded.length
        enc = decoded.encoding
        if enc is None:  # ignored prefix: then the opcode after it
            decoded = isa.decode(mem, pc + 1)
            length += decoded.length
            enc = decoded.encoding
        if enc.mnemonic in JUMPS:
            continue
        if enc.mnemonic in isa.BLOCK.values() and test["final"]["pc"] == pc:
            continue  # repeating
        assert test["final"]["pc"] == (pc + length) & 0xFFFF, (
            f"{test['name']}: {decoded.text} is {length} bytes, SingleStepTests moved PC "
            f"by {(test['final']['pc'] - pc) & 0xFFFF}")
        checked += 1
    if enc.mnemonic not in JUMPS and enc.mnemonic not in isa.BLOCK.values():
        assert checked == len(tests)


def test_every_conformance_file_is_checked(conformance):
    """Guard: the parametrisation above really covers the whole folder."""
    assert len(_files()) == len(list((Path(conformance) / "singlestep").glob("*.json.gz"))) > 1500
