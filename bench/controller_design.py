"""The model-based controller against the PD, on the same scenario, in lockstep (evaluate).

    python bench/controller_design.py                        # the docs' figures (12 s of simulation, ~1 min each)
    python bench/controller_design.py --figure docs/figures/lqr_vs_pd.png

Scenario (defaults): config/spinup_beam.yaml — one 8 m aluminium link on a free joint, first
clamped mode 0.46 Hz — with 1 % modal damping and tip sensors at the loop rate (one parameter
file, written to <out>/arm.yaml, for the sim and the LQG's design); a 0.5 rad move in 2 s, 12 s
of simulation. `pd_controller` tracks a minimum-jerk angle of the same duration with
kp = 200, kd = 100 (the best-settling of a small grid; docs/linear.md); `lqr_controller` (designed
on the linear model, planned move) tracks its plan. Both get every state's answer in lockstep, so
the figures are the same on every machine. Printed: evaluate's metrics side by side, the peak tip
vibration after the move (from 1 s after its end), and the ratios.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default=str(ROOT / "config" / "spinup_beam.yaml"))
    p.add_argument("--target", type=float, default=0.5, help="rad, joint 1 (default 0.5)")
    p.add_argument("--move-time", type=float, default=2.0, help="s (default 2)")
    p.add_argument("--duration", type=float, default=12.0, help="s of simulation (default 12)")
    p.add_argument("--damping", type=float, default=0.01, help="modal damping ratio of the link (default 0.01)")
    p.add_argument("--kp", type=float, default=200.0)
    p.add_argument("--kd", type=float, default=100.0)
    p.add_argument("--out", default=None, help="directory for the two evaluations (default: a temporary one)")
    p.add_argument("--figure", default=None, help="PNG of both runs in one plot")
    a = p.parse_args(argv)
    from machine import machine

    from flexarm_ros.evaluate import METRICS, Scenario, evaluate
    from flexarm_ros.runs.run_data import read_run

    import yaml

    out = Path(a.out or tempfile.mkdtemp(prefix="controller_design_"))
    out.mkdir(parents=True, exist_ok=True)
    # one parameter file for the sim and the model-based controller: the arm as it is (its damping included)
    doc = yaml.safe_load(Path(a.config).read_text())
    params = doc["/**"]["ros__parameters"] if "/**" in doc else next(iter(doc.values()))["ros__parameters"]
    for link in params["links"]:
        params[link]["damping_ratio"] = a.damping
    params["sensor_rate"] = params["publish_rate"]  # tip samples at every state: the LQG feeds them back
    arm = out / "arm.yaml"
    arm.write_text(yaml.safe_dump(doc))
    sc = Scenario(target=[a.target], duration=a.duration)
    tgt = "'{target}'"
    controllers = {
        "pd_controller": (f"{sys.executable} -m flexarm_ros.pd_controller --ros-args -p joint_names:='[joint1]' "
                          f"-p target:={tgt} -p kp:='[{a.kp}]' -p kd:='[{a.kd}]' -p k_tip:='[0.0]' "
                          f"-p link_names:='[link1]' -p link_lengths:='[8.0]' -p move_time:={a.move_time}"),
        "lqr_controller": (f"{sys.executable} -m flexarm_ros.lqr_controller --ros-args -p config:={arm} "
                           f"-p target:={tgt} -p move_time:={a.move_time}"),
    }
    results, runs = {}, {}
    print(machine(), flush=True)
    for name, cmd in controllers.items():
        print(f"running {name} in lockstep against the sim ({a.duration:g} s of simulation; evaluate's output in "
              f"{out / name}) ...", file=sys.stderr, flush=True)
        res = evaluate(sc, cmd, str(arm), out / name)
        results[name] = res.metrics
        cols, data = read_run(str(out / name / "bag"))
        keep = np.r_[True, np.diff(data[:, 0]) > 0]
        runs[name] = (cols, data[keep])
    after = a.move_time + 1.0
    vib = {}
    for name, (cols, data) in runs.items():
        sel = data[:, 0] >= after
        vib[name] = float(np.nanmax(np.abs(data[sel, cols.index("tip_v1")]))) if sel.any() else float("nan")
    print(f"scenario: {Path(a.config).name} (damping {a.damping:g}), 0 → {a.target} rad in {a.move_time} s, "
          f"{a.duration} s, lockstep\n")
    print("| metric | pd_controller | lqr_controller | what |\n|---|---|---|---|")
    for k, what in METRICS.items():
        print(f"| {k} | {results['pd_controller'][k]:.4g} | {results['lqr_controller'][k]:.4g} | {what} |")
    print(f"| tip_vibration_after_move | {vib['pd_controller']:.4g} | {vib['lqr_controller']:.4g} | "
          f"m, peak |v(L)| from {after:g} s on |")
    pd, lq = results["pd_controller"], results["lqr_controller"]
    print(f"\nratios PD / LQR: residual_tip_rms {pd['residual_tip_rms'] / lq['residual_tip_rms']:.3g}, "
          f"tip_vibration_after_move {vib['pd_controller'] / vib['lqr_controller']:.3g}, "
          f"settling_time {pd['settling_time'] / lq['settling_time']:.3g}")
    if a.figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        # linear axes throughout (a symlog axis made the sinusoidal vibration look square): the tip
        # deflection over the whole run, and again from 1 s after the move in mm, where the residual is
        fig, axes = plt.subplots(4, 1, figsize=(7.5, 9.5), dpi=110, sharex=True)
        after = a.move_time + 1.0
        for name, (cols, data) in runs.items():
            t = data[:, 0]
            axes[0].plot(t, data[:, cols.index("theta1")], label=name)
            axes[1].plot(t, data[:, cols.index("tip_v1")], label=name)
            late = t >= after
            axes[2].plot(t[late], 1e3 * data[late, cols.index("tip_v1")], label=name)
            axes[3].plot(t, data[:, cols.index("tau1")], label=name)
        # the zoom is scaled to the smaller residual, so that both show; the larger one is clipped, its peak said
        peaks = {name: float(np.abs(data[data[:, 0] >= after, cols.index("tip_v1")]).max())
                 for name, (cols, data) in runs.items()}
        lim = 1.6e3 * min(peaks.values())
        axes[2].set_ylim(-lim, lim)
        clipped = [f"{name}: peak {1e3 * v:.3g} mm, clipped" for name, v in peaks.items() if 1e3 * v > lim]
        if clipped:
            axes[2].text(0.01, 0.04, "; ".join(clipped), transform=axes[2].transAxes, fontsize=7)
        axes[0].axhline(a.target, color="k", lw=0.8, ls="--", label="target")
        axes[1].axvspan(after, t[-1], color="0.9", zorder=0, label="zoomed below")
        labels = ("θ1 [rad]", "tip deflection v(L) [m]", f"v(L) from t = {after:g} s [mm]", "τ1 [N m]")
        for ax, label in zip(axes, labels):
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8, loc="upper right")
        axes[-1].set_xlabel("t [s] (simulation time, lockstep)")
        axes[0].set_title(f"{Path(a.config).name}: 0 → {a.target} rad in {a.move_time} s, PD vs LQG")
        fig.tight_layout()
        fig.savefig(a.figure)
        print(f"wrote {a.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
