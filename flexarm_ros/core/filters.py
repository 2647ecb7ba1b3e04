"""Second-order low-pass filters as rigs have them, with the filtered derivative from the same state.

    H(s) = ω_c² / (s² + 2ζω_c s + ω_c²)          (the filtered value y)
    s·H(s)                                          (its rate ẏ: a derivative through the filter)

One continuous state x = [y, ẏ] per channel, ẋ = A_c x + B_c u, discretised for an input held over
each sample, x_{k+1} = A x_k + B u_k, by one of two methods:

- ``zoh``: exactly (zero-order hold, scipy.signal.cont2discrete) — a real analogue filter, sampled;
- ``euler``: forward Euler, A = I + dt·A_c, B = dt·B_c — what a Simulink model of continuous blocks
  computes under the fixed-step ode1 solver, as Quanser's 2-DOF Serial Flexible Link's controller and
  logger do (its logged outputs are this recursion to float32: test/data/quanser_2dsfl). At 40 Hz and
  2 ms the two differ by 2 % of the signal, and the Euler filter lags less above ~10 Hz.

At the sample instant the filter reports x_k, the state before the new input acts. Both outputs come
from the one state: a rig that filters a gauge angle and differentiates it through the same filter
(the 2-DOF Serial Flexible Link) is one filter here, reading y and ẏ.

ω_c = 2π·f_c (f_c in Hz), ζ dimensionless. At DC the gain is 1 and the derivative exact.
"""
from __future__ import annotations

import numpy as np
from scipy.signal import cont2discrete


METHODS = ("zoh", "euler")  #: the discretisations (module docstring)


def second_order_matrices(f_c: float, zeta: float, dt: float, method: str = "zoh") -> tuple[np.ndarray, np.ndarray]:
    """(A (2, 2), B (2,)): the discretisation over dt (s) of ẋ = [[0, 1], [−ω², −2ζω]] x + [0, ω²] u by
    `method` (METHODS); forward Euler is refused where it is unstable (ω_c·dt too large for ζ)."""
    if method not in METHODS:
        raise ValueError(f"method: must be one of {', '.join(METHODS)}, got {method!r}")
    if not (np.isfinite(f_c) and f_c > 0):
        raise ValueError(f"f_c: must be > 0 Hz, got {f_c!r}")
    if not (np.isfinite(zeta) and zeta > 0):
        raise ValueError(f"zeta: must be > 0, got {zeta!r}")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: must be > 0 s, got {dt!r}")
    w = 2.0 * np.pi * f_c
    Ac = np.array([[0.0, 1.0], [-w * w, -2.0 * zeta * w]])
    Bc = np.array([[0.0], [w * w]])
    if method == "euler":
        A = np.eye(2) + dt * Ac
        if np.abs(np.linalg.eigvals(A)).max() >= 1.0:
            raise ValueError(f"f_c: forward Euler is unstable at {f_c:g} Hz, ζ {zeta:g}, dt {dt:g} s "
                             f"(ω_c·dt = {w * dt:.3g}); lower f_c or dt, or use method zoh")
        return A, dt * Bc[:, 0]
    A, B, *_ = cont2discrete((Ac, Bc, np.eye(2), np.zeros((2, 1))), dt, method="zoh")
    return A, B[:, 0]


class SecondOrderFilter:
    """n channels of H(s) and s·H(s), sampled every dt (s), discretised by `method` (METHODS).

    value (n,), rate (n,) are the outputs at the last sample; :meth:`reset` sets the filter at rest at
    an input (y = u, ẏ = 0), so a run that starts at an offset does not see a start-up transient.
    """

    def __init__(self, f_c, zeta, dt: float, n: int, method: str = "zoh"):
        f_c = np.broadcast_to(np.asarray(f_c, dtype=float), (n,))
        zeta = np.broadcast_to(np.asarray(zeta, dtype=float), (n,))
        mats = [second_order_matrices(f, z, dt, method) for f, z in zip(f_c, zeta)]
        self.A = np.array([m[0] for m in mats])   # (n, 2, 2)
        self.B = np.array([m[1] for m in mats])   # (n, 2)
        # the entries as Python floats: update() is on a replay's per-sample path, where numpy's calls on
        # (2,) arrays cost more than the arithmetic (the same IEEE operations in the same order: the same bits)
        self._rows = [tuple(float(v) for v in (a[0, 0], a[0, 1], b[0], a[1, 0], a[1, 1], b[1]))
                      for a, b in zip(self.A, self.B)]
        self.x = np.zeros((n, 2))
        self.n = n

    def reset(self, u=0.0) -> None:
        self.x[:, 0] = u
        self.x[:, 1] = 0.0

    @property
    def value(self) -> np.ndarray:
        return self.x[:, 0]

    @property
    def rate(self) -> np.ndarray:
        return self.x[:, 1]

    def update(self, u) -> None:
        """Advance one sample with the input u (n,) held over it."""
        x = self.x.tolist()
        u = np.asarray(u, dtype=float)
        if u.ndim and u.shape != (self.n,):
            raise ValueError(f"u: need {self.n} values (one per channel), got shape {u.shape}")
        for i, ui in enumerate(u.tolist() if u.ndim else [float(u)] * self.n):
            x[i] = _next(self._rows[i], *x[i], ui)
        self.x[:] = x


def _next(row, y0: float, y1: float, u: float) -> tuple[float, float]:
    """One sample of the recursion x_{k+1} = A x_k + B u_k for one channel, row = (A00, A01, B0, A10, A11, B1)
    (SecondOrderFilter._rows), in Python floats: the same IEEE operations in the same order as numpy's."""
    a00, a01, b0, a10, a11, b1 = row
    return a00 * y0 + a01 * y1 + b0 * u, a10 * y0 + a11 * y1 + b1 * u


def filtered(u: np.ndarray, f_c: float, zeta: float, dt: float, method: str = "zoh") -> tuple[np.ndarray, np.ndarray]:
    """(y, ẏ) of a whole sampled signal u (K,) or (K, n), filter at rest at u[0]; y[k] is before u[k] acts.
    SecondOrderFilter's recursion, a channel at a time in Python floats (the same bits as its update)."""
    u = np.asarray(u, dtype=float)
    flat = u.reshape(u.shape[0], -1)
    f = SecondOrderFilter(f_c, zeta, dt, flat.shape[1], method)
    y = np.empty_like(flat)
    yd = np.empty_like(flat)
    for i, row in enumerate(f._rows):
        col = flat[:, i].tolist()
        x = ((col[0] if col else 0.0), 0.0)
        ys, yds = [], []
        for v in col:
            ys.append(x[0])
            yds.append(x[1])
            x = _next(row, *x, v)
        y[:, i], yd[:, i] = ys, yds
    return y.reshape(u.shape), yd.reshape(u.shape)
