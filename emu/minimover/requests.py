"""ARMBASIC's six statements as requests: the one reader and checker of them.

Every place that is given an @ statement or its arguments turns it into a
frozen request here, and only here: the statement text of ``mm5
read/reset/close/set --before '@STEP 50,,1'``, the argument text of ``mm5
step --then 50,,1``, the command-line words of ``mm5 step 50 21 3`` and ``mm5
lab/monitor --step 50 21 3``, the values the BASIC interpreter evaluated for
``10 @STEP S,,G`` (None for an omitted argument) and the Python calls
``StepRunner.step(50, 21, 3)`` / ``ArmSession.step(...)``.  The runners
(:class:`emu.minimover.armbasic.StepRunner`,
:class:`emu.minimover.arm_session.ArmSession`, the lab's session) take a
request and do what it says; they do not check arguments themselves.

=================  ============================  ===================================
statement          request                       arguments
=================  ============================  ===================================
``@STEP D,J1..J6`` :class:`StepRequest`          D 0..32003 (VII-A's delay; the
                                                 largest D whose CONT fits 16 bits),
                                                 J1..J6 -32768..32767 (the driver's
                                                 16-bit counts), J6 + J3 too (the
                                                 hand compensated for the elbow)
``@CLOSE [D]``     :class:`CloseRequest`         D optional (VII-B), 0..32003
``@SET [D]``       :class:`SetRequest`           D optional (VII-C), 0..32003; on our
                                                 command line a key script may follow
``@RESET``         :class:`ResetRequest`         none
``@READ``          :class:`ReadRequest`          none here (V1..V6 are BASIC's
                                                 variables, the interpreter's part)
``@ARM N``         :class:`ArmRequest`           N 1 (port 152) or 2 (port 184), VII-E
=================  ============================  ===================================

A bad argument is one :class:`emu.common.errors.UserError` line naming it
(``J2: 40000 is outside the driver's 16-bit step range -32768..32767``), with
the caller's ``what`` in front (``--before #1: ...``); the BASIC interpreter
reports it as ``?FC ERROR``.

The range checks run in each request's ``__post_init__``, so a request built
directly (``StepRequest(50, (0, 1, 0, 0, 0, 0))``) or changed with
``dataclasses.replace`` is checked the same; the builders below
(:func:`parse_statement`, :func:`parse_arguments`, :func:`from_words`,
:func:`make_request`, :func:`step_request` ...) only read the forms.

Empty arguments -- what ``@STEP 50,,1`` means
---------------------------------------------

VII-A gives the syntax ``@STEP <D>,<J1>,<J2>,<J3>,<J4>,<J5>,<J6>`` and says
of the joints: "The string of joint variables may be truncated.  For example,
to omit any movement of the rest of the arm while driving the base, one would
write: @STEP 50,20,0,0,0,0  This is equivalent to: @STEP 50.20 [sic, 50,20]
... to omit any movement of the base while driving the other joints one would
write: @STEP 50,0,20,20,20,20,20  Notice that an argument is omitted by
placing a "O" in the argument string."  So the arguments are positional (the
k-th joint expression is motor k), a trailing run of joints may be left off,
and an omitted joint in the middle is written as 0.  No program printed in
Section IX (Tables 5, 10-15; examples/*.bas) leaves a field empty: they all
write the 0 (Table 11 line 60, ``@STEP S,0,0,0,0,0,GR``).

The manual does not say what an *empty* field does.  We read it as the
omission VII-A describes: **an empty argument is 0 steps for that motor, in
its own position** -- ``@STEP 50,,1`` is ``@STEP 50,0,1`` (the shoulder, J2,
moves one step; the base does not), a trailing comma leaves the next joint 0
(``@STEP 20,3,`` is ``@STEP 20,3``), and missing trailing joints are 0.  The
other readings are worse: closing up the gap (``@STEP 50,1``, what ``mm5 read
--before`` once did) breaks the positional rule VII-A states, and refusing it
would make the command line stricter than it needs to be for no program's
sake.  (Whether the 1980 ROM's expression reader would have said ?SN ERROR to
an empty field is not recorded; nothing in the manual depends on it.)  D is
not a joint: ``@STEP ,1`` has no delay, and that is an error ("<D> is an
expression for the delay"; only @CLOSE's and @SET's D are "optional").  More
than seven @STEP arguments (D and six joints) is an error.

Text forms accepted (statement text and argument text): the statement name
after ``@`` in any case (``@step`` is ``@STEP``; a statement without its ``@``
is refused), blanks around the fields, fields separated by commas -- or,
when there is no comma at all, by blanks (``50 21 3``, the command line's
way).  D, J1..J6 and N are whole numbers in ASCII decimal digits with an
optional sign (:func:`emu.common.numbers.parse_decimal`): BASIC's numbers,
not the assembler's -- ``5O`` is refused, not read as octal 5.  Only CONT,
the driver's word given directly (``mm5 step --cont``; no ARMBASIC argument),
takes the number reader's other notations (``7EH``, ``0x7E``, ``$7E``).
"""

