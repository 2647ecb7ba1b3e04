"""`lqr_controller`: a model-based controller in the loop with `sim` — LQR + Kalman estimator (LQG)
designed on the linear model of the arm, with a planned move that ends without vibration.

It reads the arm from the same parameter file as the sim (``config``), designs at start-up
(core/lqg.py: reduced modal model, output-weighted LQR, current estimator) and answers every
``/joint_states`` sample with one torque command on ``<sim_node>/effort_commands``, computed from
that sample's joint angles and rates and — at the stamps where the sim publishes them
(every 1/``sensor_rate`` s) — each link's ``tip_deflection`` of the same stamp, so a lockstep run
is deterministic whatever order the topics arrive in. Run the sim with ``sensor_rate`` =
``publish_rate`` to feed back the tips at every sample (docs/linear.md).
"""
from __future__ import annotations

import sys
import time

import numpy as np

from ...control.lqg import tip_due
from ...core import lqg
from ...core.config import ConfigError
from ...core.arm import build_arm
from ..direct import DirectReader, NeverExecuted
from .base import CommandLink, Progress, declare_all, joint_sample, run_controller

from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

_W = lqg.LQGWeights()  # the design's defaults, defined once (core.lqg)

#: (name, default, description); a default of None (or []) means "from the config file" where one exists
PARAMETERS = (
    ("config", "", "the arm's parameter file (the one the sim runs with); required"),
    ("target", [0.0], "joint targets, rad (one per joint)"),
    ("move_time", 2.0, "s of the planned move from the first state to the target (0: a step)"),
    ("modes", 4, "bending modes kept in the design model (the lowest clamped-joint ones)"),
    ("theta_max", _W.theta_max, "rad, joint error that costs as much as tau_max (Bryson)"),
    ("tip_max", _W.tip_max, "m, tip deflection that costs as much as tau_max"),
    ("tip_rate_max", _W.tip_rate_max, "m/s, tip-deflection rate that costs as much as tau_max"),
    ("tau_max", list(_W.tau_max), "N m, torque cost scale, one per joint or one for all"),
    ("effort_limit", [-1.0], "N m per joint, the clamp the estimator assumes ([-1]: the config's effort_limit)"),
    ("use_tip", True, "feed back the tip deflections (else joints only)"),
    ("sensor_rate", -1.0, "Hz of the sim's tip_deflection topics (-1: the config's sensor_rate); a tip sample is "
                          "expected at every stamp that is a multiple of 1/sensor_rate"),
    ("publish_rate", -1.0, "Hz of the sim's joint_states, the controller's sample rate (-1: the config's)"),
    ("sigma_theta", _W.sigma_theta, "rad, encoder noise assumed by the estimator"),
    ("sigma_theta_dot", _W.sigma_theta_dot, "rad/s, joint-rate noise assumed (large: the rate carries unmodelled modes)"),
    ("sigma_tip", _W.sigma_tip, "m, tip-deflection noise assumed"),
    ("sigma_tau", _W.sigma_tau, "N m, torque disturbance assumed per joint"),
    ("design_damping", _W.design_damping, "modal damping ratio the design assumes at least (an undamped model is ill-posed)"),
    ("sigma_state", _W.sigma_state, "m or rad per sample, model error assumed on every state (estimator speed)"),
    ("tip_wait", 0.5, "s of wall time to wait for a due tip sample before answering with the joints alone"),
    ("sim_node", "/flexarm_sim", "the simulator node whose topics to use"),
)


