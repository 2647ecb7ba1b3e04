"""The robustness report of a sweep's table: pass rate overall and per axis, each metric against each swept
parameter (a figure), the worst cases with the command that replays each alone.

Worst: a case's score is its worst ratio to a threshold (metric / max, min / metric; an error scores
above everything), the highest first.
"""
from __future__ import annotations

import math
import shlex
from pathlib import Path

import numpy as np

from ..runs.metrics import METRICS
from .spec import SweepSpec

WORST = 5
#: metrics drawn besides the thresholded ones
DRAWN = ("settling_time", "residual_tip_rms", "peak_torque")


def score(row: dict, spec: SweepSpec) -> float:
    if row.get("verdict") == "error":
        return math.inf
    worst = 0.0
    for m, lim in spec.maxima.items():
        v = row.get(m)
        if v is None or not math.isfinite(float(v)):
            worst = max(worst, math.inf if v is not None and float(v) > 0 else 0.0)
        else:
            worst = max(worst, float(v) / lim if lim > 0 else (math.inf if float(v) > lim else 0.0))
    for m, lim in spec.minima.items():
        v = row.get(m)
        if v is not None and math.isfinite(float(v)) and float(v) > 0:
            worst = max(worst, lim / float(v))
        elif lim > 0:
            worst = math.inf
    return worst


def replay_command(spec: SweepSpec, case: int, out_dir) -> str:
    return (f"python -m flexarm_ros.sweep {shlex.quote(spec.source)} --replay {case} "
            f"--out {shlex.quote(str(Path(out_dir) / f'replay_{case:05d}'))}")


def _bins(values: np.ndarray, kind: str):
    """[(label, mask)] for one axis: each grid value, or four quartile bins of a range axis."""
    if kind in ("grid", "values"):
        labels = list(dict.fromkeys(values.tolist()))
        return [(f"{v:g}" if isinstance(v, float) else str(v), values == v) for v in labels]
    edges = np.quantile(values.astype(float), [0, 0.25, 0.5, 0.75, 1.0])
    out = []
    for k in range(4):
        lo, hi = edges[k], edges[k + 1]
        mask = (values >= lo) & ((values <= hi) if k == 3 else (values < hi))
        out.append((f"{lo:.4g} – {hi:.4g}", mask))
    return out


def write_report(spec: SweepSpec, rows: list[dict], out_dir) -> str:
    """report.md and robustness.png in out_dir; the report's text."""
    out_dir = Path(out_dir)
    verdict = np.array([r.get("verdict") for r in rows])
    n = len(rows)
    n_pass, n_fail, n_err = (int((verdict == v).sum()) for v in ("pass", "fail", "error"))
    lines = [f"# Sweep: {spec.source or 'sweep'}", "",
             f"{n} cases: **{n_pass} pass ({100 * n_pass / max(n, 1):.1f} %)**, {n_fail} fail, {n_err} error; "
             f"thresholds: " + (", ".join([f"{m} ≤ {v:g}" for m, v in spec.maxima.items()]
                                          + [f"{m} ≥ {v:g}" for m, v in spec.minima.items()]) or "faults ≤ 0"), ""]
    for name, (kind, _) in spec.axes.items():
        vals = np.array([r.get(name) for r in rows], dtype=object)
        lines += [f"## {name} ({kind})", "", "| value | cases | pass rate |", "|---|---|---|"]
        for label, mask in _bins(vals, kind):
            k = int(mask.sum())
            lines.append(f"| {label} | {k} | {100 * (verdict[mask] == 'pass').sum() / max(k, 1):.1f} % |")
        lines.append("")
    worst = sorted(rows, key=lambda r: -score(r, spec))[:WORST]
    lines += ["## Worst cases", "", "| case | " + " | ".join(spec.axes) + " | verdict | missed | replay |",
              "|---|" + "---|" * len(spec.axes) + "---|---|---|"]
    for r in worst:
        vals = " | ".join(f"{r.get(a):.4g}" if isinstance(r.get(a), float) else str(r.get(a)) for a in spec.axes)
        missed = r.get("failed") or (str(r.get("error") or "").strip().splitlines() or [""])[-1]  # the exception
        lines.append(f"| {r['case']} | {vals} | {r.get('verdict')} | {str(missed).replace('|', '/')[:160]} | "
                     f"`{replay_command(spec, r['case'], out_dir)}` |")
    text = "\n".join(lines) + "\n"
    (out_dir / "report.md").write_text(text)
    _figure(spec, rows, out_dir / "robustness.png")
    return text


#: each metric's unit, from runs.metrics.METRICS' descriptions (the text before the first comma)
METRIC_UNITS = {name: unit for name, text in METRICS.items() for unit in [text.split(",", 1)[0]]
                if unit in ("s", "rad", "m", "N m")}


def _figure(spec: SweepSpec, rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = list(spec.axes)
    metrics = list(dict.fromkeys([*spec.maxima, *spec.minima, *DRAWN]))
    metrics = [m for m in metrics if m not in ("faults", "lockstep_timeouts")]
    if not axes or not rows:
        return
    fig, grid = plt.subplots(len(metrics), len(axes), figsize=(3.2 * len(axes), 2.4 * len(metrics)), squeeze=False)
    colour = {"pass": "tab:green", "fail": "tab:red", "error": "black"}
    for i, m in enumerate(metrics):
        ys = np.array([float(r[m]) if r.get(m) is not None else np.nan for r in rows], dtype=float)
        finite = ys[np.isfinite(ys)]
        lims = [v for v in (spec.maxima.get(m), spec.minima.get(m)) if v is not None]
        top = max([*finite.tolist(), *lims, 1e-300]) * 1.3
        # a metric over decades (a residual RMS of 1e-9 against a 1e-3 threshold) reads on a log scale
        log = finite.size > 0 and finite.min() > 0 and max(top, finite.max()) / finite.min() > 100
        for j, a in enumerate(axes):
            ax = grid[i][j]
            xs = np.array([float(r.get(a)) for r in rows])
            for v in ("fail", "error", "pass"):  # the passes last: on top where they coincide
                sel = np.array([r.get("verdict") == v for r in rows])
                if not sel.any():
                    continue
                ok = sel & np.isfinite(ys)
                ax.plot(xs[ok], ys[ok], "x" if v == "error" else "o", ms=4, color=colour[v], label=v, alpha=0.8)
                never = sel & np.isinf(ys)  # never reached (settling_time inf): drawn at the top, as a triangle
                if never.any():
                    ax.plot(xs[never], np.full(never.sum(), top), "^", ms=5, color=colour[v],
                            label=f"{v}: never (inf)", alpha=0.8)
            for lim in lims:
                ax.axhline(lim, color="0.4", ls="--", lw=0.8)
            if log:
                ax.set_yscale("log")
            if i == len(metrics) - 1:
                ax.set_xlabel(a)
            if j == 0:
                ax.set_ylabel(f"{m}\n[{METRIC_UNITS.get(m, '')}]" if METRIC_UNITS.get(m) else m, fontsize=8)
    grid[0][0].legend(fontsize=7)
    name = Path(spec.source).name if spec.source else "sweep"
    fig.suptitle(f"{name}: {len(rows)} cases, every metric against every swept parameter (dashed: its threshold)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
