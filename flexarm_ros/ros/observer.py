"""evaluate's own node on the run's domain: the scenario's reference trajectory published before the
controller starts, /clock followed for the progress bar and the end of the run."""
from __future__ import annotations

import sys
import time
from ..harness.loopback import ensure_loopback


def reference_message(scenario):
    """The scenario's trajectory as a trajectory_msgs/JointTrajectory (header stamp 0: from the first state)."""
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    times, P, V = scenario.reference_points()
    msg = JointTrajectory()
    msg.joint_names = list(scenario.joint_names or [f"joint{i + 1}" for i in range(P.shape[1])])
    for k, tk in enumerate(times):
        ns = int(round(tk * 1e9))
        pt = JointTrajectoryPoint(positions=P[k].tolist(),
                                  time_from_start=Duration(sec=ns // 10**9, nanosec=ns % 10**9))
        if V is not None:
            pt.velocities = V[k].tolist()
        msg.points.append(pt)
    return msg


class Observer:
    """evaluate's own node (on the run's domain): the scenario's reference trajectory published (reliable,
    transient local) before the controller starts, and /clock for the progress bar."""

    def __init__(self, domain_id: int, reference=None):
        ensure_loopback()
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile
        from rosgraph_msgs.msg import Clock

        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("flexarm_evaluate", context=self.context)
        self.now = 0.0
        self.node.create_subscription(Clock, "/clock", self._clock, 10)
        if reference is not None:
            topic, msg = reference
            pub = self.node.create_publisher(type(msg), topic, QoSProfile(depth=1,
                                                                          durability=DurabilityPolicy.TRANSIENT_LOCAL))
            pub.publish(msg)  # kept by the publisher for a controller that subscribes later
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _clock(self, m) -> None:
        self.now = m.clock.sec + m.clock.nanosec * 1e-9

    def follow(self, sim, ctl, t_end: float, progress: bool) -> None:
        """Until the sim logs that it reached end_time (lockstep: at exactly t_end) or a fault (it then holds
        its last state for ever: the run ends there, the fault counted in the metrics), with a progress bar
        of simulation time read from /clock."""
        bar = None
        if progress:
            from tqdm import tqdm

            # tqdm redraws at most every mininterval s (a log file, not a terminal: every 10 s, not at every spin)
            bar = tqdm(total=t_end, unit="s sim", bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} s sim [{elapsed}]",
                       mininterval=0.1 if sys.stderr.isatty() else 10.0)
        try:
            while not any(mark in (text := sim.output()) for mark in ("end_time reached", "]: fault: ")):
                self.executor.spin_once(timeout_sec=0.1)
                if bar is not None:
                    bar.update(min(self.now, t_end) - bar.n)
                if not sim.alive():
                    raise RuntimeError(f"the sim exited with {sim.returncode}:\n{sim.tail()}")
                if not ctl.alive() and ctl.returncode != 0:
                    raise RuntimeError(f"the controller exited with {ctl.returncode} at t = {self.now:.3f} s "
                                       "(its log: controller.log)")
            if bar is not None:
                bar.update((t_end if "end_time reached" in text else min(self.now, t_end)) - bar.n)
            time.sleep(0.3)  # the recorder holds samples 0.2 s to order them
        finally:
            if bar is not None:
                bar.close()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)
