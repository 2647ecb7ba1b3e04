"""`controller`: any in-process controller (control.registry) hosted as a ROS node in the loop with `sim`.

The law on the wire is the law in process: the node builds its controller from the registry's spec
(``-p controller:=quanser_lqr:rig``, ``pd:KP,KD``, ``lqg``), and at every state whose stamp is a multiple
of the controller's period it hands it the :class:`~flexarm_ros.control.protocol.Measurement` the sim's
topics give for that stamp and publishes the command it returns:

    θ, θ̇       /joint_states (the sim's joint_position / joint_velocity readings: encoder counts where modelled)
    α          <sim_node>/<link>/root_wrench's moment (the gauges, through their scale_factor) × L/(3EI)
    v(L)       <sim_node>/<link>/tip_deflection's y
    set-point  the `setpoint` parameter

A torque law publishes <sim_node>/effort_commands, a voltage law <sim_node>/voltage_commands (Float64MultiArray).
In lockstep set the sim's lockstep_period to the controller's period: each wait point's state is answered
once, after the sensor samples of its stamp have arrived (or `sensor_wait` s of wall time).
"""
from __future__ import annotations

import sys
import time

import numpy as np

from ...control.protocol import Measurement, check_controller, gauge_per_moment
from ..direct import DirectReader, NeverExecuted
from .base import CommandLink, Progress, declare_all, joint_sample, run_controller

from geometry_msgs.msg import PointStamped, WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

PARAMETERS = (
    ("controller", "quanser_lqr", "the in-process controller, control.registry's grammar: quanser_lqr[:rig | "
                                  ":C1,C2], pd:KP,KD[,PERIOD] or lqg"),
    ("config", "", "the arm's parameter file (joint and link names, the gauges' L/(3EI), lqg's model); empty: "
                   "the shipped calibrated Quanser 2-DOF arm"),
    ("setpoint", [0.0, 0.0], "joint set-points, rad (the Measurement's setpoint; lqg's target)"),
    ("sim_node", "/flexarm_sim", "the simulator node whose topics to use"),
    ("sensor_wait", 0.5, "s of wall time to wait for a due sensor sample before answering with the last one"),
)

DEFAULT_CONFIG = "quanser_2dof_serial_flexible_link.yaml"


