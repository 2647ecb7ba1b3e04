"""Controllers of the kinds a lockstep sim must serve, each run as its own process by the tests:

    python test/lockstep_controllers.py timer   [--period 0.004]   # use_sim_time, a timer (ros2_control_node)
    python test/lockstep_controllers.py changes [--ramp 0.3]       # JointState commands only when they change

timer:   like ros2_control's ros2_control_node on /clock: one update at start (at the first state),
         then one per --period of simulation time from a timer on the node's (sim) clock; each update
         answers with the /joint_states sample stamped now() (waiting for it if it is still queued)
         a PD torque as a JointState effort command stamped now() on /flexarm_sim/joint_commands.
changes: like joint_state_topic_hardware_interface under a position controller: JointState position
         set-points ramping to a target over --ramp s, published (stamped with the state they answer)
         only when they change; once at the target it falls silent, and the sim holds through
         lockstep timeouts.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from flexarm_ros.harness.loopback import ensure_loopback  # noqa: E402

ensure_loopback()

import rclpy  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

NAMES = ["joint1", "joint2"]
TARGET = [1.2, -0.4]
KP, KD = [5.0, 0.5], [0.2, 0.02]


class TimerController(Node):
    def __init__(self, period: float):
        super().__init__("timer_controller", parameter_overrides=[Parameter("use_sim_time", value=True)])
        self.state = None
        self.pub = self.create_publisher(JointState, "/flexarm_sim/joint_commands", 10)
        self.create_subscription(JointState, "/joint_states", self.on_state, 10)
        self.started = False
        self.period = period

        self.due = None  #: sim time (ns) of an update waiting for its state

    def on_state(self, msg):
        self.state = msg
        if not self.started:  # the first update, as ros2_control_node runs one before sleeping
            self.started = True
            self.update()
            self.create_timer(self.period, self.update)
        self.answer()

    def update(self):
        # the timer fires once /clock t_k has arrived; the joint_states sample of t_k was published
        # just before it but may still be queued behind older ones: answer with the sample of now
        self.due = self.get_clock().now().nanoseconds
        self.answer()

    def answer(self):
        s = self.state
        if self.due is None or s is None or s.header.stamp.sec * 1_000_000_000 + s.header.stamp.nanosec != self.due:
            return
        self.due = None
        tau = [KP[i] * (TARGET[i] - s.position[i]) - KD[i] * s.velocity[i] for i in range(2)]
        cmd = JointState(name=NAMES, effort=tau)
        cmd.header.stamp = s.header.stamp  # = now(): the state it answers
        self.pub.publish(cmd)


class ChangesOnly(Node):
    def __init__(self, ramp: float):
        super().__init__("changes_only_client")
        self.ramp = ramp
        self.last = None
        self.pub = self.create_publisher(JointState, "/flexarm_sim/joint_commands", 10)
        self.create_subscription(JointState, "/joint_states", self.on_state, 10)

    def on_state(self, msg):
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        f = min(1.0, t / self.ramp)
        setpoint = [round(1.5707963267948966 + f * (TARGET[0] - 1.5707963267948966), 6), round(f * TARGET[1], 6)]
        if setpoint == self.last:
            return
        self.last = setpoint
        cmd = JointState(name=NAMES, position=setpoint)
        cmd.header.stamp = msg.header.stamp
        self.pub.publish(cmd)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("kind", choices=("timer", "changes"))
    p.add_argument("--period", type=float, default=0.004)
    p.add_argument("--ramp", type=float, default=0.3)
    a, ros_args = p.parse_known_args()
    rclpy.init(args=ros_args)
    node = TimerController(a.period) if a.kind == "timer" else ChangesOnly(a.ramp)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
