"""Regenerate the paper's Figures 3–10 as PNGs (four models overlaid, thin and thick arm).

    python -m flexarm_ros.figures --out docs/figures

Fig. 3/7: tip deflection of the inner link, 4/8: of the outer link (each in its
own body frame); 5/9: torque at the inner joint, 6/10: at the junction joint.
3–6 are the thin arm (L = 8 m, ω_s = 1 rad/s), 7–10 the thick one (L = 0.25 m,
ω_s = 100 rad/s). A summary of peaks goes to <out>/summary.json. The curves are the converged
discretisation (eigen+static, 2 modes) unless --paper-basis asks for the paper's (eigen, 3 modes).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from .core.arm import default_config
from .runs.offline import OfflineOptions, run

MODELS = [("euler_bernoulli", "on", "EB stiffened", "-"), ("euler_bernoulli", "off", "EB un-stiffened", "--"),
          ("timoshenko", "on", "Timoshenko stiffened", "-."), ("timoshenko", "off", "Timoshenko un-stiffened", ":")]
FIGS = [  # (figure, case, column, ylabel, title)
    (3, "thin", "tip_v1", "tip deflection v1(L1) [m]", "Tip deflection of inner link, thin arm"),
    (4, "thin", "tip_v2", "tip deflection v2(L2) [m]", "Tip deflection of outer link, thin arm"),
    (5, "thin", "tau1", "τ1 [N m]", "Torque at inner joint, thin arm"),
    (6, "thin", "tau2", "τ2 [N m]", "Torque at junction joint, thin arm"),
    (7, "thick", "tip_v1", "tip deflection v1(L1) [m]", "Tip deflection of inner link, thick arm"),
    (8, "thick", "tip_v2", "tip deflection v2(L2) [m]", "Tip deflection of outer link, thick arm"),
    (9, "thick", "tau1", "τ1 [N m]", "Torque at inner joint, thick arm"),
    (10, "thick", "tau2", "τ2 [N m]", "Torque at junction joint, thick arm"),
]


def config_path(case: str) -> str:
    return str(Path(default_config()).with_name(f"{case}_arm.yaml"))


def run_all(t_end: float, quiet: bool, paper_basis: bool = False):
    runs = {}
    for case in ("thin", "thick"):
        for theory, stiff, label, _ in MODELS:
            cols, data, info = run(OfflineOptions(config=config_path(case), theory=theory, stiffening=stiff,
                                                  t_end=t_end, no_estimate=True, paper_basis=paper_basis))
            runs[case, label] = (cols, data, info)
            if not quiet:
                print(f"{case:5s} {label:24s} {info['wall_s']:.2f} s wall", file=sys.stderr)
    return runs


#: figures whose fast oscillation (the thick arm's first modes, tens of Hz) a 20 s axis draws as a solid band:
#: an inset shows ZOOM_WINDOW s of it near the end, where the four models' phases can be told apart
ZOOMED = (7, 8, 9)
ZOOM_WINDOW = 0.1


def _zoom(zoom, ax, runs, case, col, ylabel, t_end: float) -> None:
    """ZOOM_WINDOW s near the end of the run on the axes `zoom`, the window shaded on `ax`."""
    t1 = 0.95 * t_end
    t0 = t1 - ZOOM_WINDOW
    for _, _, label, ls in MODELS:
        cols, data, _ = runs[case, label]
        keep = (data[:, 0] >= t0) & (data[:, 0] <= t1)
        zoom.plot(data[keep, 0], data[keep, cols.index(col)], ls, lw=1.3, marker=".", ms=3)
    ax.axvspan(t0, t1, color="k", alpha=0.25, zorder=3)
    zoom.set_title(f"zoom: t = {t0:.2f} … {t1:.2f} s (shaded above), one marker per output sample", fontsize=8)
    zoom.set_xlabel("t [s]")
    zoom.set_ylabel(ylabel, fontsize=8)
    zoom.grid(True, alpha=0.3)


def rounded(x: float, digits: int = 4) -> float:
    """x to `digits` significant digits."""
    return float(f"{float(x):.{digits - 1}e}")


def plot(runs, out: Path) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    summary = {}
    for fig, case, col, ylabel, title in FIGS:
        if fig in ZOOMED:
            f, (ax, zoom) = plt.subplots(2, 1, figsize=(6.4, 6.0), dpi=110, height_ratios=(2, 1))
        else:
            f, ax = plt.subplots(figsize=(6.4, 4.0), dpi=110)
        for _, _, label, ls in MODELS:
            cols, data, info = runs[case, label]
            j = cols.index(col)
            ax.plot(data[:, 0], data[:, j], ls, label=label, lw=1.4)
            # 4 significant digits (as printed): the tracked summary.json does not change with the last
            # digits a machine's floating point gives
            summary.setdefault(f"fig{fig}", {})[label] = {
                "quantity": ylabel, "peak_abs": rounded(np.abs(data[:, j]).max()), "final": rounded(data[-1, j]),
                "fault": info["fault"]}
        if fig in ZOOMED:
            _zoom(zoom, ax, runs, case, col, ylabel, t_end=float(runs[case, MODELS[0][2]][1][-1, 0]))
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(f"Fig. {fig}: {title}")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        f.tight_layout()
        f.savefig(out / f"fig{fig}.png")
        plt.close(f)
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="figures", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="docs/figures", help="output folder (default docs/figures)")
    p.add_argument("--t-end", type=float, default=20.0, help="run length, s (default 20)")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--paper-basis", action="store_true",
                   help="draw the paper's discretisation (basis eigen, 3 modes) instead of the converged default")
    args = p.parse_args(argv)
    summary = plot(run_all(args.t_end, args.quiet, args.paper_basis), Path(args.out))
    for fig, rows in summary.items():
        quantity = next(iter(rows.values()))["quantity"]
        print(f"{fig}: peak |{quantity.replace(' [', '| [', 1)}: "
              + ", ".join(f"{k} {v['peak_abs']:.4g}" for k, v in rows.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