class ControllerHost(Node):
    """A protocol controller's ROS host. build(p) → (law, Arm, set-point (N,) rad, text for the start line)
    from the declared parameters p; a ValueError names a bad one. The law's `reads` (if any) names the
    sensor channels it needs besides the joints ("gauge_angle", "tip_v"): the host subscribes to those and, at a
    stamp that carries them (every 1/sensor_rate s of the arm), waits for them before it answers."""

    def __init__(self, name: str = "controller", parameters=PARAMETERS, build=None, **kwargs):
        super().__init__(name, **kwargs)
        from ...core.config import ConfigError

        p = declare_all(self, parameters)
        try:
            law, arm, setpoint, text = (build or _from_registry)(p)
            check_controller(law, arm.settings.dt, arm.n_joints)
        except ConfigError as exc:
            raise ValueError(f"{exc}") from None
        if law.output == "current":
            raise ValueError("controller: a current law needs the drive's torque per amp: use one that returns torques")
        self.law, self.N, self.setpoint = law, arm.n_joints, np.asarray(setpoint, dtype=float)
        self.joint_names, self.link_names = arm.joint_names, arm.link_names
        self.per_moment = gauge_per_moment(arm.model)
        self.period_ns = int(round(law.period * 1e9))
        # the stamps that carry sensor samples: the law's own period for them where it has one, else the arm's
        sensor_period = getattr(law, "sensor_period", None) or arm.host["every"]["sensors"] * arm.settings.dt
        self.sensor_period_ns = int(round(sensor_period * 1e9))
        self.sensor_wait = float(p.get("sensor_wait", p.get("tip_wait", 0.5)))
        reads = tuple(getattr(law, "reads", ("gauge_angle", "tip_v")))
        self.kinds = tuple(k for k, channel in (("root_wrench", "gauge_angle"), ("tip_deflection", "tip_v"))
                           if channel in reads)
        sim = p["sim_node"]
        topic = "voltage_commands" if law.output == "voltage" else "effort_commands"
        self.pub = self.create_publisher(Float64MultiArray, f"{sim}/{topic}", 10)
        self.link = CommandLink(self, self.pub, sim)
        group = NeverExecuted()
        subs = [(self.create_subscription(JointState, "joint_states", self._on_state, 10, callback_group=group),
                 self._on_state)]
        types = {"root_wrench": WrenchStamped, "tip_deflection": PointStamped}
        for i, ln in enumerate(self.link_names):
            for kind in self.kinds:
                cb = (lambda m, i=i, kind=kind: self._on_sensor(kind, i, m))
                subs.append((self.create_subscription(types[kind], f"{sim}/{ln}/{kind}", cb, 10, callback_group=group),
                             cb))
        self.reader = DirectReader(self.context, subs)
        self.sensors: dict[int, dict] = {}     #: stamp ns → {(kind, link): value}
        self.last = {"root_wrench": np.zeros(self.N), "tip_deflection": np.zeros(self.N)}
        self.pending = None                    #: (stamp ns, θ, θ̇, wall time) waiting for its sensor samples
        self._answered = None
        self._started = False
        self.progress = Progress(self, self.setpoint)
        self._warned = False
        self.get_logger().info(f"{text} ({type(law).__name__}, {law.output} out, every {1e3 * law.period:g} ms) for "
                               f"[{', '.join(self.joint_names)}], set-point [{', '.join(f'{x:g}' for x in setpoint)}] "
                               f"rad; answering on {sim}/{topic}")

    # ------------------------------------------------------------------
    @staticmethod
    def _ns(msg) -> int:
        return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec

    def _on_sensor(self, kind: str, i: int, msg) -> None:
        value = float(msg.wrench.torque.z) if kind == "root_wrench" else float(msg.point.y)
        self.sensors.setdefault(self._ns(msg), {})[(kind, i)] = value
        self._try_pending()

    @staticmethod
    def _multiple(ns: int, period_ns: int) -> bool:
        r = ns % period_ns
        return min(r, period_ns - r) < 1000  # to 1 µs, as control.lqg.tip_due

    def _on_state(self, msg) -> None:
        sample = joint_sample(self, msg, self.joint_names)
        if sample is None:
            return
        ns = self._ns(msg)
        th, thd = sample
        key = (ns, tuple(th), tuple(thd))
        if not self._multiple(ns, self.period_ns) or key == self._answered or not self.link.ready() \
                or (self.pending is not None and self.pending[0] == ns):
            return  # between the controller's samples; the same state republished; or the sim cannot hear us yet
        if self.pending is not None:
            self._answer(*self.pending[:3])
        self.pending = (ns, th, thd, time.monotonic())
        self._try_pending()

    def _try_pending(self) -> None:
        if self.pending is None:
            return
        ns = self.pending[0]
        if not self.kinds or not self._multiple(ns, self.sensor_period_ns) \
                or len(self.sensors.get(ns, {})) == len(self.kinds) * self.N:
            self._answer(*self.pending[:3])

    def on_idle(self) -> None:
        if self.pending is not None and time.monotonic() - self.pending[3] > self.sensor_wait:
            if not self._warned:
                self._warned = True
                self.get_logger().warning(f"no {' / '.join(self.kinds)} samples at the stamps of joint_states for "
                                          f"{self.sensor_wait:g} s: answering with the last ones (does the sim's "
                                          f"sensor_rate equal the arm's, {1e9 / self.sensor_period_ns:g} Hz?)")
            self._answer(*self.pending[:3])

    def _answer(self, ns: int, th, thd) -> None:
        self.pending = None
        got = self.sensors.get(ns, {})
        for kind in self.last:
            for i in range(self.N):
                if (kind, i) in got:
                    self.last[kind][i] = got[(kind, i)]
        m = Measurement(ns * 1e-9, np.asarray(th, dtype=float), np.asarray(thd, dtype=float),
                        self.last["root_wrench"] * self.per_moment, self.last["tip_deflection"].copy(),
                        self.setpoint.copy())
        if not self._started or (self._answered is not None and ns < self._answered[0]):
            self.law.reset(m)  # the first state, or the sim was reset: start again from what it reports
            self._started = True
        self._answered = (ns, tuple(th), tuple(thd))
        u = np.asarray(self.law(m), dtype=float)
        self.pub.publish(Float64MultiArray(data=u.tolist()))
        self.progress.answered(ns * 1e-9, m.theta, m.theta_dot)
        for old in [k for k in self.sensors if k <= ns]:
            del self.sensors[old]


def _from_registry(p: dict):
    """The `controller` node's law: the registry's spec on the arm of `config`."""
    from ...control.registry import Context, factory
    from ...core.arm import build_arm, shipped_config

    arm = build_arm(p["config"] or shipped_config(DEFAULT_CONFIG))
    setpoint = np.array(p["setpoint"], dtype=float)
    if setpoint.shape != (arm.n_joints,) or not np.all(np.isfinite(setpoint)):
        raise ValueError(f"setpoint: need {arm.n_joints} finite joint angles in rad, got {list(p['setpoint'])}")
    period = arm.host["every"]["lockstep"] * arm.settings.dt
    law = factory(p["controller"], Context(period, np.asarray(arm.settings.effort_limit), arm, list(setpoint)))()
    return law, arm, setpoint, p["controller"]


def main(args=None) -> int:
    return run_controller(ControllerHost, "controller", args)


if __name__ == "__main__":
    sys.exit(main())
