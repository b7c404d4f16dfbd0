"""The TRS-80 Model I: memory map, I/O bus and clock around the Z-80."""
