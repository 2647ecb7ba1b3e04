"""The lockstep matching rules (flexarm_ros.ros.sim.lockstep.LockstepGate) with a scripted inbox: no DDS, no timing.

A fake wall clock drives the reception times, so each rule is checked exactly: a stamped command
answers when stamped at or after the state, a stampless one when received after the gate opened;
stale ones are dropped and counted; answers wait command_delay_steps in the delay line.
"""
import pytest

from flexarm_ros.ros.sim.lockstep import LockstepGate


class ScriptedInbox:
    """Hands the gate, at each poll, the next batch of (stamp_ns, received_ns, name) samples."""

    def __init__(self):
        self.batches = []
        self.woken = 0

    def poll(self, timeout, offer):
        if self.batches:
            for stamp, received, name in self.batches.pop(0):
                offer(stamp, received, name, "test")

    def wake(self):
        self.woken += 1


def gate_at(t_ns=5_000_000, opened_wall=1000, delay=0):
    inbox = ScriptedInbox()
    gate = LockstepGate(inbox, delay, clock=lambda: opened_wall)
    gate.open(t_ns, 5)
    return gate, inbox


def test_a_stamped_command_answers_its_state_and_any_other_stamp_is_stale():
    gate, inbox = gate_at()
    inbox.batches = [[(4_000_000, 2000, "old"), (9_000_000, 2000, "from before a reset"),
                      (5_000_000, 2001, "answer")]]
    kind, apply, _ = gate.take(1.0)
    assert (kind, apply) == (gate.ANSWER, "answer")
    assert gate.stale == 2 and gate.answers == 1 and not gate.first


def test_a_stampless_command_answers_when_received_after_the_gate_opened():
    gate, inbox = gate_at(opened_wall=1000)
    inbox.batches = [[(None, 999, "computed from the previous state"), (None, 1000, "answer"), (None, 1001, "extra")]]
    kind, apply, _ = gate.take(1.0)
    assert (kind, apply, gate.stale) == (gate.ANSWER, "answer", 1)
    # the extra answer to the same state is left; at the next wait point it was received too early
    gate.clock = lambda: 5000
    gate.open(6_000_000, 6)
    kind, _, _ = gate.take(0.0)
    assert kind == gate.TIMEOUT and gate.stale == 2


def test_a_zero_stamp_counts_as_stampless():
    gate, inbox = gate_at(opened_wall=1000)
    gate.offer(0, 500, "zero stamp, received before", "test")
    gate.offer(0, 1500, "zero stamp, received after", "test")
    assert gate.take(1.0)[1] == "zero stamp, received after"


def test_no_first_command_is_idle_not_a_timeout_and_afterwards_silence_is_counted():
    gate, inbox = gate_at()
    assert gate.take(0.0)[0] == gate.IDLE and gate.timeouts == 0 and gate.first
    gate.offer(None, 2000, "first", "test")
    assert gate.take(0.0)[0] == gate.ANSWER
    assert gate.take(0.0)[0] == gate.TIMEOUT and gate.timeouts == 1 and gate.burst == 1


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_the_delay_line_applies_each_answer_delay_steps_after_its_state(delay):
    gate, _ = gate_at(delay=delay)
    for step in range(5):
        gate.schedule(step, f"answer to {step}", "test")
    applied = {step: [a for a, _ in gate.due(step)] for step in range(10)}
    for step in range(10):
        want = [f"answer to {step - delay}"] if 0 <= step - delay < 5 else []
        assert applied[step] == want, (step, applied)


def test_reset_clears_held_and_delayed_commands_and_waits_for_a_first_command_again():
    gate, inbox = gate_at(delay=2)
    gate.offer(None, 2000, "a", "test")
    assert gate.take(0.0)[0] == gate.ANSWER
    gate.schedule(5, "a", "test")
    gate.offer(None, 2000, "b", "test")
    gate.reset()
    assert inbox.woken == 1 and gate.first and gate.opened_step is None
    assert gate.due(100) == []
    assert gate.take(0.0)[0] == gate.POKE        # the wait in progress ends at once
    assert gate.take(0.0)[0] == gate.IDLE        # b went with the reset


def test_round_trips_are_timed_from_the_opening_to_the_answer_and_not_for_the_first_command():
    """/diagnostics' lockstep_round_trip_ms_p50/p99: wall time from open() to the answer taken, the last
    ROUND_TRIPS of them; the wait for a first command (any length) is not one."""
    wall = [0]
    gate = LockstepGate(ScriptedInbox(), clock=lambda: wall[0])
    assert all(x != x for x in gate.round_trip_ms())  # nan before any round trip
    gate.open(1_000_000, 1)
    wall[0] = 10_000_000_000  # the first command, 10 s later: not a round trip
    gate.offer(1_000_000, wall[0], "first", "t")
    assert gate.take(1.0)[0] == gate.ANSWER and gate.n_round_trips == 0
    for k in range(2, 2 + gate.ROUND_TRIPS + 10):
        gate.open(k * 1_000_000, k)
        # 1 ms round trips, and ten of 5 ms, the oldest of which fall out of the window
        wall[0] += 5_000_000 if k < 12 else 1_000_000
        gate.offer(k * 1_000_000, wall[0], k, "t")
        assert gate.take(1.0)[1] == k
    assert gate.n_round_trips == gate.ROUND_TRIPS + 10
    assert gate.round_trip_ms() == pytest.approx((1.0, 1.0))
    for k in range(3000, 3020):  # 2 % of the window slow: the p99 shows them, the p50 does not
        gate.open(k * 1_000_000, k)
        wall[0] += 7_000_000
        gate.offer(k * 1_000_000, wall[0], k, "t")
        gate.take(1.0)
    assert gate.round_trip_ms() == pytest.approx((1.0, 7.0))
