"""What `identify` writes: the overlay, the report, the figure and the JSON summary of a fit."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml

from . import ringing
from .identify import FrequencyFit, Result, flexible_frequencies, replay_through, score


def _values_table(res, stderr=None) -> list[str]:
    lines = ["| parameter | start | fitted | standard error |", "|---|---|---|---|"]
    for n, v in res.values.items():
        se = "" if stderr is None else f"{stderr[n]:.3g}"
        lines.append(f"| `{n}` | {res.start[n]:.5g} | {v:.5g} | {se} |")
    return lines


def _modes(data: dict) -> tuple[list, list]:
    try:
        return flexible_frequencies(data, True, 3), flexible_frequencies(data, False, 3)
    except Exception as exc:  # a report still gets written for a configuration the linearisation refuses
        return [f"({exc})"], []


def write(res: Result, out_dir: Path, checks, units, scans=(), folds=()) -> dict:
    """overlay.yaml, report.md, fit.png, result.json in out_dir; returns the summary (with its text). scans:
    what the scans before the fit chose (calibration.identify.Scan); folds: its cross-validation (Fold)."""
    prob = res.problem
    out_dir = Path(out_dir)
    with open(out_dir / "overlay.yaml", "w", encoding="utf-8") as fh:
        fh.write("# identify's fitted values and what its scans chose: use after the starting configuration\n")
        yaml.safe_dump(res.overlay([s.name for s in scans]), fh, sort_keys=False)
    windows = list(prob.segments) + [tuple(c) for c in checks]
    if checks:  # score the check windows on replays that run through them
        p0, sim0, before = replay_through(prob, res.start, windows)
        p1, sim1, after = replay_through(prob, res.values, windows)
    else:
        p0, sim0, p1, sim1 = prob, res.sim_start, prob, res.sim
        before, after = score(p0, sim0, windows), score(p1, sim1, windows)
    held0, free0 = _modes(prob.configuration(res.start))
    held1, free1 = _modes(prob.configuration(res.values))
    lines = ["# identify report", "", f"Recording `{prob.recording.source}`, {prob.mode.replace('_', ' ')} replay, "
             f"dt {prob.dt:g} s; fitted on {', '.join(f'{a:g}–{b:g} s' for a, b in prob.segments)}"
             + (f", checked on {', '.join(f'{a:g}–{b:g} s' for a, b in checks)}" if checks else "")
             + f". {res.evaluations} replays; cost {res.cost_start:.4g} → {res.cost:.4g} ({res.message}).", ""]
    lines += _values_table(res, res.stderr)
    lines += _scan_lines(scans, "before the fit")
    weak = res.not_identifiable()
    lines += ["", "Not identifiable from these data: " + ("; ".join(weak) if weak else "none (every relative "
              "standard error < 1, every correlation ≤ 0.99)") + ". Standard errors assume white residuals; "
              "a closed-loop replay's are correlated, so they are a lower bound.", ""]
    pairs = strong_correlations(res)
    lines += ["Correlations of the estimates above 0.8 (result.json has them all): "
              + ("; ".join(f"`{a}` – `{b}` {r:+.2f}" for a, b, r in pairs) if pairs else "none") + ".", ""]
    lines += ["## Fit per channel, before → after", "",
              "| window | channel | joint | NRMSE fit % | RMS error | RMS error / RMS signal |", "|---|---|---|---|---|---|"]
    for r0, r1 in zip(before.rows, after.rows):
        seg, c, j = r0[:3]
        scale, unit = units.get(c, (1.0, ""))
        lines.append(f"| {seg[0]:g}–{seg[1]:g} s | {c} | {j + 1} | {r0[3]:.1f} → {r1[3]:.1f} | "
                     f"{r0[4] * scale:.4g} → {r1[4] * scale:.4g} {unit} | {100 * r0[5]:.1f} → {100 * r1[5]:.1f} % |")
    lines += ["", "## First flexible modes, Hz", "",
              f"- joints held: {_fmt(held0)} → {_fmt(held1)}", f"- joints free: {_fmt(free0)} → {_fmt(free1)}"]
    rings = ringing_rows(p0, sim0, sim1, windows)
    if rings:
        lines += ["", "## Ringing after set-point steps (calibration/ringing.py: a damped sinusoid per window, medians)",
                  "", "| window | steps of | gauge | windows | measured f_d Hz, ζ | before | after |",
                  "|---|---|---|---|---|---|---|"]
        for r in rings:
            lines.append(f"| {r['window'][0]:g}–{r['window'][1]:g} s | setpoint {r['steps_of']} | {r['gauge']} | "
                         f"{r['count']} | " + " | ".join(f"{r[k][0]:.4g}, {r[k][1]:.3f}"
                                                        for k in ("measured", "before", "after")) + " |")
    lines += _fold_lines(folds, res, units)
    text = "\n".join(lines) + "\n"
    (out_dir / "report.md").write_text(text, encoding="utf-8")
    _figure(p0, sim0, sim1, out_dir / "fit.png", units, checks, fitted=prob.segments)
    summary = {"values": res.values, "start": res.start, "stderr": res.stderr, "not_identifiable": weak,
               "cost_start": res.cost_start, "cost": res.cost, "evaluations": res.evaluations,
               "scores_before": before.rows, "scores_after": after.rows, "modes_held_after": held1,
               "modes_free_after": free1, "ringing": rings,
               "scans": [_scan_json(sc) for sc in scans],
               "cross_validation": [{"left_out": f.left_out, "fitted_on": f.result.problem.segments,
                                     "values": f.result.values, "scans": [_scan_json(sc) for sc in f.scans],
                                     "scores": f.scores.rows} for f in folds],
               "correlation": {"names": list(res.values), "matrix": np.nan_to_num(res.correlation).tolist()}}
    (out_dir / "result.json").write_text(json.dumps(summary, indent=1, default=_jsonable), encoding="utf-8")
    summary["text"] = text
    return summary


def _windows(segments) -> str:
    return ", ".join(f"{a:g}–{b:g} s" for a, b in segments)


def _scan_json(sc) -> dict:
    return {"name": sc.name, "chosen": sc.chosen, "segments": sc.segments, "trials": sc.trials}


def _scan_lines(scans, when: str) -> list[str]:
    """A line per scan: what it tried, on which data, and what it chose."""
    if not scans:
        return []
    out = ["", f"Scans {when} (each value replayed, the cheapest kept; judged on the data named, nothing else):"]
    for sc in scans:
        tried = ", ".join(f"{v:g}: {c:.4g}" for v, c in sc.trials)
        out.append(f"- `{sc.name}` = **{sc.chosen:g}**, chosen on {_windows(sc.segments)} (cost per value: {tried})")
    return out


def _fold_lines(folds, res, units) -> list[str]:
    """The cross-validation: each fold's RMS errors on the segment it left out and on those it was fitted on,
    and the fitted values of every fold beside the fit on all segments."""
    if not folds:
        return []
    prob = folds[0].result.problem
    cols = [(c, j) for c in prob.compare for j in range(prob.recording.n_joints)]
    head = " | ".join(f"{c} {j + 1}" for c, j in cols)
    out = ["", "## Cross-validation: each segment left out in turn", "",
           "Each fold's scans and fit see the other segments only, from the same starting values; the left-out "
           "segment's scores are what the model does on data it was not fitted on. Cells: RMS error "
           "(RMS error / RMS signal).", "", f"| fold | window | role | {head} |", "|---|---|---|" + "---|" * len(cols)]
    for k, f in enumerate(folds, 1):
        by = {}
        for seg, c, j, _, rms, rel in f.scores.rows:
            by.setdefault(tuple(seg), {})[(c, j)] = (rms, rel)
        for seg, cells in by.items():
            role = "**left out**" if seg == tuple(f.left_out) else "fitted"
            row = " | ".join(f"{cells[c, j][0] * units.get(c, (1.0, ''))[0]:.4g} {units.get(c, (1.0, ''))[1]} "
                             f"({100 * cells[c, j][1]:.1f} %)" for c, j in cols)
            out.append(f"| {k} | {seg[0]:g}–{seg[1]:g} s | {role} | {row} |")
    out += ["", "| parameter | " + " | ".join(f"fold {k} (without {_windows([f.left_out])})"
                                               for k, f in enumerate(folds, 1)) + " | all segments |",
            "|---|" + "---|" * (len(folds) + 1)]
    for n, v in res.values.items():
        out.append(f"| `{n}` | " + " | ".join(f"{f.result.values.get(n, float('nan')):.5g}" for f in folds)
                   + f" | {v:.5g} |")
    for k, f in enumerate(folds, 1):
        out += _scan_lines(f.scans, f"in fold {k}")
    return out


def strong_correlations(res, above: float = 0.8) -> list[tuple[str, str, float]]:
    """[(name, name, r)] of the fit's estimate pairs with |r| > above, strongest first."""
    names = list(res.values)
    out = [(names[i], names[j], float(res.correlation[i, j])) for i in range(len(names))
           for j in range(i + 1, len(names)) if abs(res.correlation[i, j]) > above]
    return sorted(out, key=lambda p: -abs(p[2]))


