"""Devices that plug into the TRS-80 I/O bus: the MiniMover-5 card and the arm it drives."""
