"""Offline run of a configuration with a manoeuvre, written to CSV (no ROS needed).

    python -m flexarm_ros.offline --config config/thin_arm.yaml --maneuver paper --out thin.csv

Columns (SI): t [s]; theta<i> [rad]; theta_dot<i> [rad/s]; tau<i> [N m] (the joint
torques the prescribed motion needs); tip_u<i>, tip_v<i> [m] (axial and
transverse tip deflection of link i in its own body frame); root_moment<i>
[N m]; root_shear<i> [N]; tip_x, tip_y [m] (end effector, world frame).
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from dataclasses import replace

import numpy as np

from .core.chain import ChainModel
from .core.config import ChainParams, ConfigError, load_yaml
from .core.integrators import GeneralizedAlpha, SimulationFault, reference_prescribed
from .core.trajectories import paper_maneuver, spinup_maneuver

#: fixed steps that meet 1 % of the peak tip deflection on the paper's cases (see bench/)
DEFAULT_DT = {"thin": 0.01, "thick": 0.005}


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="offline", description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default=None, help="parameter YAML (default: the paper's thin arm)")
    p.add_argument("--maneuver", choices=("paper", "spinup"), default="paper",
                   help="paper: joint 1 deploys 90°→0° while joint 2 spins up; spinup: joint 1 spins up")
    p.add_argument("--Ts", type=float, default=15.0, help="manoeuvre time T_s, s (default 15)")
    p.add_argument("--omega-s", type=float, default=None,
                   help="final spin rate ω_s, rad/s (default: 1 for links ≥ 1 m, 100 for shorter)")
    p.add_argument("--t-end", type=float, default=20.0, help="run length, s (default 20)")
    p.add_argument("--theory", choices=("euler_bernoulli", "timoshenko"), default=None,
                   help="override every link's beam theory")
    p.add_argument("--stiffening", choices=("on", "off"), default=None, help="override the stiffening model")
    p.add_argument("--modes", type=int, default=None, help="override the number of modes per field")
    p.add_argument("--basis", choices=("eigen", "eigen+static"), default=None, help="override the bending basis")
    p.add_argument("--dt", type=float, default=None, help="fixed step, s (default 0.01 thin, 0.005 thick)")
    p.add_argument("--reference", action="store_true", help="use the adaptive Radau reference instead")
    p.add_argument("--every", type=int, default=1, help="write every k-th step (default 1)")
    p.add_argument("--out", default="offline.csv", help="CSV file to write (default offline.csv)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def configure(args) -> ChainParams:
    chain = load_yaml(args.config) if args.config else load_yaml(default_config())
    changes = {}
    if args.theory:
        changes["theory"] = args.theory
    if args.modes is not None:
        changes["modes"] = args.modes
    if args.basis:
        changes["basis"] = args.basis
    if changes:
        chain = chain.with_links(**changes)
    if args.stiffening:
        chain = replace(chain, stiffening=args.stiffening == "on").validated()
    return chain


def default_config() -> str:
    from pathlib import Path

    here = Path(__file__).resolve().parent
    # source tree, then an install prefix (<prefix>/lib/pythonX.Y/site-packages/flexarm_ros)
    candidates = [here.parent / "config" / "thin_arm.yaml"]
    candidates += [p / "share" / "flexarm_ros" / "config" / "thin_arm.yaml" for p in here.parents[2:4]]
    for c in candidates:
        if c.is_file():
            return str(c)
    try:
        from ament_index_python.packages import get_package_share_directory

        return str(Path(get_package_share_directory("flexarm_ros")) / "config" / "thin_arm.yaml")
    except Exception:  # noqa: BLE001
        raise ConfigError("config: no default thin_arm.yaml found; pass --config") from None


def is_thick(chain: ChainParams) -> bool:
    return min(lk.length for lk in chain.links) < 1.0


def motion_for(args, chain: ChainParams):
    N = len(chain.links)
    omega_s = args.omega_s if args.omega_s is not None else (100.0 if is_thick(chain) else 1.0)
    if args.maneuver == "paper":
        return paper_maneuver(N, args.Ts, omega_s)
    return spinup_maneuver(N, args.Ts, omega_s)


def columns(N: int) -> list[str]:
    cols = ["t"]
    for name in ("theta", "theta_dot", "tau", "tip_u", "tip_v", "root_moment", "root_shear"):
        cols += [f"{name}{i + 1}" for i in range(N)]
    return cols + ["tip_x", "tip_y"]


def row(model: ChainModel, t, Q, Qd, tau) -> list[float]:
    o = model.outputs(t, Q, Qd)
    return [t, *o.theta, *o.theta_dot, *tau, *o.tip_u, *o.tip_v, *o.root_moment, *o.root_shear, *o.tip_position]


def run(args) -> tuple[list[str], np.ndarray, dict]:
    """Run the manoeuvre; returns (column names, data (rows, cols), info)."""
    chain = configure(args)
    model = ChainModel(chain)
    motion = motion_for(args, chain)
    N = len(chain.links)
    dt = args.dt or DEFAULT_DT["thick" if is_thick(chain) else "thin"]
    n_steps = int(round(args.t_end / dt))
    info = {"dt": dt, "n_dof": model.n_dof, "fault": ""}
    t0 = time.perf_counter()
    rows = []
    if args.reference:
        t = np.arange(0, n_steps + 1, args.every) * dt
        ts, Q, Qd, tau = reference_prescribed(model, t, motion)
        rows = [row(model, *r) for r in zip(ts, Q, Qd, tau)]
    else:
        ga = GeneralizedAlpha(model, dt)
        st = ga.initial_state(np.zeros(model.n_dof), motion=motion)
        rows.append(row(model, st.t, st.Q, st.Qd, st.tau))
        bar = None
        if not args.quiet:
            from tqdm import tqdm

            bar = tqdm(total=n_steps, unit="step", desc="offline", file=sys.stderr)
        try:
            for k in range(1, n_steps + 1):
                ga.step(st, motion=motion)
                if k % args.every == 0:
                    rows.append(row(model, st.t, st.Q, st.Qd, st.tau))
                if bar is not None and k % 50 == 0:
                    bar.update(50)
        except SimulationFault as exc:
            info["fault"] = str(exc)
        finally:
            if bar is not None:
                bar.close()
        info["unconverged_steps"] = ga.unconverged_steps
    info["wall_s"] = time.perf_counter() - t0
    return columns(N), np.array(rows), info


def write_csv(path: str, cols: list[str], data: np.ndarray) -> None:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in data:
            w.writerow([f"{v:.10g}" for v in r])


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    for name in ("Ts", "t_end"):
        v = getattr(args, name)
        if not (math.isfinite(v) and v > 0):
            print(f"offline: --{name.replace('_', '-')}: must be > 0, got {v}", file=sys.stderr)
            return 2
    try:
        cols, data, info = run(args)
    except ConfigError as exc:
        print(f"offline: configuration error: {exc}", file=sys.stderr)
        return 1
    write_csv(args.out, cols, data)
    msg = f"wrote {len(data)} rows to {args.out} (dt = {info['dt']:g} s, {info['n_dof']} dof, " \
          f"{info['wall_s']:.2f} s wall, real-time factor {args.t_end / info['wall_s']:.1f})"
    print(msg, file=sys.stderr)
    if info["fault"]:
        print(f"offline: stopped early: {info['fault']}", file=sys.stderr)
        return 3
    return 0


if __name__ == "__main__":
    sys.exit(main())
