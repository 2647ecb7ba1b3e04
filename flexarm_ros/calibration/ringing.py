"""Ringing after set-point steps: one damped-sinusoid estimator for the rig's log and the model's replay alike.

After a step of a set-point has ended (the set-point constant again), a flexible arm under feedback
rings in its coupled first mode until the next set-point moves. In each such window the signal y(t)
(a gauge angle, rad) is fitted by least squares as

    y ≈ c + e·exp(−λ τ) + exp(−σ τ)·(a cos ω_d τ + b sin ω_d τ),     τ = t − t_0

(the exponential takes the closed loop's slow settling, so that it is not read as damping), and the
window reports f_d = ω_d/2π (Hz, the frequency a scope reads between peaks) and ζ = σ/√(σ² + ω_d²).
ω_d starts at the peak of the window's Hann-windowed spectrum above one cycle per window.

A linear filter (the rig's 2 Hz gauge filter) leaves a free decay's complex frequency as it is, so the
estimate is the same through the logger's filters once the filter's own transient (ζ_c ω_c = 11 s⁻¹
for Quanser's) has died: start the windows a little after the step. Friction makes a real decay
non-exponential (fast large cycles, then a persistent small one), so ζ depends on the window: compare
a model with a rig only through the same windows and this same estimator.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares


@dataclass(frozen=True)
class Ringing:
    """One window's fit: f_d Hz, ζ, ring amplitude √(a² + b²) (y's unit), residual RMS / std(y), window s."""

    frequency: float
    zeta: float
    amplitude: float
    residual: float
    t0: float
    t1: float


def damped_sinusoid(t: np.ndarray, y: np.ndarray) -> Ringing:
    """The fit above to samples y (K,) at times t (K,) s, K ≥ 20."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1 or t.size < 20:
        raise ValueError(f"t, y: need two equal 1-D arrays of 20 samples or more, got {t.shape} and {y.shape}")
    tau = t - t[0]
    span = tau[-1]
    spec = np.abs(np.fft.rfft((y - y.mean()) * np.hanning(y.size)))
    freq = np.fft.rfftfreq(y.size, span / (y.size - 1))
    above = freq > 1.0 / span
    w0 = 2 * np.pi * freq[above][np.argmax(spec[above])]

    def residual(p):
        c, e, lam, a, b, sigma, w = p
        return c + e * np.exp(-lam * tau) + np.exp(-sigma * tau) * (a * np.cos(w * tau) + b * np.sin(w * tau)) - y

    scale = float(np.ptp(y)) or 1.0
    p0 = [y[-1], y[0] - y[-1], 2.0 / span, 0.5 * scale, 0.0, 1.0 / span, w0]
    lo = [-np.inf, -np.inf, 0.1 / span, -np.inf, -np.inf, 0.0, 0.5 * w0]
    hi = [np.inf, np.inf, 100.0 / span, np.inf, np.inf, np.inf, 2.0 * w0]
    r = least_squares(residual, p0, bounds=(lo, hi), x_scale="jac")
    c, e, lam, a, b, sigma, w = r.x
    return Ringing(frequency=w / (2 * np.pi), zeta=sigma / np.hypot(sigma, w), amplitude=float(np.hypot(a, b)),
                   residual=float(np.sqrt(np.mean(r.fun ** 2)) / (np.std(y) or 1.0)), t0=float(t[0]),
                   t1=float(t[-1]))


def _moving(setpoint: np.ndarray) -> np.ndarray:
    """(K,) bool: does any set-point column change over the sample that ends at k?"""
    s = np.asarray(setpoint, dtype=float).reshape(len(setpoint), -1)
    out = np.zeros(s.shape[0], dtype=bool)
    out[1:] = np.any(np.diff(s, axis=0) != 0, axis=1)
    return out


def step_windows(t: np.ndarray, setpoint: np.ndarray, column: int, delay: float = 0.2,
                 min_length: float = 1.0) -> list[tuple[float, float]]:
    """[(t0, t1)] s: from `delay` s after each step of setpoint[:, column] has ended until any set-point moves again.

    setpoint (K, N); a step is a run of samples over which column `column` changes; windows shorter
    than min_length s are left out, and so is a step still running at the end.
    """
    t = np.asarray(t, dtype=float)
    s = np.asarray(setpoint, dtype=float).reshape(len(t), -1)
    if not 0 <= column < s.shape[1]:
        raise ValueError(f"column: the set-point has {s.shape[1]} columns, got {column}")
    mine = _moving(s[:, [column]])
    any_moving = _moving(s)
    out = []
    k, K = 1, len(t)
    while k < K:
        if not mine[k]:
            k += 1
            continue
        while k < K and mine[k]:
            k += 1
        if k >= K:
            break
        end = t[k - 1]  # the set-point is constant from here
        j = k
        while j < K and not any_moving[j]:
            j += 1
        t0, t1 = end + delay, t[j - 1]
        if t1 - t0 >= min_length:
            out.append((t0, t1))
        k = j
    return out


def ringing_after_steps(t: np.ndarray, y: np.ndarray, setpoint: np.ndarray, column: int,
                        delay: float = 0.2, min_length: float = 1.0, within: tuple | None = None) -> list[Ringing]:
    """damped_sinusoid of y (K,) in each step_windows window (only those inside `within` = (t0, t1) s)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    out = []
    for t0, t1 in step_windows(t, setpoint, column, delay, min_length):
        if within is not None and not (within[0] <= t0 and t1 <= within[1]):
            continue
        m = (t >= t0) & (t <= t1) & np.isfinite(y)
        if m.sum() >= 20:
            out.append(damped_sinusoid(t[m], y[m]))
    return out


def summary(rings: list[Ringing]) -> tuple[float, float, int]:
    """(median f_d Hz, median ζ, windows) of a list of fits; NaN, NaN, 0 for none."""
    if not rings:
        return float("nan"), float("nan"), 0
    return (float(np.median([r.frequency for r in rings])), float(np.median([r.zeta for r in rings])), len(rings))