def ringing_rows(prob, sim0, sim1, windows) -> list[dict]:
    """Per window, set-point column and gauge: the median (f_d Hz, ζ) of the measured, before and after
    ringing after that column's steps; none without a gauge channel or a stepping set-point."""
    rec = prob.recording
    if "gauge_angle" not in prob.compare or "setpoint" not in rec.channels:
        return []
    t = rec.t[prob.k0:prob.k1]
    sp = rec.need("setpoint")[prob.k0:prob.k1]
    measured = rec.need("gauge_angle")[prob.k0:prob.k1]
    rows = []
    for w in windows:
        for c in range(sp.shape[1]):
            for j in range(measured.shape[1]):
                got = {k: ringing.summary(ringing.ringing_after_steps(t, y[:, j], sp, c, within=tuple(w)))
                       for k, y in (("measured", measured), ("before", sim0["gauge_angle"]),
                                    ("after", sim1["gauge_angle"]))}
                if got["measured"][2]:
                    rows.append({"window": list(w), "steps_of": c + 1, "gauge": j + 1, "count": got["measured"][2],
                                 **{k: list(v[:2]) for k, v in got.items()}})
    return rows


def _fmt(fs) -> str:
    return ", ".join(f"{f:.4g}" if isinstance(f, float) else str(f) for f in fs) or "–"