from __future__ import annotations

import numbers
import re
from contextlib import contextmanager
from dataclasses import dataclass, replace
from typing import Sequence, Union

from emu.common.errors import UserError
from emu.common.numbers import parse_decimal, parse_signed_int
from emu.minimover import driver_model as dm
from emu.minimover.keyscript import KeyScript, parse_key_script
from peripherals.arm import ELBOW_TO_HAND_COUPLING
from peripherals.minimover import ARM_PORTS, ELBOW, HAND, JOINT_NAMES, MOTOR_COUNT

STATEMENTS = ("@STEP", "@CLOSE", "@SET", "@RESET", "@READ", "@ARM")
#: The driver's step counts are 16-bit signed words (Table 17, docs/driver.md).
STEP_MIN, STEP_MAX = -32768, 32767
#: VII-A: D = 0 is the shortest delay, 1.2 ms.
DELAY_MIN = 0
#: The largest D whose CONT fits the driver's 16-bit word (32003).
DELAY_MAX = dm.max_delay(1)
#: The optional <D> of @CLOSE and @SET when it is omitted (our choice; VII-B/C
#: do not print ARMBASIC's default): 50, the README's and Figure 29's D, a
#: 2.7 ms step, inside Table 3's half-load rate.
DEFAULT_DELAY = 50
#: @STEP's arguments: D and J1..J6.
STEP_ARGUMENTS = 1 + MOTOR_COUNT
#: How much of a bad field an error message shows.
SHOWN_CHARACTERS = 40

Value = Union[int, str, None]


# ------------------------------------------------------------------------- the checks

def _fail(what: str, message: str):
    raise UserError(f"{what}: {message}" if what else message)


def _shown(text: str) -> str:
    return repr(text) if len(text) <= SHOWN_CHARACTERS else \
        repr(text[:SHOWN_CHARACTERS]) + "..."


def integer(value, name: str, reader=parse_decimal) -> int | None:
    """One argument as a whole number: an int (not a bool), text in ASCII
    decimal digits (``reader``), None (or blank text) for an omitted argument."""
    if value is None:
        return None
    if isinstance(value, str):
        text = value.strip()
        if not text:
            return None
        try:
            return reader(text)
        except ValueError as exc:
            raise UserError(f"{name}: {_shown(text)} is not a whole number"
                            + (f" ({exc})" if "too long" in str(exc) else "")) from None
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise UserError(f"{name}: not an integer: {value!r}")
    return int(value)


def check_step_count(value, name: str) -> int:
    """One step count as the driver takes it: a 16-bit signed integer."""
    value = integer(value, name)
    if value is None:
        raise UserError(f"{name}: missing")
    if not STEP_MIN <= value <= STEP_MAX:
        raise UserError(f"{name}: {value} is outside the driver's 16-bit step range "
                        f"{STEP_MIN}..{STEP_MAX}")
    return value


def check_delay(value, name: str = "D") -> int:
    """ARMBASIC's D: 0..DELAY_MAX (VII-A: 1.2 + 0.03 D ms)."""
    value = integer(value, name)
    if value is None:
        raise UserError(f"{name}: missing (VII-A: the delay expression)")
    if not DELAY_MIN <= value <= DELAY_MAX:
        raise UserError(f"{name}: {value} is outside {DELAY_MIN}..{DELAY_MAX} (VII-A: "
                        "1.2 + 0.03 D ms; larger D needs CONT > 65535)")
    return value


