"""emu.files.atomic_write: whole or not at all."""

from __future__ import annotations

import os

import pytest

from emu.errors import UserError
from emu.files import atomic_write, write_bytes


def test_a_failed_fill_leaves_the_old_file_and_no_temp(tmp_path):
    target = tmp_path / "out.bin"
    target.write_bytes(b"old")

    def fill(handle):
        handle.write(b"half")
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError):
        atomic_write(target, fill, binary=True)
    assert target.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["out.bin"]


def test_a_missing_folder_is_a_user_error_naming_the_file(tmp_path):
    target = tmp_path / "no" / "such" / "out.bin"
    with pytest.raises(UserError, match="out.bin: cannot write"):
        write_bytes(target, b"x")


def test_written_file_has_ordinary_permissions(tmp_path):
    target = tmp_path / "out.txt"
    atomic_write(target, lambda handle: handle.write("hello\n"))
    assert target.read_text() == "hello\n"
    mask = os.umask(0)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask
