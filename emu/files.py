"""Files the tools write -- binaries, listings, traces, records, plots -- are
written whole or not at all.

``atomic_write`` fills a temporary file in the target's own folder and then
renames it over the target (``os.replace`` is atomic on one file system), so
an interrupted or failed write leaves the old file, or none, never half of
one.  A file system error becomes a UserError naming the file.
"""

from __future__ import annotations

import os
import tempfile
from typing import Callable, IO

from emu.errors import UserError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: str | os.PathLike, fill: Callable[[IO], None],
                 binary: bool = False) -> None:
    """Write ``path`` whole or not at all: ``fill(fileobj)`` writes the contents."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp",
                                   dir=folder)
    except OSError as exc:
        raise UserError(f"{path}: cannot write: {exc.strerror or exc}") from None
    try:
        mode = "wb" if binary else "w"
        kwargs = {} if binary else {"encoding": "utf-8", "newline": ""}
        with os.fdopen(fd, mode, **kwargs) as handle:
            fill(handle)
        os.chmod(tmp, 0o666 & ~_umask())   # mkstemp makes it 0600
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise UserError(f"{path}: cannot write: {exc.strerror or exc}") from None
        raise


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    atomic_write(path, lambda handle: handle.write(data), binary=True)


def save_figure(fig, path: str | os.PathLike, dpi: int = 110) -> None:
    """Save a matplotlib figure as PNG, whole or not at all, and close it.

    The "Software" metadata is left out so that the same figure gives the
    same bytes whatever matplotlib version drew it."""
    import matplotlib.pyplot as plt

    try:
        atomic_write(path, lambda handle: fig.savefig(handle, format="png", dpi=dpi,
                                                      metadata={"Software": None}),
                     binary=True)
    finally:
        plt.close(fig)
