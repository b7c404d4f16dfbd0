"""Where the third-party conformance material lives.

``../shared/conformance`` beside the project root, or the folder named by the
environment variable ``MM5_CONFORMANCE``.  The material is read in place and
never copied into the project (see its README).
"""

from __future__ import annotations

import os
from functools import partial
from pathlib import Path

from emu.common.errors import UserError
from emu.z80.cpu import Z80
from emu.z80.singlestep import run_file

PROJECT_ROOT = Path(__file__).resolve().parent.parent


def conformance_dir() -> Path | None:
    """The conformance folder, or None when it cannot be found."""
    override = os.environ.get("MM5_CONFORMANCE")
    candidates = [Path(override)] if override else []
    candidates.append(PROJECT_ROOT.parent / "shared" / "conformance")
    for path in candidates:
        if path.is_dir():
            return path
    return None


def singlestep_results(path, engine: str | None = None, cycles: bool = False) -> list:
    """Every test of one SingleStepTests file run on the ``engine`` (emu/z80/singlestep.py
    ``run_file``; ``cycles``: on the cycle-level bus engine, each T-state checked).
    A file that holds no test is a UserError: "0 passed, 0 failed" would read as a pass."""
    results = run_file(path, partial(Z80, engine=engine), cycles=cycles)
    if not results:
        raise UserError(f"{path}: holds no tests (an empty list); nothing was checked")
    return results
