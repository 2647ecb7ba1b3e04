"""Physics-core benchmark: per paper configuration, the fixed-step path's cost and error.

    python bench/bench_core.py [--t-end 20] [--cases thin,thick]

For {thin, thick} × {EB, Timoshenko} × {stiffened, un-stiffened}, the paper's
manoeuvre (T_s = 15 s) is run with the generalised-α fixed step the
simulator uses offline (10 ms thin, 5 ms thick) and with the adaptive Radau
reference (rtol 1e-7, atol 1e-10 m thin / 1e-13 m thick). Printed: step, real-time factor of the fixed-step
path (simulated s / wall s), the error of each link's peak-normalised tip
deflection and joint torque (max |fixed − ref| / max |ref|), and the
reference's own wall time. Single core; the machine is shared, so the
timings are indicative.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from flexarm_ros.core.chain import ChainModel  # noqa: E402
from flexarm_ros.core.config import ChainParams, LinkParams  # noqa: E402
from flexarm_ros.core.integrators import GeneralizedAlpha, reference_prescribed  # noqa: E402
from flexarm_ros.core.trajectories import paper_maneuver  # noqa: E402
from flexarm_ros.runs.offline import default_dt  # noqa: E402


def links(case: str, theory: str, basis: str = "eigen+static"):
    L = 8.0 if case == "thin" else 0.25
    modes = 2 if basis == "eigen+static" else 3
    return (LinkParams(length=L, area=3.84e-4, inertia=1.5e-7, theory=theory, basis=basis, modes=modes),
            LinkParams(length=L, area=7.3e-5, inertia=8.218e-9, theory=theory, basis=basis, modes=modes))


def run(case, theory, stiff, t_end, dt=None, ref=True, basis="eigen+static"):
    m = ChainModel(ChainParams(links=links(case, theory, basis), stiffening=stiff))
    motion = paper_maneuver(2, 15.0, 1.0 if case == "thin" else 100.0)
    dt = dt or default_dt(15.0, 1.0 if case == "thin" else 100.0)
    ga = GeneralizedAlpha(m, dt)
    st = ga.initial_state(np.zeros(m.n_dof), motion=motion)
    n = int(round(t_end / dt))
    t, tip, tau = np.empty(n), np.empty((n, 2)), np.empty((n, 2))
    w0 = time.perf_counter()
    for k in range(n):
        ga.step(st, motion=motion)
        t[k] = st.t
        tip[k] = m.tip_deflection_rows @ st.Q
        tau[k] = st.tau
    wall = time.perf_counter() - w0
    res = {"dt": dt, "rtf": t_end / wall, "us_per_step": wall / n * 1e6, "n_dof": m.n_dof,
           "unconverged": ga.unconverged_steps}
    if ref:
        w0 = time.perf_counter()
        atol = 1e-10 * (links(case, theory)[0].length / 8.0) ** 2  # 1e-10 m thin, 1e-13 m thick
        _, Qr, _, taur = reference_prescribed(m, t, motion, rtol=1e-7, atol=atol)
        res["ref_wall"] = time.perf_counter() - w0
        tipr = Qr @ m.tip_deflection_rows.T
        res["peak_tip"] = np.abs(tipr).max(0)
        res["err_tip"] = np.abs(tip - tipr).max(0) / np.abs(tipr).max(0)
        res["err_tau"] = np.abs(tau - taur).max(0) / np.abs(taur).max(0)
    return res


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--t-end", type=float, default=20.0)
    p.add_argument("--cases", default="thin,thick")
    p.add_argument("--no-reference", action="store_true")
    p.add_argument("--basis", default="eigen+static", choices=("eigen+static", "eigen"),
                   help="eigen+static with 2 modes (the default) or the paper's eigen with 3")
    a = p.parse_args()
    print(f"paper manoeuvre, T_s = 15 s, {a.t_end:g} s runs, basis {a.basis}; errors relative to each signal's peak")
    print("| case | theory | stiffening | dof | dt [ms] | µs/step | real-time factor | peak tip v1, v2 [m] "
          "| tip error v1, v2 | torque error τ1, τ2 | reference wall [s] | reference / fixed cost |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for case in a.cases.split(","):
        for theory in ("euler_bernoulli", "timoshenko"):
            for stiff in (True, False):
                r = run(case, theory, stiff, a.t_end, ref=not a.no_reference, basis=a.basis)
                fixed_wall = a.t_end / r["rtf"]
                if "ref_wall" in r:
                    tail = (f"{r['peak_tip'][0]:.3g}, {r['peak_tip'][1]:.3g} | {100 * r['err_tip'][0]:.3f} %, "
                            f"{100 * r['err_tip'][1]:.3f} % | {100 * r['err_tau'][0]:.3f} %, {100 * r['err_tau'][1]:.3f} % "
                            f"| {r['ref_wall']:.1f} | {r['ref_wall'] / fixed_wall:.0f}× |")
                else:
                    tail = "– | – | – | – | – |"
                print(f"| {case} | {theory} | {'on' if stiff else 'off'} | {r['n_dof']} | {1000 * r['dt']:g} "
                      f"| {r['us_per_step']:.0f} | {r['rtf']:.1f} | {tail}", flush=True)


if __name__ == "__main__":
    main()
