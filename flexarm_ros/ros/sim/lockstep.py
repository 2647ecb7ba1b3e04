"""Lockstep: the simulator steps when the controller has answered, not on the wall clock (PX4 SITL style).

    sim:   ... step k ─ open gate (t_k) ─ publish sensors, joint_states, /clock t_k ─ wait ─ apply ─ step k+1
    ctrl:                                    └─ state k ─▶ compute ─▶ command ─────────┘

Which command answers the state of step k (stamp t_k, ns), :meth:`LockstepGate.take`:

* a command with a stamp (JointState, JointTrajectory ``header.stamp``) answers when stamped t_k,
  the stamp of the state it was computed from; any other non-zero stamp is *stale* (older: an
  answer to a state gone by; newer: from before a ~/reset): dropped and counted. (A trajectory's
  header.stamp is its start time; in lockstep it starts at the state it answers, or give 0);
* a stampless command (Float64MultiArray, or a zero stamp) answers when DDS received it after the
  gate opened for state k (its reception timestamp, taken by Fast DDS' receive thread, against
  the wall time of the opening); one received earlier was computed from an older state: stale.

So a controller that answers each state once is deterministic: the sequence of states depends on
the commands alone, never on how long anything took. The answer is applied ``command_delay_steps``
steps after the state it answers (a delay line: a loop delay you choose, deterministically).

Why the stepping thread reads the command topics itself (:class:`CommandInbox`): an rclpy
executor callback costs ~0.2–1 ms per message on these machines and would hold the GIL against
the stepping thread; here the loop waits on an rcl wait set (no polling, ≈ 0 CPU while waiting)
and takes the samples directly. The executor never sees these subscriptions (a callback group
that executes nothing), so each sample has exactly one reader.
"""
from __future__ import annotations

import threading
import time
from collections import deque

import numpy as np

from ..direct import DirectReader


