"""What the example controllers share: parameter declaration, joint samples, the command link, the run loop.

A controller node (pd.py, lqr.py) declares its (name, default, description) PARAMETERS with
declare_all, reads its state topics through a DirectReader (ros/direct.py) and publishes torques once
the sim can hear them (CommandLink); run_controller is its process main.
"""
from __future__ import annotations

import numpy as np

from ...runs.scenario import AT_REST, SETTLING_TOLERANCE, at_target


def declare_all(node, parameters) -> dict:
    """Declare (name, default, description) triples on `node`; their values by name."""
    from rcl_interfaces.msg import ParameterDescriptor

    return {name: node.declare_parameter(name, default, ParameterDescriptor(description=text)).value
            for name, default, text in parameters}


def joint_sample(node, msg, joint_names):
    """(θ, θ̇) of `joint_names` from a JointState (θ̇ zero when it has no velocities), or None (warned)."""
    try:
        idx = [list(msg.name).index(n) for n in joint_names]
    except ValueError:
        node.get_logger().warning("joint_states without the configured joints", throttle_duration_sec=2.0)
        return None
    th = np.array(msg.position)[idx]
    return th, (np.array(msg.velocity)[idx] if len(msg.velocity) else np.zeros(len(idx)))


class Progress:
    """What a controller says while it runs, for a newcomer without the ROS command-line tools: its first
    answer, and (holding a target) when the joints first arrive at it (runs.scenario.at_target: within
    SETTLING_TOLERANCE rad, at rest within AT_REST rad/s, as bench/controller_runs.py counts it)."""

    def __init__(self, node, target=None):
        self.node, self.target = node, None if target is None else np.asarray(target, dtype=float)
        self.first, self.arrived = True, False

    def answered(self, t: float, th, thd) -> None:
        """After answering the state at simulation time t (s) with joint angles th and rates thd."""
        if self.first:
            self.first = False
            self.node.get_logger().info(f"first answer, to the state at t = {t:.6f} s")
        if self.target is not None and not self.arrived and at_target(th, thd, self.target):
            self.arrived = True
            self.node.get_logger().info(f"at the target (joints within {SETTLING_TOLERANCE:g} rad, rates within "
                                        f"{AT_REST:g} rad/s) at t = {t:.6f} s")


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
    import rclpy
    from rclpy.executors import ExternalShutdownException

    try:
        executor.spin()
    except (ExternalShutdownException, KeyboardInterrupt):
        pass
    except Exception:  # noqa: BLE001 - Ctrl-C shut the context down under the executor: rclpy raises RCLError
        if rclpy.ok():
            raise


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

    from ...harness.loopback import ensure_loopback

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
        try:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        except KeyboardInterrupt:  # the Ctrl-C that ended the loop (rclpy shut the context), raised late: handled
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        rclpy.try_shutdown()
        spinner.join(5.0)
        executor.shutdown()
        node.destroy_node()
    return 0
