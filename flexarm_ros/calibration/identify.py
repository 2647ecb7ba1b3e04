"""Output-error identification: fit named model parameters so that replays match a recording.

    minimise Σ_segments Σ_channels Σ_joints  w_c · ‖(ŷ − y) / s_cj‖² / K_seg      (scipy least_squares, bounded)

ŷ is the replay (calibration.replay, closed loop with an in-process controller or open loop) passed
through the same filters as the rig's logger (core.filters: a channel's low-pass, and a rate as the
derivative through it); y the recording; s_cj the recorded channel's RMS about its mean over the fit
segments, so that a hub angle and a deflection weigh alike. A replay runs from the recording's start
(or `start`) at rest at the recorded joint angles to the end of the last segment; segments are the
windows that are scored, so a check window can follow the fit window in one run.

Parameters are named as in a parameter file (``link1.root_stiffness``, ``payload_mass``, ``link2.damping_ratios[0]``);
one whose bounds span a decade or more, both positive, is fitted on a log scale, and each is stepped in
its unit interval over its bounds (so that the step tolerance weighs them alike). Standard errors come
from the Jacobian at the solution, σ² (JᵀJ)⁻¹ with σ² the residual variance: they assume white residuals,
which a closed-loop replay at 500 Hz does not have (neighbouring samples are correlated), so read them as
a lower bound there, and a parameter whose relative standard error exceeds 1, or whose correlation with
another exceeds 0.99, as not identifiable from that data.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from ..core.arm import INDEXED, Arm, arm_values, get_value, set_values
from ..core.filters import METHODS as FILTER_METHODS, filtered
from ..core.parameters import ConfigError
from . import replay as _replay
from .recording import Recording

MODES = ("closed_loop", "open_loop")
#: channel → the replay's array and, for a rate, the channel whose filter differentiates it
_SOURCE = {"theta": ("theta", None), "theta_dot": ("theta", "theta_dot"), "gauge_angle": ("gauge_angle", None),
           "gauge_rate": ("gauge_angle", "gauge_rate"), "tip_v": ("tip_v", None), "root_moment": ("root_moment", None)}


@dataclass(frozen=True)
class FreeParameter:
    name: str
    low: float
    high: float

    @property
    def log(self) -> bool:
        return self.low > 0 and self.high >= 10 * self.low

    def _g(self, value: float) -> float:
        return math.log(value) if self.log else value

    def to_x(self, value: float) -> float:
        """The optimiser's coordinate: 0 at the lower bound, 1 at the upper, linear in the value (in its
        logarithm where the bounds span a decade or more). Why: least_squares' step tolerance is relative
        to the norm of x, so every parameter must count alike in it (a Young's modulus of 2e11 in raw units
        would make any step of the others "small" and end the fit at its start)."""
        g0 = self._g(self.low)
        return (self._g(value) - g0) / (self._g(self.high) - g0)

    def from_x(self, x: float) -> float:
        g0, g1 = self._g(self.low), self._g(self.high)
        g = g0 + x * (g1 - g0)
        return math.exp(g) if self.log else g

    def value_per_x(self, value: float) -> float:
        """d value / d x at `value` (for standard errors)."""
        span = self._g(self.high) - self._g(self.low)
        return span * value if self.log else span


def parse_free(text: str) -> FreeParameter:
    """'NAME=LOW:HIGH' → FreeParameter (ConfigError naming what is malformed)."""
    name, eq, rng = text.partition("=")
    lo, colon, hi = rng.partition(":")
    try:
        low, high = float(lo), float(hi)
    except ValueError:
        low = high = math.nan
    if not eq or not colon or not name or not (math.isfinite(low) and math.isfinite(high)):
        raise ConfigError(f"--free {text!r}: write NAME=LOW:HIGH, e.g. link1.root_stiffness=1:1e4")
    if not low < high:
        raise ConfigError(f"--free {name}: the lower bound {low:g} must be below the upper {high:g}")
    return FreeParameter(name.strip(), low, high)


def overlay_of(base: dict, values: dict) -> dict:
    """The parameter file (``/**: ros__parameters:``) that sets `values` on top of `base` (full values,
    core.arm), nested as a file writes it (``link1: {…}``, ``actuator: {…}``, ``sensors: {root_wrench: {…}}``;
    an indexed name writes its whole list); values to 12 significant digits (a fit's round trip through its
    unit interval leaves digits of noise: 0.04475899999999999)."""
    values = {k: float(f"{v:.12g}") if isinstance(v, float) else v for k, v in values.items()}
    fitted = set_values(base, values)
    params: dict = {}
    for name in values:
        key = INDEXED.sub(r"\g<base>", name)
        *blocks, leaf = key.split(".")
        holder = params
        for b in blocks:
            holder = holder.setdefault(b, {})
        holder[leaf] = fitted[key]
    return {"/**": {"ros__parameters": params}}


def starting_values(base: dict, free: list[FreeParameter]) -> dict:
    """{name: the configuration's value} of the free parameters; ConfigError if one is outside its bounds."""
    start = {}
    for p in free:
        v = get_value(base, p.name)
        if isinstance(v, (list, tuple)):
            raise ConfigError(f"--free {p.name}: holds {len(v)} value{'s' if len(v) != 1 else ''} (one per joint); "
                              f"free one, e.g. {p.name}[0]")
        start[p.name] = float(v)
    for p in free:
        if not p.low <= start[p.name] <= p.high:
            raise ConfigError(f"--free {p.name}: the starting value {start[p.name]:g} is outside the bounds "
                              f"[{p.low:g}, {p.high:g}]")
    return start


@dataclass
class Problem:
    """What to fit: the base configuration (a parameter mapping as a file holds it, or an Arm's full values:
    core.arm), the free parameters and the data; dt s: the replay's step (None: the arm's)."""

    base: dict
    free: list[FreeParameter]
    recording: Recording
    segments: list[tuple[float, float]]
    mode: str = "closed_loop"
    controller: Callable[[], Any] | None = None    #: a factory of a fresh in-process controller
    #: channel → weight of its squared error (in units of the channel's spread over the segments): one, or one
    #: per joint; the residuals are √(w/K)·error/spread
    compare: dict = field(default_factory=lambda: {"theta": 1.0, "gauge_angle": 1.0})
    filters: dict = field(default_factory=dict)    #: channel → (f_c Hz, ζ[, method]): the rig's logger filters
    dt: float | None = None
    start: float | None = None
    #: (N,) s on the recording's clock: each gauge reads 0 until then, to the controller and the logger (a rig
    #: that switches its gauges in after removing their bias); None: from the start
    gauge_start: tuple | None = None

    def __post_init__(self):
        self.base = arm_values(self.base)
        if self.gauge_start is not None:
            g = np.asarray(self.gauge_start, dtype=float).ravel()
            if g.size != self.recording.n_joints or not np.all(np.isfinite(g)):
                raise ConfigError(f"gauge_start: need {self.recording.n_joints} finite times (s, one per gauge), "
                                  f"got {self.gauge_start!r}")
            self.gauge_start = tuple(float(x) for x in g)
        if self.mode not in MODES:
            raise ConfigError(f"mode: must be one of {', '.join(MODES)}, got {self.mode!r}")
        if self.mode == "closed_loop" and self.controller is None:
            raise ConfigError("controller: a closed-loop replay needs an in-process controller")
        n, weights = self.recording.n_joints, {}
        for c, given in self.compare.items():
            if c not in _SOURCE:
                raise ConfigError(f"compare: {c!r} is not a channel a replay gives (one of {', '.join(_SOURCE)})")
            self.recording.need(c)
            w = np.broadcast_to(np.asarray(given, dtype=float), (n,)) if np.size(given) in (1, n) else None
            if w is None or not np.all(np.isfinite(w) & (w >= 0)):
                raise ConfigError(f"compare.{c}: need a weight >= 0, or one per joint ({n}), got {given!r}")
            weights[c] = w.copy()
        self.compare = weights
        for c, (f_c, z, *method) in self.filters.items():
            if c not in _SOURCE or not (f_c > 0 and z > 0) or len(method) > 1 or not set(method) <= set(FILTER_METHODS):
                raise ConfigError(f"filters.{c}: need a channel of {', '.join(_SOURCE)}, f_c > 0 Hz, ζ > 0 "
                                  f"and a method of {', '.join(FILTER_METHODS)} (default zoh)")
        self.recording.need("setpoint" if self.mode == "closed_loop" else "torque")
        if not self.segments:
            raise ConfigError("segments: need at least one T0:T1")
        self.slices = [self.recording.segment(a, b) for a, b in self.segments]
        self.start_values = starting_values(self.base, self.free)
        t = self.recording.t
        self.k0 = 0 if self.start is None else int(np.searchsorted(t, self.start - 1e-9))
        if self.start is not None and self.k0 > min(s.start for s in self.slices):
            raise ConfigError(f"start: {self.start:g} s is after the first segment's start")
        self.k1 = max(s.stop for s in self.slices)
        joined = np.concatenate([np.arange(s.start, s.stop) for s in self.slices])
        self.scale = {c: _rms_about_mean(self.recording.need(c)[joined]) for c in self.compare}

    # ------------------------------------------------------------------
    def values(self, x) -> dict:
        return {p.name: p.from_x(float(v)) for p, v in zip(self.free, x)}

    def configuration(self, values: dict) -> dict:
        """The full values (core.arm) with `values` ({name: value}) set on the base."""
        return set_values(self.base, values)

    def simulate(self, values: dict | None = None) -> dict:
        """{channel: (K, N)} simulated on the recording's samples k0 … k1 (NaN after a fault), as the logger saw it."""
        arm = Arm.from_values(self.configuration(values or {}))
        model = arm.model
        rec = self.recording
        k0, k1 = self.k0, self.k1
        t = rec.t[k0:k1] - rec.t[k0]
        theta0 = rec.need("theta")[k0]
        gauge_start = None if self.gauge_start is None else np.asarray(self.gauge_start) - rec.t[k0]
        if self.mode == "closed_loop":
            rep = _replay.closed_loop(arm, self.controller(), t, rec.need("setpoint")[k0:k1], theta0, dt=self.dt,
                                      gauge_start=gauge_start)
        else:
            tau = rec.need("torque")
            if rec.torque_ends_step:  # the torque over [t_k, t_k+1) is the one stamped t_k+1
                tau = np.vstack([tau[1:], tau[-1:]])
            rep = _replay.open_loop(arm, t, tau[k0:k1], theta0, dt=self.dt, gauge_start=gauge_start)
        spacing = float(np.median(np.diff(t)))
        raw = {"theta": rep.theta, "gauge_angle": rep.gauge_angle, "tip_v": rep.tip_v,
               "root_moment": rep.gauge_angle * np.array([3 * lk.EI / lk.params.length for lk in model.links])}
        out = {}
        for c in self.compare:
            src, rate = _SOURCE[c]
            spec = self.filters.get(rate or c) or self.filters.get(src)
            x = raw[src]
            ok = np.isfinite(x).all(axis=1)
            if spec is None:
                y = x if rate is None else np.gradient(x, spacing, axis=0)
            else:
                y = np.full_like(x, np.nan)
                v, d = filtered(x[ok], spec[0], spec[1], spacing, *spec[2:])
                y[ok] = v if rate is None else d
            out[c] = y
        out["_fault"] = rep.fault
        return out

    def residuals(self, sim: dict) -> np.ndarray:
        rec = self.recording
        parts = []
        for s in self.slices:
            K = s.stop - s.start
            for c, w in self.compare.items():
                err = (sim[c][s.start - self.k0:s.stop - self.k0] - rec.need(c)[s]) / self.scale[c]
                parts.append((np.sqrt(w / K) * np.nan_to_num(err, nan=10.0)).ravel())
        return np.concatenate(parts)


def _rms_about_mean(y: np.ndarray) -> np.ndarray:
    s = np.sqrt(np.mean((y - y.mean(axis=0)) ** 2, axis=0))
    return np.where(s > 0, s, 1.0)


def nrmse_fit(y: np.ndarray, y_hat: np.ndarray) -> np.ndarray:
    """MATLAB compare's fit, % per column: 100·(1 − ‖y − ŷ‖/‖y − mean(y)‖) (100: exact; 0: no better than the mean)."""
    num = np.linalg.norm(y - y_hat, axis=0)
    den = np.linalg.norm(y - y.mean(axis=0), axis=0)
    return 100.0 * (1.0 - num / np.where(den > 0, den, np.nan))


@dataclass
class Scores:
    """Per segment and channel: NRMSE fit %, RMS error, RMS error / RMS of the recorded signal."""

    rows: list  #: (segment, channel, joint index, nrmse %, rms error, relative rms)


def score(problem: Problem, sim: dict, segments=None) -> Scores:
    rec = problem.recording
    rows = []
    for seg in segments or problem.segments:
        s = rec.segment(*seg)
        for c in problem.compare:
            y = rec.need(c)[s]
            yh = sim[c][s.start - problem.k0:s.stop - problem.k0]
            fit = nrmse_fit(y, yh)
            rms = np.sqrt(np.mean((yh - y) ** 2, axis=0))
            sig = np.sqrt(np.mean(y ** 2, axis=0))
            for j in range(y.shape[1]):
                rows.append((tuple(seg), c, j, float(fit[j]), float(rms[j]), float(rms[j] / sig[j])))
    return Scores(rows)


@dataclass
class Result:
    problem: Problem
    start: dict
    values: dict
    stderr: dict
    correlation: np.ndarray
    cost_start: float
    cost: float
    evaluations: int
    message: str
    sim_start: dict
    sim: dict

    def not_identifiable(self) -> list[str]:
        """Parameters the data do not pin down (relative standard error > 1, or |correlation| > 0.99 with another)."""
        names = list(self.values)
        out = []
        for i, n in enumerate(names):
            v, se = self.values[n], self.stderr[n]
            corr = [names[j] for j in range(len(names)) if j != i and abs(self.correlation[i, j]) > 0.99]
            if not math.isfinite(se) or se > abs(v):
                out.append(f"{n}: standard error {se:.3g} against {v:.4g}")
            elif corr:
                out.append(f"{n}: correlated > 0.99 with {', '.join(corr)}")
        return out

    def overlay(self, held=()) -> dict:
        """The fitted values, and the values of the held parameters named in `held` (what the scans chose: the
        last round's base holds them), as a parameter file's mapping (``/**: ros__parameters:``)."""
        kept = {n: get_value(self.problem.base, n) for n in held if n not in self.values}
        return overlay_of(self.problem.base, {**kept, **self.values})


class _Evaluator:
    """f(x) with a cache and a forward-difference Jacobian, optionally over a process pool."""

    def __init__(self, problem: Problem, jobs: int, progress, step: float | None = None):
        self.problem, self.progress, self.step = problem, progress, step
        self.cache: dict[bytes, np.ndarray] = {}
        self.evaluations = 0
        self.pool = _fork_pool(problem, jobs) if jobs > 1 else None

    def __call__(self, x) -> np.ndarray:
        key = np.asarray(x, dtype=float).tobytes()
        if key not in self.cache:
            self.cache[key] = _residual_at(self.problem, x)
            self._tick(1)
        return self.cache[key]

    def _tick(self, n: int) -> None:
        self.evaluations += n
        if self.progress is not None:
            self.progress.update(n)

    def jac(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        f0 = self(x)
        steps = []
        for i, p in enumerate(self.problem.free):
            # x: 0 … 1 over the bounds (FreeParameter.to_x)
            h = 1e-3 * max(abs(x[i]), 0.05) if self.step is None else self.step
            if x[i] + h > 1.0:  # inwards at the upper bound (|h| <= 0.5 keeps x - |h| >= 0)
                h = -h
            steps.append(h)
        points = [x + np.eye(x.size)[i] * h for i, h in enumerate(steps)]
        if self.pool is not None:
            fs = list(self.pool.map(_pool_residual, points))
        else:
            fs = [_residual_at(self.problem, pt) for pt in points]
        self._tick(len(points))
        return np.column_stack([(f - f0) / h for f, h in zip(fs, steps)])

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown()


_POOL_PROBLEM: Problem | None = None


def _fork_pool(problem: Problem, workers: int):
    """A pool of `workers` forked processes that see `problem` (as _POOL_PROBLEM: forked, not pickled)."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    global _POOL_PROBLEM
    _POOL_PROBLEM = problem
    return ProcessPoolExecutor(workers, mp_context=mp.get_context("fork"))


def _pool_residual(x) -> np.ndarray:
    return _residual_at(_POOL_PROBLEM, x)


def _residual_at(problem: Problem, x) -> np.ndarray:
    """The residuals at x; a trial point whose configuration is refused (a breakaway below its Coulomb level,
    say: bounds are per parameter, such rules are between them) scores as a replay that failed at once."""
    try:
        sim = problem.simulate(problem.values(x))
    except ConfigError:
        sim = {c: np.full((problem.k1 - problem.k0, problem.recording.need(c).shape[1]), np.nan)
               for c in problem.compare}
    return problem.residuals(sim)


def covariance(J: np.ndarray, residuals: np.ndarray, rcond: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
    """The estimates' covariance σ²(JᵀJ)⁻¹ (σ² = Σr²/(m − n)) and standard errors from the Jacobian J (m, n) by
    its singular values: a direction whose singular value is below rcond·s_max — a parameter the replay does
    not see, or sees only in its last bits — is not determined, so every parameter in it gets an infinite
    error (a pseudo-inverse would drop that direction and call such a parameter exact)."""
    m, n = J.shape
    sigma2 = float(np.sum(residuals ** 2)) / max(m - n, 1)
    _, sv, Vt = np.linalg.svd(J, full_matrices=False)
    keep = sv > rcond * (sv[0] if sv.size and sv[0] > 0 else np.inf)
    cov = sigma2 * (Vt[keep].T / sv[keep] ** 2) @ Vt[keep]
    se_x = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    se_x[np.any(np.abs(Vt[~keep]) > 1e-6, axis=0)] = np.inf
    return cov, se_x


def identify(problem: Problem, *, max_evaluations: int = 200, jobs: int = 1, progress: bool = True,
             tolerance: float = 1e-4, jacobian_step: float | None = None) -> Result:
    """Fit problem.free; see the module docstring. jobs > 1 evaluates the Jacobian's columns in parallel.

    jacobian_step: the forward-difference step in each parameter's unit interval over its bounds (None:
    1e-3·max(|x|, 0.05)). A replay whose output jumps with a parameter — a hub that sticks or slips
    (a breakaway friction) — needs a wide one (0.02: 2 % of the bounds) to see the trend through the jumps.
    """
    if jacobian_step is not None and not 0 < jacobian_step <= 0.5:
        raise ConfigError(f"jacobian_step: must be in (0, 0.5] of a parameter's bounds, got {jacobian_step!r}")
    from scipy.optimize import least_squares

    start = problem.start_values
    x0 = np.array([p.to_x(start[p.name]) for p in problem.free])
    lo = np.array([p.to_x(p.low) for p in problem.free])
    hi = np.array([p.to_x(p.high) for p in problem.free])
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=max_evaluations, unit="replay", desc="identify", leave=False)
    ev = _Evaluator(problem, jobs, bar, jacobian_step)
    try:
        f0 = ev(x0)
        sol = least_squares(ev, x0, jac=ev.jac, bounds=(lo, hi), x_scale="jac", method="trf",
                            max_nfev=max(1, max_evaluations // (len(x0) + 1)), xtol=tolerance, ftol=tolerance)
        J = sol.jac
    finally:
        ev.close()
        if bar is not None:
            bar.close()
    cov, se_x = covariance(J, sol.fun)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se_x, se_x)
    values = problem.values(sol.x)
    stderr = {p.name: abs(p.value_per_x(values[p.name])) * se_x[i] for i, p in enumerate(problem.free)}
    return Result(problem, start, values, stderr, corr, float(np.sum(f0 ** 2)), float(np.sum(sol.fun ** 2)),
                  ev.evaluations, sol.message, problem.simulate(start), problem.simulate(values))


# ----------------------------------------------------------------------------------------------------------
# Choices before a fit (scans) and the fit's cross-validation over its segments

@dataclass(frozen=True)
class ScanSpec:
    """One parameter to try at each of `values` before the fit (`--scan NAME=V1,V2,…`)."""

    name: str
    values: tuple


def parse_scan(text) -> ScanSpec:
    """'NAME=V1,V2,…' (or a job's NAME: [V1, V2, …]) → ScanSpec (ConfigError naming what is malformed)."""
    name, eq, rest = str(text).partition("=")
    try:
        values = tuple(float(v) for v in rest.strip().strip("[]").split(","))
    except ValueError:
        values = ()
    if not eq or not name.strip() or len(values) < 2 or not all(map(math.isfinite, values)):
        raise ConfigError(f"--scan {text!r}: write NAME=V1,V2,… (two values or more), e.g. link2.joint_friction=0,0.1,0.2")
    return ScanSpec(name.strip(), values)


@dataclass
class Scan:
    """What a scan found: [(value, cost)] on `segments`, and the value it chose (the cheapest)."""

    name: str
    trials: list
    chosen: float
    segments: list


def _cost_at(problem: Problem, values: dict) -> float:
    try:
        sim = problem.simulate(values)
    except ConfigError:
        return math.inf
    return float(np.sum(problem.residuals(sim) ** 2))


def _pool_cost(values: dict) -> float:
    return _cost_at(_POOL_PROBLEM, values)


def costs(problem: Problem, trials: list[dict], jobs: int = 1) -> list[float]:
    """The fit's cost (Σ squared residuals over problem.segments) of each trial {name: value} set on the
    starting configuration, over `jobs` processes; inf where the configuration is refused."""
    if jobs <= 1 or len(trials) < 2:
        return [_cost_at(problem, v) for v in trials]
    with _fork_pool(problem, min(jobs, len(trials))) as pool:
        return list(pool.map(_pool_cost, trials))


def apply_scans(problem: Problem, scans, jobs: int = 1) -> tuple[Problem, list[Scan]]:
    """Each scan in turn: its parameter tried at each value (the others at their starting values and the
    earlier scans' choices), judged on problem.segments only, and set to the cheapest in the problem's
    base: the starting value of a free parameter, the held value of any other. Returns the problem to fit
    and what each scan found."""
    done = []
    for spec in scans:
        get_value(problem.base, spec.name)  # ConfigError naming an unknown parameter
        c = costs(problem, [{spec.name: v} for v in spec.values], jobs)
        best = spec.values[int(np.argmin(c))]
        free = next((p for p in problem.free if p.name == spec.name), None)
        if free is not None and not free.low <= best <= free.high:
            raise ConfigError(f"--scan {spec.name}: the chosen {best:g} is outside its --free bounds "
                              f"[{free.low:g}, {free.high:g}]")
        done.append(Scan(spec.name, list(zip(spec.values, c)), best, list(problem.segments)))
        problem = replace(problem, base=set_values(problem.base, {spec.name: best}))
    return problem, done


def replay_through(problem: Problem, values: dict, windows) -> tuple[Problem, dict, Scores]:
    """The problem's configuration with `values` set, replayed through every window (T0, T1) s: the
    problem of those windows, its replay, and the scores of each window."""
    p = replace(problem, base=problem.configuration(values), free=[], segments=[tuple(w) for w in windows])
    sim = p.simulate()
    return p, sim, score(p, sim, p.segments)


@dataclass
class Fold:
    """One fold of a cross-validation: fitted (after its scans) on every segment but `left_out`, then
    scored on all of them."""

    left_out: tuple
    scans: list
    result: Result
    scores: Scores  #: over the fold's fitted segments and the left-out one


def staged(problem: Problem, fit: Callable[[Problem], Result], scans=(), passes: int = 1,
           jobs: int = 1) -> tuple[Result, list[Scan]]:
    """`passes` rounds of the scans, then the fit, each round from the previous one's values (a scan judged on
    a fitted model sees what it cannot at a data sheet's values; a fresh trust region goes on where the last
    one ran out). The Result's start and its starting cost are the first round's; its replays all of them."""
    if passes < 1:
        raise ConfigError(f"passes: need 1 or more, got {passes!r}")
    first, found, res, spent = None, [], None, 0
    for _ in range(passes):
        problem, done = apply_scans(problem, scans, jobs)
        found += done
        res = fit(problem)
        first, spent = first or res, spent + res.evaluations
        problem = replace(problem, base=problem.configuration(res.values))
    return replace(res, start=first.start, cost_start=first.cost_start, sim_start=first.sim_start,
                   evaluations=spent), found


def cross_validate(problem: Problem, fit: Callable[[Problem], tuple[Result, list[Scan]]]) -> list[Fold]:
    """k-fold over problem.segments (k = their number, ≥ 2): each segment left out in turn; fit(problem) (its
    scans and fit: :func:`staged`) sees the others only, from the same starting values; the fold is then
    scored on every segment."""
    if len(problem.segments) < 2:
        raise ConfigError("--cross-validate: needs two segments or more (--segment T0:T1, repeated)")
    folds = []
    for i, left in enumerate(problem.segments):
        others = [s for j, s in enumerate(problem.segments) if j != i]
        res, done = fit(replace(problem, segments=others))
        # res.problem: the last round's, whose base holds what the scans chose (a held parameter's value)
        folds.append(Fold(tuple(left), done, res, replay_through(res.problem, res.values, others + [left])[2]))
    return folds


@dataclass
class FrequencyFit:
    base: dict  #: full values (core.arm)
    free: list
    targets: list
    hold_joints: bool
    start: dict
    values: dict
    before: list
    after: list
    message: str

    def configuration(self) -> dict:
        return set_values(self.base, self.values)

    def overlay(self) -> dict:
        return overlay_of(self.base, self.values)


def flexible_frequencies(data: dict, hold_joints: bool, count: int) -> list[float]:
    """The first `count` bending (and joint) frequencies, Hz, of an arm (a parameter mapping or full values)
    at its initial positions."""
    from ..core.arm import build_arm
    from ..core.linear import frequencies

    arm = build_arm(data)
    sp = frequencies(arm.model, list(arm.values["initial_positions"]), hold_joints=hold_joints)
    return [float(f) for f, k in zip(sp.frequencies_hz, sp.kind) if k != "axial"][:count]


def fit_frequencies(base: dict, free: list[FreeParameter], targets_hz, hold_joints: bool = False) -> FrequencyFit:
    """Fit free parameters so that the first len(targets_hz) flexible frequencies are the targets (Hz)."""
    from scipy.optimize import least_squares

    targets = [float(f) for f in targets_hz]
    if not targets or any(not f > 0 for f in targets):
        raise ConfigError(f"--frequencies: need positive frequencies in Hz, got {targets_hz!r}")
    if not free:
        raise ConfigError("--free: name at least one parameter to fit (NAME=LOW:HIGH)")
    base = arm_values(base)
    start = starting_values(base, free)

    def config(x):
        return set_values(base, {p.name: p.from_x(float(v)) for p, v in zip(free, x)})

    def fun(x):
        f = flexible_frequencies(config(x), hold_joints, len(targets))
        f = f + [0.0] * (len(targets) - len(f))
        return (np.array(f) - targets) / np.array(targets)

    x0 = np.array([p.to_x(start[p.name]) for p in free])
    sol = least_squares(fun, x0, bounds=([p.to_x(p.low) for p in free], [p.to_x(p.high) for p in free]),
                        x_scale="jac", xtol=1e-12, ftol=1e-12)
    values = {p.name: p.from_x(float(v)) for p, v in zip(free, sol.x)}
    return FrequencyFit(base, free, targets, hold_joints, start, values,
                        flexible_frequencies(base, hold_joints, len(targets) + 1),
                        flexible_frequencies(config(sol.x), hold_joints, len(targets) + 1), sol.message)
