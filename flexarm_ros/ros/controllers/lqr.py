"""`lqg_controller` (old name `lqr_controller`): a model-based controller in the loop with `sim` — LQR + Kalman estimator (LQG)
designed on the linear model of the arm, with a planned move that ends without vibration.

A thin host (ros/controllers/host.py) of the in-process law control.lqg.LQG, the one a sweep's ``lqg`` case
runs. It reads the arm from the same parameter file as the sim (``config``), designs at start-up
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

from ...core import lqg
from ...core.arm import build_arm
from ...core.config import ConfigError
from .base import run_controller
from .host import ControllerHost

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


def build(p: dict):
    """The LQG of the node's parameters, designed on the arm of `config` (as the sim runs it)."""
    from ...control.lqg import LQG

    if not p["config"]:
        raise ValueError("config: give the arm's parameter file, e.g. -p config:=config/spinup_beam.yaml")
    try:
        arm = build_arm(p["config"])  # the arm the sim runs for this file (core.arm)
    except ConfigError as exc:
        raise ValueError(f"config: {exc}") from None
    N, values = arm.n_joints, arm.values
    target = np.array(p["target"], dtype=float)
    if target.shape != (N,) or not np.all(np.isfinite(target)):
        raise ValueError(f"target: need {N} finite joint angles in rad, got {list(p['target'])}")
    limit = list(p["effort_limit"]) if list(p["effort_limit"]) != [-1.0] else list(values["effort_limit"])
    if len(limit) != N:
        raise ValueError(f"effort_limit: need {N} values (one per joint), got {limit}")
    rate = p["publish_rate"] if p["publish_rate"] > 0 else float(values["publish_rate"])
    sensor_rate = p["sensor_rate"] if p["sensor_rate"] > 0 else float(values["sensor_rate"])
    if p["move_time"] < 0:
        raise ValueError(f"move_time: must be >= 0 s, got {p['move_time']}")
    weights = lqg.LQGWeights(theta_max=p["theta_max"], tip_max=p["tip_max"], tip_rate_max=p["tip_rate_max"],
                             tau_max=tuple(p["tau_max"]), sigma_theta=p["sigma_theta"],
                             sigma_theta_dot=p["sigma_theta_dot"], sigma_tip=p["sigma_tip"],
                             sigma_tau=p["sigma_tau"], sigma_state=p["sigma_state"], design_damping=p["design_damping"])
    every = rate / sensor_rate
    if abs(every - round(every)) > 1e-9 or round(every) < 1:
        raise ValueError(f"sensor_rate: must divide publish_rate ({rate:g} Hz), got {sensor_rate:g} Hz")
    t0 = time.perf_counter()
    design = lqg.design(arm.model, target, 1.0 / rate, modes=int(p["modes"]), use_tip=bool(p["use_tip"]),
                        weights=weights, tip_every=int(round(every)))
    poles = np.abs(np.log(design.closed_loop_poles)) * rate
    text = (f"LQG designed in {time.perf_counter() - t0:.2f} s: {design.mode_hz.size} bending modes kept "
            f"({', '.join(f'{f:.3g}' for f in design.mode_hz)} Hz held), slowest closed-loop pole {poles.min():.3g} "
            f"rad/s, tips {'every 1/' + format(sensor_rate, 'g') + ' s' if design.use_tip else 'off'}"
            + (f", a planned {p['move_time']:g} s move" if p["move_time"] > 0 else ""))
    return LQG(design, limit, move_time=p["move_time"], sensor_period=1.0 / sensor_rate), arm, target, text


def main(args=None) -> int:
    return run_controller(lambda: ControllerHost("lqr_controller", PARAMETERS, build), "lqr_controller", args)


if __name__ == "__main__":
    sys.exit(main())