def _jsonable(x):
    """json.dumps' default=, called only for what json cannot write: numpy's scalars as numbers, else text."""
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    return str(x)


def _figure(prob, sim0, sim1, path: Path, units, checks=(), fitted=None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rec = prob.recording
    t = rec.t[prob.k0:prob.k1]
    chans = list(prob.compare)
    N = rec.n_joints
    # per channel and joint: the signals, then their residuals (simulated − measured), before and after the fit;
    # the fitted segments shaded green, the checked ones grey
    fig, axes = plt.subplots(2 * len(chans) * N, 1, figsize=(11, 2.0 * 2 * len(chans) * N), sharex=True,
                             squeeze=False, height_ratios=[2, 1] * (len(chans) * N))
    for ci, c in enumerate(chans):
        scale, unit = units.get(c, (1.0, ""))
        for j in range(N):
            ax, res = axes[2 * (ci * N + j), 0], axes[2 * (ci * N + j) + 1, 0]
            y = scale * rec.need(c)[prob.k0:prob.k1, j]
            ax.plot(t, y, "k", lw=1.2, label="measured")
            ax.plot(t, scale * sim0[c][:, j], color="tab:orange", lw=0.8, ls="--", label="before")
            ax.plot(t, scale * sim1[c][:, j], color="tab:blue", lw=0.8, label="after")
            res.plot(t, scale * sim0[c][:, j] - y, color="tab:orange", lw=0.7, ls="--", label="before − measured")
            res.plot(t, scale * sim1[c][:, j] - y, color="tab:blue", lw=0.7, label="after − measured")
            res.axhline(0.0, color="k", lw=0.5)
            ax.set_ylabel(f"{c} {j + 1} ({unit})", fontsize=8)
            res.set_ylabel(f"residual ({unit})", fontsize=8)
            for a in (ax, res):
                for k, (t0, t1) in enumerate(prob.segments if fitted is None else fitted):
                    a.axvspan(t0, t1, color="tab:green", alpha=0.08, lw=0,
                              label="fitted" if k == 0 and a is ax else None)
                for k, (t0, t1) in enumerate(checks or ()):
                    a.axvspan(t0, t1, color="0.5", alpha=0.12, lw=0, label="checked" if k == 0 and a is ax else None)
    axes[0, 0].legend(loc="upper right", ncol=5, fontsize=8)
    axes[1, 0].legend(loc="upper right", ncol=2, fontsize=7)
    axes[0, 0].set_title("identify: the recording against the model before and after the fit (residuals below each)")
    axes[-1, 0].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def write_frequency_fit(res: FrequencyFit, out_dir: Path) -> dict:
    with open(Path(out_dir) / "overlay.yaml", "w", encoding="utf-8") as fh:
        fh.write("# identify's fitted values: use after the starting configuration\n")
        yaml.safe_dump(res.overlay(), fh, sort_keys=False)
    lines = ["# identify report: frequencies", "",
             f"Target {', '.join(f'{f:g}' for f in res.targets)} Hz, joints {'held' if res.hold_joints else 'free'} "
             f"({res.message}).", ""] + _values_table(res) + [
        "", f"- flexible modes, joints {'held' if res.hold_joints else 'free'}: {_fmt(res.before)} → {_fmt(res.after)} Hz"]
    other = flexible_frequencies(res.configuration(), not res.hold_joints, 2)
    lines.append(f"- with the joints {'free' if res.hold_joints else 'held'} after the fit: {_fmt(other)} Hz")
    text = "\n".join(lines) + "\n"
    (Path(out_dir) / "report.md").write_text(text, encoding="utf-8")
    summary = {"values": res.values, "start": res.start, "before_hz": res.before, "after_hz": res.after,
               "other_hz": other}
    (Path(out_dir) / "result.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
    summary["text"] = text
    return summary
