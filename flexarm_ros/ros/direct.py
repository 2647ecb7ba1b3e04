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
    each queued sample to handler(user data, message, message info).
    """

    def __init__(self, context, subscriptions):
        self.context = context
        self.subs = list(subscriptions)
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
        """Every sample queued, oldest first per subscription, to handler(data, msg, info); how many."""
        n = 0
        for sub, data in self.subs:
            with sub.handle:
                while (got := sub.handle.take_message(sub.msg_type, False)) is not None:
                    handler(data, *got)
                    n += 1
        return n


def declare_all(node, parameters) -> dict:
    """Declare (name, default, description) triples on `node`; their values by name."""
    from rcl_interfaces.msg import ParameterDescriptor

    return {name: node.declare_parameter(name, default, ParameterDescriptor(description=text)).value
            for name, default, text in parameters}


def joint_sample(node, msg, joint_names):
    """(θ, θ̇) of `joint_names` from a JointState (θ̇ zero when it has no velocities), or None (warned)."""
    import numpy as np

    try:
        idx = [list(msg.name).index(n) for n in joint_names]
    except ValueError:
        node.get_logger().warning("joint_states without the configured joints", throttle_duration_sec=2.0)
        return None
    th = np.array(msg.position)[idx]
    return th, (np.array(msg.velocity)[idx] if len(msg.velocity) else np.zeros(len(idx)))


class CommandLink:
    """Whether the sim's command subscription has been discovered for a controller's publisher.

    A controller that answers each state once must not spend that answer before the sim can hear
    it: the sim waiting in lockstep republishes its state (every 0.1 s), and a first answer
    published before discovery matched the sim's subscription is lost — both would then wait
    for ever. ready() turns true once the graph shows `sim_node` subscribed to the topic.
    """

    def __init__(self, node, publisher, sim_node: str):
        self.node = node
        self.topic = publisher.topic_name
        self.ns, _, self.name = sim_node.rpartition("/")
        self.ns = self.ns or "/"
        self._ready = False

    def ready(self) -> bool:
        if not self._ready:
            self._ready = any(i.node_name == self.name and i.node_namespace == self.ns
                              for i in self.node.get_subscriptions_info_by_topic(self.topic))
        return self._ready


def _spin(executor) -> None:
    from rclpy.executors import ExternalShutdownException

    try:
        executor.spin()
    except (ExternalShutdownException, KeyboardInterrupt):
        pass


def run_controller(node_class, name: str, args=None) -> int:
    """Run a controller node whose state topics a DirectReader (``node.reader``) serves.

    The main thread waits on the reader and hands each sample to its callback (then calls
    ``node.on_idle()`` if it has one); an executor in a second thread serves parameters and services. A ValueError from the constructor is a
    configuration error: printed, exit 1.
    """
    import signal
    import sys
    import threading

    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from .dds import ensure_loopback

    ensure_loopback()
    rclpy.init(args=args)
    try:
        node = node_class()
    except ValueError as exc:
        print(f"{name}: configuration error: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 1
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=_spin, args=(executor,), daemon=True)
    spinner.start()
    try:
        idle = getattr(node, "on_idle", None)
        while rclpy.ok():
            node.reader.wait(0.1)
            node.reader.take_all(lambda callback, msg, _info: callback(msg))
            if idle is not None:
                idle()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:  # rclpy taking a message while the context shuts down (Ctrl-C from a launch file)
        if rclpy.ok():
            raise
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        rclpy.try_shutdown()
        spinner.join(5.0)
        executor.shutdown()
        node.destroy_node()
    return 0
