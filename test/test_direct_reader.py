"""ros/direct.py's DirectReader: what take_all hands on — every sample oldest first, or of a newest_only
subscription only its newest (pd_controller's joint_states: a late controller answers the state that is).
The wait set needs rcl; the take logic is checked here on stand-in subscriptions that queue plain values,
and over DDS by test_ros_lockstep.py (the lockstep PD run, every state answered, equals the in-process law)."""
from contextlib import nullcontext

from flexarm_ros.ros.direct import DirectReader


class FakeHandle:
    def __init__(self, items):
        self.items = list(items)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def take_message(self, msg_type, raw):
        return (self.items.pop(0), {"info": True}) if self.items else None


class FakeSub:
    msg_type = object

    def __init__(self, items):
        self.handle = FakeHandle(items)


def reader(subs, newest_only=()):
    r = DirectReader.__new__(DirectReader)  # no wait set: take_all needs none
    r.context, r.subs, r.newest_only, r.skipped = nullcontext(), subs, frozenset(newest_only), 0
    return r


def test_take_all_hands_on_every_sample_oldest_first():
    got = []
    r = reader([(FakeSub([1, 2, 3]), "a"), (FakeSub([7]), "b")])
    assert r.take_all(lambda d, m, i: got.append((d, m))) == 4
    assert got == [("a", 1), ("a", 2), ("a", 3), ("b", 7)] and r.skipped == 0


def test_a_newest_only_subscription_hands_on_its_newest_sample_and_counts_the_rest():
    got = []
    states, tips = FakeSub([1, 2, 3]), FakeSub([10, 11])
    r = reader([(states, "state"), (tips, "tip")], newest_only=(0,))
    assert r.take_all(lambda d, m, i: got.append((d, m))) == 3
    assert got == [("state", 3), ("tip", 10), ("tip", 11)] and r.skipped == 2
    states.handle.items = [4]
    got.clear()
    r.take_all(lambda d, m, i: got.append((d, m)))
    assert got == [("state", 4)] and r.skipped == 2      # one queued: nothing skipped


def test_a_commands_age_runs_from_the_newest_published_state_to_the_step_that_applies_it():
    """ros/sim/command_age.py on a fake clock: exact ages, one per command, the last state before it counted."""
    from flexarm_ros.ros.sim.command_age import CommandAge

    now = [0.0]
    age = CommandAge(clock=lambda: now[0])
    age.applying()                      # no command yet: nothing
    assert age.applied_count == 0 and all(x != x for x in age.percentiles_ms())
    age.published()                     # state at 0 ms
    now[0] = 0.001
    age.published()                     # state at 1 ms: the newest
    now[0] = 0.0015
    age.arrived()                       # a command answering it
    now[0] = 0.004
    age.applying()                      # applied at 4 ms: 3 ms old
    age.applying()                      # no new command: nothing
    now[0] = 0.005
    age.published()
    now[0] = 0.006
    age.arrived()
    now[0] = 0.0065
    age.applying()                      # 1.5 ms old
    assert age.applied_count == 2
    p50, p99, top = age.percentiles_ms()
    assert abs(top - 3.0) < 1e-9 and abs(p50 - 2.25) < 1e-9 and 2.25 < p99 <= 3.0
