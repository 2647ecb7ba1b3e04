"""An offline run: a configured arm through a prescribed manoeuvre, fixed step (with a step-doubling
error estimate that refines it) or the adaptive reference. No ROS; the `offline` command writes it.

Columns (SI): t [s]; theta<i> [rad]; theta_dot<i> [rad/s]; tau<i> [N m] (the joint torques the
prescribed motion needs); tip_u<i>, tip_v<i> [m] (axial and transverse tip deflection of link i in its
own body frame); root_moment<i> [N m]; root_shear<i> [N]; tip_x, tip_y [m] (end effector, world frame).

    from flexarm_ros.runs.offline import OfflineOptions, run
    cols, data, info = run(OfflineOptions(config="config/thick_arm.yaml", theory="timoshenko", t_end=5.0))
"""
from __future__ import annotations

import csv
import sys
import time
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from ..core.chain import ChainModel
from ..core.config import ChainParams
from ..core import kernel
from ..core.integrators import reference_prescribed
from ..core.trajectories import paper_maneuver, spinup_maneuver
from . import run_data


@dataclass
class OfflineOptions:
    """What to run (the `offline` command's options, by the same names)."""

    config: str | None = None        #: parameter YAML; None: the shipped thin arm
    set: dict | None = None          #: {sim parameter name: value} on top of it (core.arm's grammar)
    maneuver: str = "paper"          #: paper (joint 1 deploys 90° → 0° while joint 2 spins up) or spinup
    Ts: float = 15.0                 #: manoeuvre time T_s, s
    omega_s: float | None = None     #: final spin rate ω_s, rad/s (None: 1 for links ≥ 1 m, 100 for shorter)
    t_end: float = 20.0              #: run length, s
    theory: str | None = None        #: override every link's beam theory
    stiffening: str | None = None    #: "on" / "off": override the stiffening model
    modes: int | None = None         #: override the modes per field
    basis: str | None = None         #: override the bending basis
    paper_basis: bool = False        #: the paper's discretisation: basis eigen, 3 modes
    dt: float | None = None          #: fixed step, s (None: default_dt, refined by the error estimate)
    no_estimate: bool = False        #: skip the step-doubling estimate and the refinement it drives
    reference: bool = False          #: the adaptive Radau reference instead
    every: int = 1                   #: keep every k-th step
    quiet: bool = True               #: no progress bar


#: the default step resolves the manoeuvre, not the arm's size: T_s / STEPS_PER_TS, and at most
#: SPIN_ANGLE_PER_STEP rad of the final spin per step (the outer link's forced oscillation at ω_s);
#: on the paper's cases that is 10 ms (thin, ω_s = 1) and 5 ms (thick, ω_s = 100), 1 % of peak (bench/),
#: and it scales with the manoeuvre: T_s = 0.15 s, ω_s = 10⁴ rad/s gets 50 µs
STEPS_PER_TS = 1500
SPIN_ANGLE_PER_STEP = 0.5
#: a step-doubling error estimate above this fraction of the peak is warned about
WARN_ERROR = 0.01
#: without --dt the step is halved until the estimate is below this: a third of the 1 % claim, since on
#: a fast manoeuvre (thick arm, T_s = 0.15 s) the estimate read 1.2 % where the error was 4 % (the link
#: modes it rings are not yet in the asymptotic regime)
TARGET_ERROR = 0.003
MAX_HALVINGS = 6


def default_dt(Ts: float, omega_s: float) -> float:
    """Fixed step for a manoeuvre of time scale T_s (s) and final spin rate ω_s (rad/s), s."""
    return min(Ts / STEPS_PER_TS, SPIN_ANGLE_PER_STEP / max(abs(omega_s), 1e-12))


def configure(args):
    """The Arm (core.arm) of --config / --set with the offline options' model choices on every link."""
    from ..core.arm import Arm, arm_values, default_config, set_values

    values = arm_values(args.config or default_config(), getattr(args, "set", None) or {})
    changes = {}
    if args.theory:
        changes["theory"] = args.theory
    if args.modes is not None:
        changes["modes"] = args.modes
    if args.basis:
        changes["basis"] = args.basis
    if getattr(args, "paper_basis", False):
        changes.update(basis="eigen", modes=3)
    overrides = {f"{link}.{f}": v for link in values["links"] for f, v in changes.items()}
    if args.stiffening:
        overrides["stiffening"] = args.stiffening == "on"
    return Arm.from_values(set_values(values, overrides))


def is_thick(chain: ChainParams) -> bool:
    return min(lk.length for lk in chain.links) < 1.0


def omega_for(args, chain: ChainParams) -> float:
    return args.omega_s if args.omega_s is not None else (100.0 if is_thick(chain) else 1.0)


def motion_for(args, chain: ChainParams):
    N = len(chain.links)
    omega_s = omega_for(args, chain)
    if args.maneuver == "paper":
        return paper_maneuver(N, args.Ts, omega_s)
    return spinup_maneuver(N, args.Ts, omega_s)


columns = run_data.columns


def row(model: ChainModel, t, Q, Qd, tau) -> np.ndarray:
    """One row of `columns` at a state (its outputs assembled)."""
    o = model.outputs(t, Q, Qd)
    return run_data.row(t, o.theta, o.theta_dot, tau, o)


