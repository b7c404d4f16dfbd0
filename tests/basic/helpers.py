"""What the BASIC tests share: a program run on a fresh Interpreter, and a
scripted session at the ">" prompt."""

import io

from emu.basic import Interpreter
from emu.minimover.basic_runner import repl


def run(src, inputs=(), **kw):
    """``src`` loaded and RUN on a new Interpreter (``inputs``: its INPUT lines)."""
    it = Interpreter(inputs=list(inputs), **kw)
    it.load_text(src)
    return it.run()


def session(lines, program="", **kw):
    """``lines`` typed at the ">" prompt (after ``program`` is loaded): the
    Interpreter and what the session showed; the prompt must end with 0."""
    it = Interpreter(**kw)
    if program:
        it.load_text(program)
    stdout = io.StringIO()
    assert repl(it, io.StringIO("".join(line + "\n" for line in lines)), stdout) == 0
    return it, stdout.getvalue()