def delay_to_cont(delay) -> int:
    """ARMBASIC's D -> the driver's CONT (checked; docs/driver.md section 7)."""
    return dm.cont_for_delay(check_delay(delay))


#: The driver's CONT check (emu.minimover.driver_model): one for the model and the runners.
check_cont = dm.check_cont


def cont_argument(value, name: str = "CONT") -> int:
    """CONT given directly as an argument: text in any of the number reader's
    notations (126, 7EH, 0x7E) or an int, then the driver's check."""
    value = integer(value, name, parse_signed_int)
    if value is None:
        raise UserError(f"{name}: missing")
    return check_cont(value, name)


def check_arm_number(value, name: str = "arm number", *, text: bool = False) -> int:
    """VII-E: arm 1 is the card at port 152 (98H, J1 E1-E2), arm 2 at 184 (B8H,
    E1-E3).  ``text``: a command-line word ('1', '2') is accepted too."""
    number = None
    if isinstance(value, str):
        if text:
            try:
                number = parse_signed_int(value)
            except ValueError:
                number = None
    elif isinstance(value, numbers.Integral) and not isinstance(value, bool):
        number = int(value)
    if number not in ARM_PORTS:
        shown = (value.strip() or repr(value)) if isinstance(value, str) and text else repr(value)
        raise UserError(f"{name} {shown}: choose 1 (J1 E1-E2, ports 98H-9FH = 152-159) or 2 "
                        "(J1 E1-E3, ports B8H-BFH = 184-191), VII-E")
    return number


def compensate_hand(joints: Sequence[int], coupling: int = ELBOW_TO_HAND_COUPLING) -> list[int]:
    """VII-A / IV-C: the DEL words for J1..J6, J6 compensated for J3."""
    sent = list(joints)
    sent[HAND] = joints[HAND] + coupling * joints[ELBOW]
    if not STEP_MIN <= sent[HAND] <= STEP_MAX:
        raise UserError(f"J6: {joints[HAND]} + {coupling} x J3 ({joints[ELBOW]}) = "
                        f"{sent[HAND]} (the hand compensated for the elbow, VII-A) is "
                        f"outside the driver's {STEP_MIN}..{STEP_MAX}")
    return sent


# ------------------------------------------------------------------------- the requests

@dataclass(frozen=True)
class StepRequest:
    """``@STEP D,J1,...,J6`` checked: six joints (omitted ones 0), D and/or CONT.

    ``delay`` is None only when ``cont`` (the driver's CONT, given directly)
    is; with both, CONT is written and D was still checked."""

    delay: int | None
    joints: tuple[int, ...]
    cont: int | None = None

    name = "@STEP"

    def __post_init__(self) -> None:
        # The one set of range checks, however the request was built.
        delay = None if self.delay is None else check_delay(self.delay)
        if len(self.joints) != MOTOR_COUNT:
            raise UserError(f"@STEP: {len(self.joints)} joints, six expected (J1..J6)")
        joints = tuple(check_step_count(v, JOINT_NAMES[i]) for i, v in enumerate(self.joints))
        compensate_hand(joints)
        cont = None if self.cont is None else check_cont(self.cont)
        if delay is None and cont is None:
            raise UserError("D: missing (VII-A: @STEP D,J1,...,J6 needs the delay D)")
        object.__setattr__(self, "delay", delay)
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "cont", cont)

    @property
    def cont_word(self) -> int:
        """The CONT written into the driver."""
        return self.cont if self.cont is not None else dm.cont_for_delay(self.delay)

    @property
    def del_words(self) -> tuple[int, ...]:
        """DEL[0..5] as ARMBASIC writes them: J6 compensated for J3 (checked)."""
        return tuple(compensate_hand(self.joints))

    def with_cont(self, cont: Value) -> "StepRequest":
        """The same @STEP with CONT given directly (checked; D stays checked)."""
        return replace(self, cont=cont_argument(cont))

    @property
    def text(self) -> str:
        joints = list(self.joints)
        while joints and joints[-1] == 0:
            joints.pop()
        head = str(self.delay) if self.delay is not None else f"CONT={self.cont}"
        return "@STEP " + ",".join([head] + [str(j) for j in joints])