def integrate(model: ChainModel, motion, dt: float, t_end: float, every: int = 1, bar=None, settings=None):
    """Fixed-step run: (rows of `row`, fault text, unconverged steps), the stepper of `settings`
    (core.simulator.SimSettings: the arm's rho_inf, max_iterations, divergence_limit; None: the defaults)
    at step dt, through the engine's run of a known input (GeneralizedAlpha.run: on a compiled model the
    loop over steps is compiled), in chunks of BAR_CHUNK steps when a progress bar is shown."""
    from ..core.simulator import SimSettings

    n_steps = int(round(t_end / dt))
    ga = (settings or SimSettings()).stepper(model, dt)
    st = ga.initial_state(np.zeros(model.n_dof), motion=motion)
    N = model.layout.n_joints
    lay = kernel.output_layout(N)
    chunk = n_steps if bar is None else max(every, BAR_CHUNK - BAR_CHUNK % every)
    done, fault, parts = 0, "", [np.array([row(model, st.t, st.Q, st.Qd, st.tau)])]
    while done < n_steps and not fault:
        n = min(chunk, n_steps - done)
        t, Q, Qd, out, exc = ga.run(st, n, motion=motion, every=every)
        o = SimpleNamespace(**{k: out[:, lay[k]] for k in ("tip_u", "tip_v", "root_moment", "root_shear",
                                                           "tip_position")})
        parts.append(run_data.rows(t, Q[:, :N], Qd[:, :N], out[:, lay["tau"]], o))
        done += n
        fault = str(exc) if exc is not None else ""
        if bar is not None:
            bar.update(n)
    return list(np.concatenate(parts)), fault, ga.unconverged_steps


#: steps per engine call when a progress bar is shown (it moves between calls)
BAR_CHUNK = 2000


def step_doubling_error(cols, fine: np.ndarray, coarse: np.ndarray) -> float:
    """Estimated error of the fine run (step dt) from the coarse one (2·dt), fraction of each signal's peak.

    The α-method is second order, so error(dt) ≈ |x(2dt) − x(dt)| / 3 at the common steps; the worst
    over tip deflections and torques.
    """
    f = fine[::2]
    k = min(len(coarse), len(f))
    worst = 0.0
    for c in cols:
        if c.startswith(("tip_v", "tau")):
            j = cols.index(c)
            peak = np.abs(fine[:, j]).max()
            if peak > 0:
                worst = max(worst, float(np.abs(coarse[:k, j] - f[:k, j]).max() / 3.0 / peak))
    return worst


def run(args) -> tuple[list[str], np.ndarray, dict]:
    """Run the manoeuvre; returns (column names, data (rows, cols), info).

    Without --dt, the step starts at default_dt(T_s, ω_s) and is halved (up to MAX_HALVINGS times) until
    the step-doubling estimate is below TARGET_ERROR: each refinement's coarse run is the previous
    one, so the estimate costs one extra run at 2·dt. info["error_estimate"] is reported with every run.
    """
    arm = configure(args)
    chain, model = arm.chain, arm.model
    motion = motion_for(args, chain)
    N = len(chain.links)
    cols = columns(N)
    dt = args.dt or default_dt(args.Ts, omega_for(args, chain))
    info = {"dt": dt, "n_dof": model.n_dof, "fault": "", "error_estimate": float("nan")}
    t0 = time.perf_counter()
    if args.reference:
        n_steps = int(round(args.t_end / dt))
        t = np.arange(0, n_steps + 1, args.every) * dt
        ts, Q, Qd, tau = reference_prescribed(model, t, motion)
        data = np.array([row(model, *r) for r in zip(ts, Q, Qd, tau)])
        info["wall_s"] = time.perf_counter() - t0
        return cols, data, info
    estimate = not getattr(args, "no_estimate", False)
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=int(round(args.t_end / dt)), unit="step", desc="offline", file=sys.stderr)
    try:
        coarse = None
        if estimate:
            rows, fault, _ = integrate(model, motion, 2 * dt, args.t_end, settings=arm.settings)
            coarse = None if fault else np.array(rows)
        for halving in range(MAX_HALVINGS + 1):
            rows, info["fault"], info["unconverged_steps"] = integrate(model, motion, dt, args.t_end, 1, bar,
                                                                       arm.settings)
            data = np.array(rows)
            info["dt"] = dt
            if info["fault"] or not estimate:
                break
            info["error_estimate"] = (step_doubling_error(cols, data, coarse) if coarse is not None
                                      else float("inf"))
            if info["error_estimate"] <= TARGET_ERROR or args.dt is not None or halving == MAX_HALVINGS:
                break
            coarse, dt = data, dt / 2
            if bar is not None:
                bar.reset(total=int(round(args.t_end / dt)))
    finally:
        if bar is not None:
            bar.close()
    info["wall_s"] = time.perf_counter() - t0
    return cols, data[:: args.every] if args.every > 1 else data, info


def write_csv(path: str, cols: list[str], data: np.ndarray) -> None:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in data:
            w.writerow([f"{v:.10g}" for v in r])