class LQRController(Node):
    def __init__(self, **kwargs):
        super().__init__("lqr_controller", **kwargs)
        p = declare_all(self, PARAMETERS)
        if not p["config"]:
            raise ValueError("config: give the arm's parameter file, e.g. -p config:=config/spinup_beam.yaml")
        try:
            arm = build_arm(p["config"])  # the arm the sim runs for this file (core.arm)
            sim_values, model = arm.values, arm.model
        except ConfigError as exc:
            raise ValueError(f"config: {exc}") from None
        N = model.layout.n_joints
        self.joint_names = list(sim_values["joint_names"])
        self.link_names = list(sim_values["links"])
        target = np.array(p["target"], dtype=float)
        if target.shape != (N,) or not np.all(np.isfinite(target)):
            raise ValueError(f"target: need {N} finite joint angles in rad, got {list(p['target'])}")
        limit = list(p["effort_limit"]) if list(p["effort_limit"]) != [-1.0] else list(sim_values["effort_limit"])
        if len(limit) != N:
            raise ValueError(f"effort_limit: need {N} values (one per joint), got {limit}")
        rate = p["publish_rate"] if p["publish_rate"] > 0 else float(sim_values["publish_rate"])
        self.sensor_rate = p["sensor_rate"] if p["sensor_rate"] > 0 else float(sim_values["sensor_rate"])
        if p["move_time"] < 0:
            raise ValueError(f"move_time: must be >= 0 s, got {p['move_time']}")
        weights = lqg.LQGWeights(theta_max=p["theta_max"], tip_max=p["tip_max"], tip_rate_max=p["tip_rate_max"],
                                 tau_max=tuple(p["tau_max"]), sigma_theta=p["sigma_theta"],
                                 sigma_theta_dot=p["sigma_theta_dot"], sigma_tip=p["sigma_tip"],
                                 sigma_tau=p["sigma_tau"], sigma_state=p["sigma_state"], design_damping=p["design_damping"])
        every = rate / self.sensor_rate
        if abs(every - round(every)) > 1e-9 or round(every) < 1:
            raise ValueError(f"sensor_rate: must divide publish_rate ({rate:g} Hz), got {self.sensor_rate:g} Hz")
        t0 = time.perf_counter()
        self.design = lqg.design(model, target, 1.0 / rate, modes=int(p["modes"]), use_tip=bool(p["use_tip"]),
                                 weights=weights, tip_every=int(round(every)))
        self.law = lqg.LQGController(self.design, limit, move_time=p["move_time"])
        poles = np.abs(np.log(self.design.closed_loop_poles)) * rate
        self.get_logger().info(
            f"designed in {time.perf_counter() - t0:.2f} s: {self.design.mode_hz.size} bending modes kept "
            f"({', '.join(f'{f:.3g}' for f in self.design.mode_hz)} Hz held), slowest closed-loop pole "
            f"{poles.min():.3g} rad/s, sample {1e3 / rate:g} ms, tips {'every 1/' + format(self.sensor_rate, 'g') + ' s' if self.design.use_tip else 'off'}")
        self.tip_wait = float(p["tip_wait"])
        self.tip_period_ns = int(round(1e9 / self.sensor_rate))
        sim = p["sim_node"]
        self.pub = self.create_publisher(Float64MultiArray, f"{sim}/effort_commands", 10)
        self.link = CommandLink(self, self.pub, sim)
        group = NeverExecuted()
        subs = [(self.create_subscription(JointState, "joint_states", self._on_state, 10, callback_group=group),
                 self._on_state)]
        if self.design.use_tip:
            for i, ln in enumerate(self.link_names):
                cb = (lambda m, i=i: self._on_tip(i, m))
                subs.append((self.create_subscription(PointStamped, f"{sim}/{ln}/tip_deflection", cb, 10,
                                                      callback_group=group), cb))
        self.reader = DirectReader(self.context, subs)
        self.tips: dict[int, dict[int, float]] = {}  #: stamp ns → {link index: v(L)}
        self.pending = None  #: (stamp ns, θ, θ̇, wall time) waiting for its tip samples
        self._answered = None
        self._last_stamp = None
        self._warned_tip = False
        self.progress = Progress(self, target)
        move = p["move_time"]
        self.get_logger().info(f"target [{', '.join(f'{x:g}' for x in target)}] rad for [{', '.join(self.joint_names)}]"
                               + (f" after a planned {move:g} s move" if move > 0 else "")
                               + f"; answering every joint_states sample on {sim}/effort_commands")

    # ------------------------------------------------------------------
    def _tip_due(self, stamp_ns: int) -> bool:
        return self.design.use_tip and tip_due(stamp_ns, self.tip_period_ns)

    def _on_tip(self, i: int, msg) -> None:
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        self.tips.setdefault(ns, {})[i] = float(msg.point.y)
        self._try_pending()

    def _on_state(self, msg) -> None:
        sample = joint_sample(self, msg, self.joint_names)
        if sample is None:
            return
        th, thd = sample
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        key = (ns, tuple(th), tuple(thd))
        if key == self._answered or (self.pending is not None and self.pending[0] == ns) or not self.link.ready():
            return  # the same state republished (paused, or waiting in lockstep): answered once; or the sim
            #         cannot hear an answer yet (CommandLink)
        if self.pending is not None:  # a newer state before the old one's tips: answer the old one now
            self._answer(*self.pending[:3], tip=None)
        if self._tip_due(ns):
            self.pending = (ns, th, thd, time.monotonic())
            self._try_pending()
        else:
            self._answer(ns, th, thd, tip=None)

    def _try_pending(self) -> None:
        if self.pending is None:
            return
        ns = self.pending[0]
        got = self.tips.get(ns, {})
        if len(got) == len(self.link_names):
            self._answer(*self.pending[:3], tip=np.array([got[i] for i in range(len(self.link_names))]))

    def on_idle(self) -> None:
        """Called by the loop between waits: a due tip sample that never came must not stall the loop."""
        if self.pending is not None and time.monotonic() - self.pending[3] > self.tip_wait:
            if not self._warned_tip:
                self._warned_tip = True
                self.get_logger().warning(
                    f"no tip_deflection samples at the stamps of joint_states for {self.tip_wait:g} s: answering "
                    f"with the joints alone (does the sim's sensor_rate equal this node's, {self.sensor_rate:g} Hz?)")
            self._answer(*self.pending[:3], tip=None)

    def _answer(self, ns: int, th, thd, tip) -> None:
        self.pending = None
        if self._last_stamp is not None and ns < self._last_stamp:
            self.law.reset()  # the sim was reset: start again from the state it reports
        self._last_stamp = ns
        self._answered = (ns, tuple(th), tuple(thd))
        tau = self.law(th, thd, tip, ns * 1e-9)
        self.pub.publish(Float64MultiArray(data=tau.tolist()))
        self.progress.answered(ns * 1e-9, np.asarray(th), np.asarray(thd))
        for old in [k for k in self.tips if k <= ns]:
            del self.tips[old]


def main(args=None) -> int:
    return run_controller(LQRController, "lqr_controller", args)


if __name__ == "__main__":
    sys.exit(main())
