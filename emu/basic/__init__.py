"""Level II BASIC with ARMBASIC's @ statements, on the emulated Model I.

* :mod:`emu.basic.values`      numbers: types, single precision, printing
* :mod:`emu.basic.tokens`      keyword recognition in unspaced text, the lexer
* :mod:`emu.basic.compiler`    statements and expressions compiled to closures
* :mod:`emu.basic.interpreter` the interpreter (RUN, LIST, NEW, immediate lines)
* :mod:`emu.minimover.basic_arm`         the arm host behind @STEP ... @ARM, OUT, INP, PEEK, POKE
* :mod:`emu.basic.keys`        key scripts for @SET and INKEY$
"""

from emu.basic.errors import BasicError
from emu.basic.interpreter import Interpreter, RunResult

__all__ = ["BasicError", "Interpreter", "RunResult"]
