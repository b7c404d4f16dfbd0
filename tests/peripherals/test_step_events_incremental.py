"""MiniMoverArm.step_events converts only the rows added since it was last
read (an ARMBASIC session reads it after every command): the record read
piece by piece is the record read once."""

import numpy as np

from emu.minimover.arm_session import ArmSession


def test_step_events_read_after_each_command_equal_one_read_at_the_end():
    pieces = ArmSession(engine="blocks")
    whole = ArmSession(engine="blocks")
    commands = [("step", (50, 40, -30, 20, 0, 0, 25)), ("close", (30,)),
                ("set", (50, "1+3@0-100 Y@100-150 0@200")), ("step", (0, -200, 0, 0, 5, -5, 0))]
    for s in (pieces, whole):
        for name, args in commands:
            getattr(s, name)(*args)
            if s is pieces:
                pieces.current_arm.step_events       # read (and cached) after each
    a, b = pieces.current_arm.step_events, whole.current_arm.step_events
    assert len(a) > 100 and a.dtype == b.dtype
    for field in a.dtype.names:
        assert np.array_equal(a[field], b[field]), field
    # and equal to converting the whole list again
    full = whole.current_arm._event_rows(whole.current_arm._events)
    assert all(np.array_equal(full[f], a[f]) for f in a.dtype.names)
