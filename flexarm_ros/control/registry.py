"""One registry of in-process controllers (control.protocol) and one grammar for naming them.

identify's --controller, a sweep's ``controller: {in_process: …}``, the controller host node
(``controller_node``) and the examples all build their controller here, so a name means one law:

    text                          mapping                                      the law
    pd:KP,KD[,PERIOD]             {in_process: pd, kp: [..], kd: [..],          the joint PD (control.pd.JointPD);
                                   period: s}                                   one gain or one per joint (';')
    quanser_lqr[:rig | :C1,C2]    {in_process: quanser_lqr,                     Quanser's LQR of the 2-DOF rig with
                                   current_offset: rig | [C1, C2]}              its filters (control.quanser_lqr);
                                                                                the amplifiers' offsets, A
    lqg                           {in_process: lqg, move_time: s, modes: n, …}  the LQG designed on the arm it
                                                                                runs (core.lqg; needs the arm)

A harness says what it knows in a :class:`Context` (its sample period, the joints' effort limits, the arm
and the target); a ConfigError names the bad key or text.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import Any, Callable

from ..core.parameters import ConfigError

NAMES = ("pd", "quanser_lqr", "lqg")
#: the LQG's keys besides in_process (core.lqg.LQGWeights' fields and the design's)
LQG_KEYS = ("move_time", "modes", "use_tip", "theta_max", "tip_max", "tip_rate_max", "tau_max", "sigma_theta",
            "sigma_theta_dot", "sigma_tip", "sigma_tau", "design_damping", "sigma_state")
KEYS = {"pd": ("kp", "kd", "period", "effort_limit"), "quanser_lqr": ("current_offset",), "lqg": LQG_KEYS}
USAGE = "pd:KP,KD[,PERIOD], quanser_lqr[:rig | :C1,C2] or lqg"


@dataclass
class Context:
    """What the harness knows of the run: period s between the controller's calls (pd's default; None:
    1 ms), effort_limit (N,) N m (0: none), the Arm (core.arm) it drives and the target (N,) rad."""

    period: float | None = None
    effort_limit: Any = 0.0
    arm: Any = None
    target: Any = None


def parse(spec) -> dict:
    """The mapping form of a controller spec (text or mapping); ConfigError naming what is malformed."""
    if isinstance(spec, dict):
        out = dict(spec)
        name = out.get("in_process")
        if name not in NAMES:
            raise ConfigError(f"controller.in_process: must be one of {', '.join(NAMES)}, got {name!r}")
        extra = sorted(set(out) - {"in_process", *KEYS[name]})
        if extra:
            raise ConfigError(f"controller.{extra[0]}: not a key of the in-process {name} controller "
                              f"(keys: {', '.join(KEYS[name])})")
        return out
    text = str(spec)
    name, _, rest = text.partition(":")
    if name == "quanser_lqr":
        if not rest:
            return {"in_process": name}
        try:
            offset = "rig" if rest == "rig" else [float(x) for x in rest.split(",")]
        except ValueError:
            offset = []
        if offset != "rig" and len(offset) != 2:
            raise ConfigError(f"{text!r}: write quanser_lqr, quanser_lqr:rig (the recorded rig's amplifier "
                              "offsets) or quanser_lqr:C1,C2 (each amplifier's current offset, A)")
        return {"in_process": name, "current_offset": offset}
    if name == "pd" and rest:
        try:
            vals = [[float(x) for x in p.split(";")] for p in rest.split(",")]
        except ValueError:
            vals = []
        if len(vals) not in (2, 3):
            raise ConfigError(f"{text!r}: write pd:KP,KD or pd:KP,KD,PERIOD (';' between joints)")
        out = {"in_process": name, "kp": vals[0], "kd": vals[1]}
        if len(vals) == 3:
            out["period"] = vals[2][0]
        return out
    if name == "lqg" and not rest:
        return {"in_process": name}
    raise ConfigError(f"{text!r}: one of {USAGE}")


def factory(spec, context: Context | None = None) -> Callable[[], Any]:
    """A factory of fresh controllers (a replay, a case and a node each want their own state)."""
    c = parse(spec)
    ctx = context or Context()
    name = c["in_process"]
    if name == "pd":
        from .pd import JointPD

        n = None if ctx.target is None else len(ctx.target)
        for k in ("kp", "kd"):
            v = c.get(k)
            if not isinstance(v, (list, tuple)) or not v or (n is not None and len(v) not in (1, n)):
                raise ConfigError(f"controller.{k}: need {n or 'N'} gains (one per joint) or one for all, got {v!r}")
        kp, kd = ([float(x) for x in c[k]] * (n if n and len(c[k]) == 1 else 1) for k in ("kp", "kd"))
        period = float(c.get("period", ctx.period or 0.001))
        return partial(JointPD, kp, kd, period, c.get("effort_limit", ctx.effort_limit))
    if name == "quanser_lqr":
        from .quanser_lqr import RIG_CURRENT_OFFSET, QuanserLQR

        offset = c.get("current_offset")
        if offset is None:
            return QuanserLQR
        offset = RIG_CURRENT_OFFSET if offset == "rig" else tuple(float(x) for x in offset)
        if len(offset) != 2:
            raise ConfigError(f"controller.current_offset: need rig or one current offset per amplifier (2), A, "
                              f"got {c['current_offset']!r}")
        return partial(QuanserLQR, current_offset=offset)
    return _lqg(c, ctx)


def _lqg(c: dict, ctx: Context):
    """The LQG designed once on ctx.arm (its nominal values) for ctx.target, sampled every ctx.period."""
    from ..core import lqg
    from .lqg import LQG

    if ctx.arm is None or ctx.target is None or ctx.period is None:
        raise ConfigError("controller.in_process: lqg is designed on the arm it runs: the harness must give the "
                          "arm, the target and the period")
    w = {k: c[k] for k in c if k in lqg.LQGWeights.__dataclass_fields__}
    if "tau_max" in w:
        w["tau_max"] = tuple(w["tau_max"])
    every = ctx.arm.host["every"]
    design = lqg.design(ctx.arm.model, ctx.target, ctx.period, modes=int(c.get("modes", 4)),
                        use_tip=bool(c.get("use_tip", True)), weights=lqg.LQGWeights(**w),
                        tip_every=max(1, round(every["sensors"] / every["lockstep"])))
    sensor_period = every["sensors"] * ctx.arm.settings.dt
    return partial(LQG, design, ctx.effort_limit, move_time=float(c.get("move_time", 0.0)),
                   sensor_period=sensor_period)