class LockstepGate:
    """Matching of commands to states, the delay line and the counters (/diagnostics); no rclpy here.

    The loop thread calls open(), take(), schedule(), due(); the node's services call reset() and
    poke(). ``inbox`` supplies the commands: ``inbox.poll(timeout_s, offer)`` waits up to timeout_s
    for samples and hands each to offer(stamp_ns, received_ns, apply, topic); ``inbox.wake()``
    ends a poll early.
    """
    ANSWER, TIMEOUT, IDLE, POKE = "answer", "timeout", "idle", "poke"
    ROUND_TRIPS = 1000

    def __init__(self, inbox, delay_steps: int = 0, clock=time.time_ns):
        self.inbox = inbox
        self.delay_steps = int(delay_steps)
        self.clock = clock  #: wall clock of the reception timestamps (system clock, ns)
        self.lock = threading.Lock()
        self.queue: deque = deque()  #: (stamp ns or None, received ns, apply, topic), in arrival order
        self.delayed: deque = deque()  #: (step at which to apply, apply, topic), in step order
        self.t_ns = 0  #: stamp of the state at the open wait point
        self.opened_ns = 0  #: wall time at which the gate opened for it
        self.opened_step: int | None = None  #: step count of the open wait point
        self.generation = 0  #: bumped by reset(): the loop starts over at the new state
        self.first = True  #: no answer since start / reset: wait without a timeout
        self.poked = False
        self.answers = 0
        self.stale = 0
        self.timeouts = 0
        self.burst = 0  #: timeouts since the last answer
        self.wait_s = 0.0  #: wall time spent waiting for answers (not for the first command)
        #: the last ROUND_TRIPS round trips (ns of wall time from the gate's opening, before the state is
        #: published, to its answer taken): what the controller's loop costs, as the sim sees it
        self.round_trips = np.zeros(self.ROUND_TRIPS, dtype=np.int64)
        self.n_round_trips = 0
        self.state = "waiting for the first command"

    # any thread ------------------------------------------------------------------------------------
    def offer(self, stamp_ns, received_ns: int, apply, topic: str) -> None:
        with self.lock:
            self.queue.append((stamp_ns or None, received_ns, apply, topic))

    def reset(self) -> None:
        """After the simulator's reset: held and delayed commands go; the run waits for a first command."""
        with self.lock:
            self.queue.clear()
            self.delayed.clear()
            self.first = True
            self.burst = 0
            self.opened_step = None
            self.generation += 1
            self.state = "waiting for the first command"
            self.poked = True
        self.inbox.wake()

    def poke(self) -> None:
        """End a wait early (pause, stop): the loop looks at the simulator's state again."""
        with self.lock:
            self.poked = True
        self.inbox.wake()

    def open(self, t_ns: int, step: int) -> None:
        """A wait point at the state of `step`, stamped t_ns: call before publishing that state."""
        with self.lock:
            self.t_ns = t_ns
            self.opened_step = step
            self.opened_ns = self.clock()

    # loop thread -----------------------------------------------------------------------------------
    def _fresh(self, stamp_ns, received_ns) -> bool:
        return stamp_ns == self.t_ns if stamp_ns is not None else received_ns >= self.opened_ns

    def _first_fresh(self):
        with self.lock:
            while self.queue:
                stamp_ns, received_ns, apply, topic = self.queue.popleft()
                if self._fresh(stamp_ns, received_ns):
                    self.answers += 1
                    if not self.first:  # the wait for a first command is not a round trip
                        self.round_trips[self.n_round_trips % self.ROUND_TRIPS] = self.clock() - self.opened_ns
                        self.n_round_trips += 1
                    self.first = False
                    self.state = "stepping"
                    return apply, topic
                self.stale += 1
            if self.poked:
                self.poked = False
                return self.POKE, ""
        return None

    def take(self, timeout: float):
        """(kind, apply, topic): ANSWER and the first fresh command; else after `timeout` s of wall time
        TIMEOUT (IDLE while no command has come since start / reset); POKE when woken. Stale ones go."""
        t0 = time.monotonic()
        deadline = t0 + timeout
        waiting_for_first = self.first  # the wait for a first command is not the controller's round trip
        try:
            while True:
                got = self._first_fresh()
                if got is not None:
                    if got[0] == self.POKE:
                        return self.POKE, None, ""
                    return self.ANSWER, got[0], got[1]
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    if self.first:
                        return self.IDLE, None, ""
                    self.timeouts += 1
                    self.burst += 1
                    self.state = "stepping on timeouts (no answer)"
                    return self.TIMEOUT, None, ""
                self.inbox.poll(remaining, self.offer)
        finally:
            if not waiting_for_first:
                self.wait_s += time.monotonic() - t0

    def round_trip_ms(self) -> tuple[float, float]:
        """(p50, p99) of the last ROUND_TRIPS round trips, ms (nan before the second answer)."""
        with self.lock:
            rt = self.round_trips[:min(self.n_round_trips, self.ROUND_TRIPS)].copy()
        if rt.size == 0:
            return float("nan"), float("nan")
        p50, p99 = np.percentile(rt, [50, 99]) * 1e-6
        return float(p50), float(p99)

    def schedule(self, step: int, apply, topic: str) -> None:
        """The answer to the state of `step`: applied before the simulator leaves step + delay_steps."""
        self.delayed.append((step + self.delay_steps, apply, topic))

    def due(self, step: int) -> list:
        """The commands to apply before leaving `step`, in the order they answered."""
        out = []
        while self.delayed and self.delayed[0][0] <= step:
            out.append(self.delayed.popleft()[1:])
        return out


class CommandInbox:
    """The command subscriptions, read by the stepping thread (direct.DirectReader: no executor).

    subscriptions: (rclpy Subscription created in a direct.NeverExecuted group, parse) pairs;
    parse(msg) returns (stamp_ns or None, apply, topic), or None for a rejected message (it says why).
    """

    def __init__(self, context, subscriptions):
        self.reader = DirectReader(context, subscriptions)

    def wake(self) -> None:
        self.reader.wake()

    def poll(self, timeout: float, offer) -> None:
        """Wait up to timeout s (GIL released) for a sample on any command topic; offer every one queued."""
        def handle(parse, msg, info):
            parsed = parse(msg)
            if parsed is not None:
                stamp_ns, apply, topic = parsed
                offer(stamp_ns, info["received_timestamp"], apply, topic)

        self.reader.wait(timeout)
        self.reader.take_all(handle)
