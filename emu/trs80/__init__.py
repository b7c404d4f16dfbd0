"""The TRS-80 Model I: memory map, I/O bus and clock around the Z-80.

``Model1`` (model1.py) composes the CPU with ``Model1Memory`` (memory_map.py,
the Bus the CPU sees), ``IOBus`` (iobus.py), the keyboard (keyboard.py), the
screen (video.py) and the T-state ``EventScheduler`` (scheduler.py) that
drives the Expansion Interface's heartbeat.  ``CLOCK_HZ`` is in clock.py.

Import the names from their modules (``from emu.trs80.model1 import
Model1``): this package's ``__init__`` imports nothing, so that reading a
/CMD header (cmdfile.py) or the clock does not build the CPU.
"""
