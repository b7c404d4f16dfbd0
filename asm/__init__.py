"""Z-80 sources shipped with the package (``driver.asm``: Table 17)."""

from importlib import resources


def source_path(name: str = "driver.asm"):
    """Path of a shipped source file, valid in a checkout and in an install."""
    return resources.files(__name__) / name
