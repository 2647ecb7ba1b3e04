"""docs/figures/rig_heldout.png: the real Quanser 2-DOF rig's held-out half against the data-sheet and the
calibrated presets, replayed as config/identify_quanser_2dsfl.yaml replays it (docs/lab_arms.md).

    python scripts/rig_figure.py [--out docs/figures/rig_heldout.png] [--window 52:62]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PRESETS = (("data sheet", "quanser_2dof_serial_flexible_link_datasheet.yaml", "tab:orange"),
           ("calibrated", "quanser_2dof_serial_flexible_link.yaml", "tab:blue"))


def replays(window):
    """(the recording, {label: the preset's simulated channels}) over the job's recording up to window's end."""
    from flexarm_ros import identify
    from flexarm_ros.core.config import parameters_from_yaml

    job = identify.job_options(ROOT / "config" / "identify_quanser_2dsfl.yaml")
    out, rec = {}, None
    for label, preset, _ in PRESETS:
        prob = identify.problem_of(job, parameters_from_yaml(str(ROOT / "config" / preset)), segments=[window],
                                   rec=rec)
        rec = prob.recording
        out[label] = prob.simulate()
    return rec, out


def main(argv=None) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures" / "rig_heldout.png"))
    ap.add_argument("--window", default="52:62", help="T0:T1 s inside the held-out half (51–102.17 s)")
    a = ap.parse_args(argv)
    t0, t1 = (float(x) for x in a.window.split(":"))
    rec, sims = replays((t0, t1))
    t = rec.t[: len(next(iter(sims.values()))["theta"])]
    m = t >= t0
    fig, ax = plt.subplots(4, 1, figsize=(10, 9), sharex=True)
    for j in range(2):
        ax[j].plot(t[m], np.degrees(rec.need("gauge_angle")[: t.size][m, j]), "k", lw=1.4, label="rig (measured)")
        for label, _, colour in PRESETS:
            ax[j].plot(t[m], np.degrees(sims[label]["gauge_angle"][m, j]), color=colour, lw=1.0, label=label)
            err = np.degrees(sims[label]["theta"][m, j] - rec.need("theta")[: t.size][m, j])
            ax[2 + j].plot(t[m], err, color=colour, lw=1.0, label=f"{label}, RMS {np.sqrt(np.mean(err ** 2)):.3f}°")
        ax[j].set_ylabel(f"gauge {j + 1} α (°)")
        ax[2 + j].set_ylabel(f"hub {j + 1} error (°)")
        ax[2 + j].legend(fontsize=8, loc="upper right")
    ax[0].legend(fontsize=8, loc="upper right", ncol=3)
    ax[0].set_title("Quanser 2-DOF Serial Flexible Link, held-out half: closed-loop replays through the rig's LQR")
    ax[-1].set_xlabel("t (s)")
    for x in ax:
        x.grid(alpha=0.3)
    fig.tight_layout()
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=80)
    print(a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
