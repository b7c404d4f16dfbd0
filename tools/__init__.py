"""Tools on top of the emulator: the assembler."""
