"""``python -m emu`` is the same program as ``mm5``."""

from emu.cli import main

raise SystemExit(main())
