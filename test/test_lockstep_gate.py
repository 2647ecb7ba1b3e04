"""The lockstep matching rules (flexarm_ros.ros.lockstep.LockstepGate) with a scripted inbox: no DDS, no timing.

A fake wall clock drives the reception times, so each rule is checked exactly: a stamped command
answers when stamped at or after the state, a stampless one when received after the gate opened;
stale ones are dropped and counted; answers wait command_delay_steps in the delay line.
"""
import pytest

from flexarm_ros.ros.lockstep import LockstepGate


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
