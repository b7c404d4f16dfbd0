"""``mm5 asm`` never writes over one of its own inputs (issue 24, fuzzing's two
data-loss findings): every file the assembly read -- the source and each file
it INCLUDEs, at any depth -- and the ``--compare`` reference are inputs; and a
``--compare`` mismatch is exit 1 whether or not outputs are written, as the
help says."""

from __future__ import annotations

import pytest

from emu.cli import main as mm5_main


@pytest.fixture
def project(tmp_path):
    (tmp_path / "defs.inc").write_text("PORT EQU 98H\n INCLUDE deeper.inc\n")
    (tmp_path / "deeper.inc").write_text("VAL EQU 5\n")
    (tmp_path / "a.asm").write_text(" INCLUDE defs.inc\n LD A,VAL\n OUT (PORT),A\n END\n")
    return tmp_path


@pytest.mark.parametrize("option", ["-o", "--listing", "--symbols"])
@pytest.mark.parametrize("victim", ["defs.inc", "deeper.inc"])
def test_an_output_over_an_included_file_is_refused(project, capsys, option, victim):
    target = project / victim
    before = target.read_bytes()
    argv = ["asm", str(project / "a.asm"), option, str(target)]
    if option != "-o":
        argv += ["-o", str(project / "a.bin")]
    assert mm5_main(argv) == 2
    err = capsys.readouterr().err
    assert f"is the same file as the input {target}" in err
    assert target.read_bytes() == before                      # not touched
    assert not (project / "a.bin").exists()                     # nor anything else written
    assert not [p for p in project.iterdir() if p.name.endswith(".tmp")]


def test_an_include_reached_through_a_hard_link_is_refused(project, capsys):
    import os

    os.link(project / "defs.inc", project / "alias.bin")
    before = (project / "defs.inc").read_bytes()
    assert mm5_main(["asm", str(project / "a.asm"), "-o", str(project / "alias.bin")]) == 2
    assert "same file as the input" in capsys.readouterr().err
    assert (project / "defs.inc").read_bytes() == before


def test_an_include_not_used_is_no_input(project, capsys):
    # a file that lies beside the source but is not INCLUDEd may be written
    (project / "other.inc").write_text("old\n")
    assert mm5_main(["asm", str(project / "a.asm"), "-o", str(project / "other.inc")]) == 0
    assert (project / "other.inc").read_bytes() == bytes([0x3E, 5, 0xD3, 0x98])


def test_compare_reference_is_never_the_output(project, capsys):
    ref = project / "r.bin"
    ref.write_bytes(b"\x00\x01\x02\x03")
    assert mm5_main(["asm", str(project / "a.asm"), "--compare", str(ref), "-o", str(ref)]) == 2
    assert "same file as the input" in capsys.readouterr().err
    assert ref.read_bytes() == b"\x00\x01\x02\x03"


@pytest.mark.parametrize("reference, code", [(bytes([0x3E, 5, 0xD3, 0x98]), 0),
                                             (bytes([0x3E, 5, 0xD3, 0x99]), 1)])
def test_compare_exit_code_is_the_same_with_outputs(project, capsys, reference, code):
    ref = project / "r.bin"
    ref.write_bytes(reference)
    out = project / "out.bin"
    assert mm5_main(["asm", str(project / "a.asm"), "--compare", str(ref)]) == code
    assert not out.exists()
    assert mm5_main(["asm", str(project / "a.asm"), "--compare", str(ref), "-o", str(out),
                     "--listing", str(project / "a.lst")]) == code
    # the outputs asked for are written whether or not the images agree
    assert out.read_bytes() == bytes([0x3E, 5, 0xD3, 0x98])
    assert (project / "a.lst").exists()
    report = capsys.readouterr().out
    assert ("identical" in report) == (code == 0)