@dataclass(frozen=True)
class _DelayRequest:
    """What @CLOSE and @SET share: "the optional delay expression <D>"
    (VII-B, VII-C) and the keyboard during the command."""

    delay: int | None = None
    keys: KeyScript | None = None

    name = "@?"

    def __post_init__(self) -> None:
        if self.delay is not None:
            object.__setattr__(self, "delay", check_delay(self.delay))
        if self.keys is not None and not isinstance(self.keys, KeyScript):
            object.__setattr__(self, "keys", parse_key_script(self.keys, "keys"))

    @property
    def effective_delay(self) -> int:
        return DEFAULT_DELAY if self.delay is None else self.delay

    @property
    def text(self) -> str:
        return f"{self.name} {self.effective_delay}"


@dataclass(frozen=True)
class CloseRequest(_DelayRequest):
    """``@CLOSE [D]`` (VII-B); ``keys``: the keyboard during it (BREAK ends it)."""

    name = "@CLOSE"


@dataclass(frozen=True)
class SetRequest(_DelayRequest):
    """``@SET [D]`` (VII-C) with the scripted keyboard it reads (0 ends it)."""

    name = "@SET"


@dataclass(frozen=True)
class ResetRequest:
    """``@RESET`` (VII-D)."""

    name = "@RESET"
    text = "@RESET"


@dataclass(frozen=True)
class ReadRequest:
    """``@READ`` (VII-D): the six registers (where they go is the caller's)."""

    name = "@READ"
    text = "@READ"


@dataclass(frozen=True)
class ArmRequest:
    """``@ARM N`` (VII-E)."""

    number: int

    name = "@ARM"

    def __post_init__(self) -> None:
        number = integer(self.number, "N")
        if number is None:
            raise UserError("@ARM: N missing (VII-E: @ARM 1 or @ARM 2)")
        if number not in ARM_PORTS:
            raise UserError(f"@ARM {number}: N must be 1 (port 152) or 2 (port 184), VII-E")
        object.__setattr__(self, "number", number)

    @property
    def text(self) -> str:
        return f"@ARM {self.number}"


Request = Union[StepRequest, CloseRequest, SetRequest, ResetRequest, ReadRequest, ArmRequest]


@contextmanager
def _prefixed(what: str):
    """Re-raise a check's UserError with ``what`` in front."""
    try:
        yield
    except UserError as exc:
        if not what:
            raise
        raise UserError(f"{what}: {exc}") from None


def step_request(delay: Value, joints: Sequence[Value] = (), *, cont: Value = None,
                 what: str = "") -> StepRequest:
    """``@STEP`` from its values: D, then J1.. in order (None or blank text: an
    omitted argument, 0 for a joint); ``cont``: CONT given directly.  Checked
    left to right: D, J1..J6, J6 + J3, CONT."""
    with _prefixed(what):
        joints = list(joints)
        if len(joints) > MOTOR_COUNT:
            raise UserError(f"@STEP takes at most six joints J1..J6, got {len(joints)}")
        d = integer(delay, "D")
        if d is not None:
            check_delay(d)        # a D out of range is an error even when CONT is given
        values = []
        for i, value in enumerate(joints):
            value = integer(value, JOINT_NAMES[i])
            values.append(0 if value is None else check_step_count(value, JOINT_NAMES[i]))
        values += [0] * (MOTOR_COUNT - len(values))
        return StepRequest(d, tuple(values), integer(cont, "CONT", parse_signed_int))


def close_request(delay: Value = None, *, keys=None, what: str = "") -> CloseRequest:
    """``@CLOSE [D]`` from its value (None: omitted, D = DEFAULT_DELAY)."""
    with _prefixed(what):
        return CloseRequest(integer(delay, "D"), keys)


def set_request(delay: Value = None, *, keys=None, what: str = "") -> SetRequest:
    """``@SET [D]`` from its value, with the key script (text or KeyScript)."""
    with _prefixed(what):
        return SetRequest(integer(delay, "D"), keys)


def arm_request(number: Value, *, what: str = "") -> ArmRequest:
    """``@ARM N`` from its value."""
    with _prefixed(what):
        return ArmRequest(number)


