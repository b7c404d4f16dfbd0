"""MiniMover-5 on an emulated TRS-80 Model I.

The package is laid out like the machine:

* ``emu.z80``   -- the Z-80 CPU; it knows nothing of the TRS-80 and reaches
  the world only through its bus interface (``emu.z80.bus``).
* ``emu.trs80`` -- the Model I: memory map, I/O bus, clock; composes the CPU.
* ``emu.commands`` -- the ``mm5`` subcommands, one module each.

Peripherals that plug into the I/O bus live in the top-level ``peripherals``
package; the assembler lives in ``tools``.
"""

__version__ = "0.1.0"
