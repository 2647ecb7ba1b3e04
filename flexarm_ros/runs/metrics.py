"""evaluate's metrics of a run (pure numpy), its thresholds and its metrics.json.

run_metrics takes a run's columns (runs.run_data.read_run); the fault and lockstep-timeout counts come
from the run's /diagnostics (ros.evaluation).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

#: metrics (name → what), in the order printed; per-joint / per-link ones are the worst over joints / links
METRICS = {
    "rise_time": "s, 10 % → 90 % of the move, slowest joint",
    "settling_time": "s, from which every joint angle stays within tolerance of the target, whatever its rate "
                     "(inf: never; bench/controller_runs.py's 'at the target' also asks |θ̇| < 1e-2 rad/s)",
    "overshoot": "fraction of the move beyond the target, worst joint",
    "steady_state_error": "rad, |θ − target| averaged over the last 10 % of the run, worst joint",
    "residual_tip_rms": "m, RMS tip deflection v(L) after settling (the last 25 % if never settled), worst link",
    "residual_tip_peak": "m, peak |v(L)| after settling, worst link",
    "peak_root_moment": "N m, peak |root bending moment| over the run, worst link",
    "peak_torque": "N m, peak |joint effort| over the run (disturbance pulses included), worst joint",
    "tracking_rms": "rad, RMS of θ − θ_ref while the scenario's trajectory runs (nan without one), worst joint",
    "tracking_peak": "rad, peak |θ − θ_ref| while the scenario's trajectory runs (nan without one), worst joint",
    "faults": "count of /diagnostics samples at ERROR (at least 1 when the run ended at a fault)",
    "lockstep_timeouts": "count, from the sim's last /diagnostics",
}


def run_metrics(cols: list[str], data: np.ndarray, target, theta0, tolerance: float, reference=None) -> dict:
    """The metrics of METRICS (but faults and timeouts) from a run's columns (run_data.read_run).

    reference: a callable t → (θ_ref, θ̇_ref, θ̈_ref) with t0 / t1 (core.trajectories.JointTrajectory), or
    None; the tracking metrics cover the samples with t0 ≤ t ≤ t1."""
    t = data[:, 0]
    keep = np.r_[True, np.diff(t) > 0]  # a paused sim republishes its last state: one row per step
    t, data = t[keep], data[keep]
    N = len(target)
    target = np.asarray(target, dtype=float)
    theta = np.column_stack([data[:, cols.index(f"theta{i + 1}")] for i in range(N)])
    th0 = np.asarray(theta0, dtype=float) if theta0 is not None else theta[0]
    err = np.abs(theta - target)
    inside = np.all(err <= tolerance, axis=1)
    outside = np.flatnonzero(~inside)
    if inside[-1]:
        settle_idx = outside[-1] + 1 if outside.size else 0
        settling = float(t[settle_idx])
    else:
        settle_idx, settling = None, math.inf
    rise, over = 0.0, 0.0
    for i in range(N):
        move = target[i] - th0[i]
        if abs(move) < 1e-12:
            continue
        frac = (theta[:, i] - th0[i]) / move
        k10 = np.flatnonzero(frac >= 0.1)
        k90 = np.flatnonzero(frac >= 0.9)
        rise = max(rise, float(t[k90[0]] - t[k10[0]]) if k10.size and k90.size else math.inf)
        over = max(over, float(max(0.0, frac.max() - 1.0)))
    tail = t >= t[-1] - 0.1 * (t[-1] - t[0])
    sse = float(np.max(np.mean(err[tail], axis=0)))
    after = slice(settle_idx, None) if settle_idx is not None else (t >= t[-1] - 0.25 * (t[-1] - t[0]))
    tips = [data[:, cols.index(f"tip_v{i + 1}")] for i in range(N)]
    moments = [data[:, cols.index(f"root_moment{i + 1}")] for i in range(N)]
    res_rms = max(float(np.sqrt(np.nanmean(v[after] ** 2))) if np.isfinite(v[after]).any() else math.nan
                  for v in tips)
    res_peak = max(float(np.nanmax(np.abs(v[after]))) if np.isfinite(v[after]).any() else math.nan for v in tips)
    peak_m = max(float(np.nanmax(np.abs(m))) if np.isfinite(m).any() else math.nan for m in moments)
    tau = np.column_stack([data[:, cols.index(f"tau{i + 1}")] for i in range(N)])
    track_rms = track_peak = math.nan
    if reference is not None:
        during = (t >= reference.t0) & (t <= reference.t1)
        if during.any():
            dev = theta[during] - np.array([reference(tk)[0] for tk in t[during]])
            track_rms = float(np.max(np.sqrt(np.mean(dev ** 2, axis=0))))
            track_peak = float(np.max(np.abs(dev)))
    return {"tracking_rms": track_rms, "tracking_peak": track_peak, "rise_time": rise, "settling_time": settling, "overshoot": over, "steady_state_error": sse,
            "residual_tip_rms": res_rms, "residual_tip_peak": res_peak, "peak_root_moment": peak_m,
            "peak_torque": float(np.max(np.abs(tau)))}


def check(metrics: dict, maxima: dict, minima: dict) -> list[str]:
    failed = []
    for name, limit in maxima.items():
        v = metrics[name]
        if not (v <= limit):  # NaN fails too
            failed.append(f"{name} = {v:.6g} > {limit:g}")
    for name, limit in minima.items():
        v = metrics[name]
        if not (v >= limit):
            failed.append(f"{name} = {v:.6g} < {limit:g}")
    return failed


def table(metrics: dict) -> str:
    rows = ["| metric | value | what |", "|---|---|---|"]
    rows += [f"| {k} | {metrics[k]:.6g} | {METRICS[k]} |" for k in METRICS]
    return "\n".join(rows)


def strict_json(value):
    """value with every non-finite float replaced by None (JSON has no NaN or Infinity: a strict parser,
    e.g. JavaScript's JSON.parse, refuses the bare tokens Python writes by default)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict_json(v) for v in value]
    return value


def write_metrics(path: Path, document: dict) -> None:
    """metrics.json: strict JSON. A metric that does not apply (NaN: tracking_* without a trajectory) or
    was never reached (inf: settling_time, rise_time) is null there; ``nonfinite`` says which was which."""
    metrics = document.get("metrics", {})
    nonfinite = {k: ("inf" if v > 0 else "-inf") if math.isinf(v) else "nan"
                 for k, v in metrics.items() if isinstance(v, float) and not math.isfinite(v)}
    path.write_text(json.dumps(strict_json({**document, "nonfinite": nonfinite}), indent=2, default=str,
                               allow_nan=False))


def limits(items) -> dict:
    out = {}
    for item in items or []:
        name, _, value = item.partition("=")
        if name not in METRICS:
            raise ValueError(f"threshold {item!r}: unknown metric {name!r} (known: {', '.join(METRICS)})")
        out[name] = float(value)
    return out