def make_request(name: str, arguments: Sequence[Value] = (), *, keys=None,
                 what: str = "") -> Request:
    """A request from the statement's name and its argument values in order."""
    head = name.strip().upper()
    arguments = list(arguments)
    with _prefixed(what):
        if head not in STATEMENTS:
            raise UserError(f"{name!r}: expected one of {', '.join(STATEMENTS)}")
        if head == "@STEP":
            if not arguments:
                raise UserError("@STEP needs D (VII-A: @STEP D,J1,...,J6)")
            if len(arguments) > STEP_ARGUMENTS:
                raise UserError(f"@STEP takes D and at most six joints J1..J6, got "
                                f"{len(arguments)} arguments")
            return step_request(arguments[0], arguments[1:])
        if head in ("@RESET", "@READ"):
            if arguments:
                raise UserError(f"{head} takes no arguments here")
            return ResetRequest() if head == "@RESET" else ReadRequest()
        if len(arguments) > 1:
            raise UserError(f"{head} takes one argument, got {len(arguments)}")
        value = arguments[0] if arguments else None
        if head == "@ARM":
            return arm_request(value)
        if head == "@CLOSE":
            return close_request(value, keys=keys)
        return set_request(value, keys=keys)


# ------------------------------------------------------------------------- text

_HEAD = re.compile(r"@\s*([A-Za-z]*)")


def split_arguments(text: str) -> list[str]:
    """Argument text -> fields: commas separate (an empty field is kept: an
    omitted argument); with no comma at all, blanks do."""
    body = text.strip()
    if not body:
        return []
    if "," in body:
        return [field.strip() for field in body.split(",")]
    return body.split()


def parse_statement(text: str, what: str = "") -> Request:
    """'@STEP 50,,1', '@CLOSE 30', '@SET 200 1@0-500 0@600', '@RESET', '@READ',
    '@ARM 2' -> a request.  The key script of @SET (our command line's) is the
    rest of the statement after D."""
    with _prefixed(what):
        body = text.strip()
        if not body:
            raise UserError(f"empty statement: expected one of {', '.join(STATEMENTS)}")
        match = _HEAD.match(body)
        if match is None:
            word = body.split(None, 1)[0].upper()
            hint = (f" (missing '@': write @{word})" if "@" + word in STATEMENTS else "")
            raise UserError(f"{_shown(text)}: expected one of {', '.join(STATEMENTS)}{hint}")
        head = "@" + match.group(1).upper()
        if head not in STATEMENTS:
            raise UserError(f"{_shown(text)}: expected one of {', '.join(STATEMENTS)}")
        rest = body[match.end():].strip()
        if head == "@SET":
            parts = rest.split(None, 1)
            if parts and not _looks_like_keys(parts[0]):
                return set_request(parts[0], keys=parts[1] if len(parts) > 1 else None)
            return set_request(None, keys=rest or None)
        return make_request(head, split_arguments(rest))


def _looks_like_keys(word: str) -> bool:
    return "@" in word


def parse_arguments(name: str, text: str, what: str = "") -> Request:
    """A statement's argument text alone ('50,,1' for @STEP) -- or the whole
    statement ('@STEP 50,,1'), which must then be ``name``."""
    if text.strip().startswith("@"):
        request = parse_statement(text, what)
        if request.name != name.upper():
            _fail(what, f"{_shown(text)}: expected {name.upper()}")
        return request
    return make_request(name, split_arguments(text), what=what)


def from_words(name: str, words: Sequence[str], what: str = "") -> Request:
    """A request from command-line words: each word one argument ('' is an
    omitted one) -- unless a word holds a comma, when the words are one
    argument text ('50,,1', or '50,' '21,' '3')."""
    words = [str(w) for w in words]
    if any("," in w for w in words):
        return make_request(name, split_arguments(" ".join(words)), what=what)
    return make_request(name, words, what=what)


__all__ = ["STATEMENTS", "STEP_MIN", "STEP_MAX", "DELAY_MIN", "DELAY_MAX", "DEFAULT_DELAY",
           "StepRequest", "CloseRequest", "SetRequest", "ResetRequest", "ReadRequest",
           "ArmRequest", "Request", "integer", "check_step_count", "check_delay",
           "delay_to_cont", "check_cont", "cont_argument", "check_arm_number", "compensate_hand",
           "step_request", "close_request", "set_request", "arm_request", "make_request",
           "split_arguments", "parse_statement", "parse_arguments", "from_words"]
