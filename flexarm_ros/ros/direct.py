"""Subscriptions read by a thread of ours, without an executor: an rcl wait set and direct takes.

Why: an rclpy executor costs ~0.2–1 ms per message on these machines (it rebuilds its wait set and
dispatches through generators); a loop that waits on a fixed wait set and takes the samples itself
costs a fraction of that. The sim's stepping thread reads its command topics this way in lockstep
(lockstep.py), and pd_controller its state topics, so a lockstep round trip is not two executor
dispatches long. The executor still serves everything else (services, parameters): entities in a
NeverExecuted callback group are invisible to it, so each sample has exactly one reader.

rclpy offers no public API for this; what is used (Subscription.handle.take_message, the
_rclpy WaitSet and GuardCondition) is what rclpy's own executor and wait_for_message call.
"""
from __future__ import annotations

from rclpy.callback_groups import CallbackGroup
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy


class NeverExecuted(CallbackGroup):
    """A callback group the executor neither waits on nor runs: its entities are read by DirectReader."""

    def can_execute(self, entity) -> bool:
        return False

    def beginning_execution(self, entity) -> bool:
        return False

    def ending_execution(self, entity) -> None:
        pass


class DirectReader:
    """Waits for samples on a fixed set of subscriptions and takes them (one thread only).

    subscriptions: (rclpy Subscription in a NeverExecuted group, user data) pairs; take_all() hands
    each queued sample to handler(user data, message, message info). newest_only: indices of the
    subscriptions of which only the newest queued sample is handed on (a controller late in real time
    answers the state that is, not the ones that were); ``skipped`` counts the older ones dropped.
    """

    def __init__(self, context, subscriptions, newest_only=()):
        self.context = context
        self.subs = list(subscriptions)
        self.newest_only = frozenset(newest_only)
        self.skipped = 0
        self.guard = _rclpy.GuardCondition(context.handle)
        self.wait_set = _rclpy.WaitSet(len(self.subs), 1, 0, 0, 0, 0, context.handle)

    def wake(self) -> None:
        """End a wait() early (any thread)."""
        self.guard.trigger_guard_condition()

    def wait(self, timeout: float) -> None:
        """Until a sample is queued on any subscription, wake() or timeout s; the GIL is released meanwhile."""
        ws = self.wait_set
        with self.context.handle:
            ws.clear_entities()
            for sub, _ in self.subs:
                ws.add_subscription(sub.handle)
            ws.add_guard_condition(self.guard)
            ws.wait(max(0, int(timeout * 1e9)))

    def take_all(self, handler) -> int:
        """Every sample queued (of a newest_only subscription its newest), oldest first per subscription, to
        handler(data, msg, info); how many were handed on."""
        n = 0
        for k, (sub, data) in enumerate(self.subs):
            newest = None
            with sub.handle:
                while (got := sub.handle.take_message(sub.msg_type, False)) is not None:
                    if k in self.newest_only:
                        self.skipped += newest is not None
                        newest = got
                        continue
                    handler(data, *got)
                    n += 1
            if newest is not None:
                handler(data, *newest)
                n += 1
        return n
