from emu.scheduler import EventScheduler


def test_periodic_events_do_not_drift_and_ties_fire_in_order():
    scheduler, fired = EventScheduler(), []
    scheduler.schedule(100, "tick", lambda t: fired.append(("tick", t)), period=100)
    scheduler.schedule(200, "once", lambda t: fired.append(("once", t)))
    assert scheduler.next_tstate() == 100
    scheduler.fire_due(107)            # seen late (an instruction overshoots)
    assert fired == [("tick", 100)]
    assert scheduler.next_tstate() == 200, "rescheduled from 100, not from 107"
    scheduler.fire_due(350)
    # "once" was scheduled before the tick re-armed itself for 200, so it fires first.
    assert fired == [("tick", 100), ("once", 200), ("tick", 200), ("tick", 300)]
    scheduler.cancel("tick")
    assert scheduler.next_tstate() is None
