"""Where the third-party conformance material lives.

``../shared/conformance`` beside the project root, or the folder named by the
environment variable ``MM5_CONFORMANCE``.  The material is read in place and
never copied into the project (see its README).
"""

from __future__ import annotations

import os
from pathlib import Path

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
