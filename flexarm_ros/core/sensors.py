"""Sensor models: what a real encoder, strain gauge or accelerometer reports instead of the exact value.

Each sensor (a group of channels sampled together, e.g. the N joint encoders)
turns the exact values x_k of its k-th sample into the reading

    y_k = quantise( s·x_{k−latency} + w_k + b + β_k )

    s    the sensitivity (scale_factor, 1 = exact): a strain gauge whose calibration is off reads
         s × the true value (fitted by `identify`, docs/calibration.md)
    w_k  white gaussian noise, N(mean, stddev²), new every sample
    b    constant bias, drawn once per run (and at reset) from N(bias_mean, bias_stddev²)
    β_k  bias drift: a first-order Gauss–Markov process of correlation time τ
         (dynamic_bias_correlation_time) and intensity σ_b (dynamic_bias_stddev):
         β_{k+1} = φ β_k + N(0, σ_b² τ/2 (1 − φ²)),  φ = exp(−Δt/τ),  β_0 = 0,
         so Var β grows as σ_b² t for t ≪ τ (a random walk) and settles at σ_b² τ/2
    quantise  round to the nearest multiple of `precision` (type gaussian_quantized) and,
         for a joint encoder, to whole counts (2π/counts_per_revolution rad)

and, where ``lowpass_hz`` > 0, reports that reading through a second-order low-pass filter
(core/filters.py: ω_c = 2π·lowpass_hz, ζ = lowpass_zeta, exact for the reading held over each sample,
the filter at rest at the first reading): the filtered value, or for ``joint_velocity`` with
``derivative_of_position`` its filtered derivative of the joint_position reading — what a rig's logger
stores when it differentiates its encoder through a filter (Quanser's 2-DOF Serial Flexible Link).
A filtered reading at sample k is the filter's output at that instant, before reading k acts.

The names and the formulas are SDF's ``<noise>`` element as gz-sensors implements it
(types none / gaussian / gaussian_quantized); two differences, both deliberate: Gazebo
flips the sign of the drawn bias with probability ½ (here a bias_mean means what it
says), and ``latency_steps`` (a reading that describes the state `latency_steps`
integration steps ago) and ``counts_per_revolution`` are ours. Type ``none`` leaves
the noise out; latency and the encoder's counts act whatever the type.

Reproducibility: every random number comes from one numpy Generator per sensor,
seeded from (seed, sensor index) through numpy's SeedSequence; a sensor samples at
fixed steps whether anybody listens or not, so a run (in lockstep: bit for bit) is
a function of the seed alone.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from .config import ConfigError
from .filters import SecondOrderFilter
from .parameters import param

NOISE_TYPES = ("none", "gaussian", "gaussian_quantized")
SQRT_HALF = math.sqrt(0.5)

#: the sensors, in seeding order; (channels per joint or per arm, unit of the noise)
SENSORS = {
    "joint_position": ("per joint", "rad"),
    "joint_velocity": ("per joint", "rad/s"),
    "tip_deflection": ("per link: u, v", "m"),
    "root_wrench": ("per link: axial N, shear N, moment N m", "N or N m"),
    "tip_acceleration": ("x, y", "m/s²"),
    "end_effector_pose": ("x m, y m, angle rad", "m or rad"),
}
PER_JOINT = ("joint_position", "joint_velocity", "tip_deflection", "root_wrench")
#: channels of each sensor per joint (per-joint sensors) or in all (the others)
WIDTH = {"joint_position": 1, "joint_velocity": 1, "tip_deflection": 2, "root_wrench": 3,
         "tip_acceleration": 2, "end_effector_pose": 3}


@dataclass(frozen=True)
class NoiseParams:
    """One sensor's model; every number is one value per joint for the per-joint sensors (tuples), else one."""

    # descriptions in {unit}: the sensor's own (SENSORS); ranges per value
    type: str = param("none", "none (exact), gaussian (noise, bias, drift) or gaussian_quantized (and rounded to "
                              "precision), as SDF's <noise type>; latency_steps and counts_per_revolution act "
                              "whatever the type", choices=NOISE_TYPES)
    mean: tuple = param((0.0,), "mean of the white noise, {unit}", "", -1e9, 1e9)
    stddev: tuple = param((0.0,), "standard deviation of the white noise, {unit}", "", 0.0, 1e9)
    bias_mean: tuple = param((0.0,), "mean of the constant bias drawn per run, {unit}", "", -1e9, 1e9)
    bias_stddev: tuple = param((0.0,), "standard deviation of the constant bias drawn per run, {unit}", "",
                               0.0, 1e9)
    dynamic_bias_stddev: tuple = param((0.0,), "intensity σ_b of the bias drift (Gauss–Markov; Var grows as "
                                               "σ_b² t, settles at σ_b² τ/2), {unit}/√s", "", 0.0, 1e9)
    dynamic_bias_correlation_time: tuple = param((0.0,), "correlation time τ of the bias drift, s (0: no drift)",
                                                 "", 0.0, 1e9)
    precision: tuple = param((0.0,), "quantisation step (type gaussian_quantized), {unit} (0: none)", "", 0.0, 1e9)
    counts_per_revolution: tuple = param((0.0,), "encoder resolution: readings in whole counts of 2π/counts rad "
                                                 "(0: exact)", "", 0.0, 1e9)
    lowpass_hz: tuple = param((0.0,), "cut-off of a second-order low-pass filter on the reading, Hz (0: none)",
                              "", 0.0, 1e9)
    lowpass_zeta: tuple = param((SQRT_HALF,), "damping ratio of that filter (0.7071: Butterworth)", "", 1e-6, 1e9)
    scale_factor: tuple = param((1.0,), "sensitivity: the reading is scale_factor × the true value, before the "
                                        "noise (1: exact; a gauge's calibration error), dimensionless", "",
                                1e-6, 1e6)
    latency_steps: int = param(0, "the reading describes the state this many integration steps before its stamp",
                               "", 0, 100000)
    derivative_of_position: bool = param(False, "read the filtered derivative of the joint_position reading "
                                                "(needs lowpass_hz > 0; the noise fields then act on the position "
                                                "it differentiates, rad), as a rig differentiates its encoder")

    @staticmethod
    def make(n: int = 1, type: str = "gaussian", latency_steps: int = 0, **values) -> "NoiseParams":
        """A model for n values per field: a scalar value is repeated n times, the rest take their default."""
        defaults = {f: NoiseParams.__dataclass_fields__[f].default[0] for f in NOISE_FIELDS}
        return NoiseParams(type=type, latency_steps=latency_steps,
                           **{f: tuple(np.broadcast_to(np.asarray(values.pop(f, defaults[f]), dtype=float),
                                                       (n,)).tolist())
                              for f in NOISE_FIELDS}, **values)

    @property
    def active(self) -> bool:
        """Does the model change anything (noise, quantisation, latency, a filter or a scale factor)?"""
        if self.latency_steps or any(self.counts_per_revolution) or any(self.lowpass_hz) \
                or self.derivative_of_position or any(s != 1.0 for s in self.scale_factor):
            return True
        return self.type != "none" and any(any(getattr(self, f)) for f in
                                           ("mean", "stddev", "bias_mean", "bias_stddev", "dynamic_bias_stddev",
                                            "precision"))


NOISE_FIELDS = ("mean", "stddev", "bias_mean", "bias_stddev", "dynamic_bias_stddev",
                "dynamic_bias_correlation_time", "precision", "counts_per_revolution", "lowpass_hz", "lowpass_zeta",
                "scale_factor")


class Sensor:
    """One sensor's mutable state (bias, drift, delay line, random stream) around its constant model.

    n_channels: readings per sample; per_channel: the parameters' index for each channel (a per-joint
    value applies to all of that joint's channels); sample_dt: s between samples (the drift's Δt).
    """

    def __init__(self, name: str, params: NoiseParams, n_channels: int, per_channel, sample_dt: float,
                 every: int, rng: np.random.Generator):
        self.name, self.params, self.every, self.rng = name, params, every, rng
        idx = np.asarray(per_channel, dtype=int)

        def arr(f):
            return np.asarray(getattr(params, f), dtype=float)[idx]

        self.n = n_channels
        self.scale = arr("scale_factor")
        self.scaled = bool((self.scale != 1.0).any())
        noisy = params.type != "none"
        self.mean = arr("mean") if noisy else np.zeros(n_channels)
        self.stddev = arr("stddev") if noisy else np.zeros(n_channels)
        self.bias_mean, self.bias_stddev = (arr("bias_mean"), arr("bias_stddev")) if noisy else \
            (np.zeros(n_channels), np.zeros(n_channels))
        tau = arr("dynamic_bias_correlation_time")
        sigma_b = arr("dynamic_bias_stddev") if noisy else np.zeros(n_channels)
        drift = (tau > 0) & (sigma_b > 0)
        self.phi = np.where(drift, np.exp(-sample_dt / np.where(drift, tau, 1.0)), 1.0)
        # exact discretisation of the Gauss–Markov process (gz-sensors': −σ²τ/2·expm1(−2Δt/τ))
        self.drift_sd = np.where(drift, np.sqrt(-sigma_b ** 2 * np.where(drift, tau, 1.0) / 2
                                                 * np.expm1(-2 * sample_dt / np.where(drift, tau, 1.0))), 0.0)
        self.has_drift = bool(drift.any())
        precision = arr("precision") if params.type == "gaussian_quantized" else np.zeros(n_channels)
        count = encoder_step(arr("counts_per_revolution"))
        #: quantisation steps to apply in turn (quantum's pairs)
        self.quanta = [quantum(q) for q in (precision, count) if q.any()]
        self.white = bool(self.stddev.any())
        self.latency = int(params.latency_steps)
        f_c = arr("lowpass_hz")
        self.derivative = bool(params.derivative_of_position)
        # a channel without a cut-off passes through (its filter is never read)
        self.lowpass = SecondOrderFilter(np.where(f_c > 0, f_c, 1.0), arr("lowpass_zeta"), sample_dt, n_channels) \
            if f_c.any() else None
        self.filtered = f_c > 0
        self.reset()

    def reset(self) -> None:
        """A new run: a new bias, no drift, an empty delay line (the random stream goes on)."""
        self.bias = self.bias_mean + self.bias_stddev * self.rng.standard_normal(self.n) \
            if self.bias_stddev.any() else self.bias_mean.copy()
        self.offset = self.mean + self.bias  #: constant over the run
        self.has_offset = bool(self.offset.any())
        self.beta = np.zeros(self.n)
        self.line: deque = deque()
        self.initial: np.ndarray | None = None  #: what the sensor reads before `latency` steps have passed
        self.started = False  #: has the filter had its first reading (it starts at rest there)?

    def captures_at(self, step: int) -> bool:
        """Must the exact value at this step be kept (it will be read `latency` steps later)?"""
        return (step + self.latency) % self.every == 0

    def capture(self, x) -> None:
        self.line.append(np.array(x, dtype=float))

    def sample(self, step: int) -> np.ndarray:
        """The reading of the sample due at `step` (a multiple of every), from the captured value."""
        y = self.line.popleft() if step >= self.latency else self.initial.copy()
        if self.scaled:
            y *= self.scale
        if self.has_offset:
            y += self.offset
        if self.white:
            y += self.stddev * self.rng.standard_normal(self.n)
        if self.has_drift:
            y += self.beta
            self.beta = self.phi * self.beta + self.drift_sd * self.rng.standard_normal(self.n)
        for q, mask in self.quanta:
            y = quantise(y, q, mask)
        if self.lowpass is not None:
            f = self.lowpass
            if not self.started:
                f.reset(y)
                self.started = True
            out = np.where(self.filtered, f.rate if self.derivative else f.value, y)
            f.update(y)
            return out
        return y


def encoder_step(counts) -> np.ndarray:
    """rad per count of encoders with `counts` per revolution, per channel (0 where a channel has none)."""
    counts = np.asarray(counts, dtype=float)
    return np.where(counts > 0, 2 * math.pi / np.where(counts > 0, counts, 1.0), 0.0)


def quantum(step: np.ndarray) -> tuple:
    """(step per channel with 1 where none, the channels quantised or None: all) for :func:`quantise`."""
    return np.where(step > 0, step, 1.0), None if (step > 0).all() else step > 0


def quantise(y: np.ndarray, q: np.ndarray, mask) -> np.ndarray:
    """y rounded to the nearest multiple of q on the channels of mask (None: every channel)."""
    r = np.round(y / q) * q
    return r if mask is None else np.where(mask, r, y)


@dataclass
class Readings:
    """What the sensors report at their last samples (arrays, sensor units; None until the first)."""

    joint_position: np.ndarray | None = None    #: (N,) rad
    joint_velocity: np.ndarray | None = None    #: (N,) rad/s
    tip_deflection: np.ndarray | None = None    #: (N, 2) m: u(L), v(L)
    root_wrench: np.ndarray | None = None       #: (N, 3): axial N, shear N, moment N m
    tip_acceleration: np.ndarray | None = None  #: (2,) m/s², world frame
    end_effector_pose: np.ndarray | None = None  #: (3,): x m, y m, angle rad, world frame
    fresh: set = field(default_factory=set)     #: the sensors sampled at the last step


def exact_values(name: str, Q: np.ndarray, Qd: np.ndarray, out, N: int) -> np.ndarray:
    """The exact value vector of one sensor (its channel order) at a state and its outputs."""
    if name == "joint_position":
        return Q[:N]
    if name == "joint_velocity":
        return Qd[:N]
    if name == "tip_deflection":
        x = np.empty(2 * N)
        x[0::2], x[1::2] = out.tip_u, out.tip_v
        return x
    if name == "root_wrench":
        x = np.empty(3 * N)
        x[0::3], x[1::3], x[2::3] = out.root_axial, out.root_shear, out.root_moment
        return x
    if name == "tip_acceleration":
        return np.asarray(out.tip_acceleration, dtype=float)
    return np.array([out.tip_position[0], out.tip_position[1], out.tip_angle])


class SensorSuite:
    """Every modelled sensor of an arm; call :meth:`after_step` after each integration step.

    models: {sensor name: NoiseParams} (only the active ones need be given); every: {sensor name:
    steps between samples} (a sensor not named: every step); dt: s per step; seed: the run's seed (an int ≥ 0).
    """

    def __init__(self, models: dict, n_joints: int, dt: float, every: dict, seed: int):
        self.N = n_joints
        seeds = np.random.SeedSequence(int(seed)).spawn(len(SENSORS))
        self.sensors: dict[str, Sensor] = {}
        for k, name in enumerate(SENSORS):
            p = models.get(name)
            if p is None or not p.active:
                continue
            w = WIDTH[name]
            per_channel = np.repeat(np.arange(n_joints), w) if name in PER_JOINT else np.zeros(w, dtype=int)
            n = int(every.get(name, 1))
            self.sensors[name] = Sensor(name, p, len(per_channel), per_channel, n * dt, n,
                                        np.random.Generator(np.random.PCG64(seeds[k])))
        self.needs_outputs = any(n not in ("joint_position", "joint_velocity") for n in self.sensors)
        v = self.sensors.get("joint_velocity")
        #: joint_velocity differentiates the joint_position reading (sampled at the same steps)
        self.velocity_from_position = v is not None and v.derivative
        if self.velocity_from_position and every.get("joint_velocity", 1) != every.get("joint_position", 1):
            raise ConfigError("sensors.joint_velocity.derivative_of_position: joint_position and joint_velocity "
                              "must sample at the same rate")
        self.readings = Readings()

    def reset(self) -> None:
        for s in self.sensors.values():
            s.reset()
        self.readings = Readings()

    def after_step(self, step: int, Q: np.ndarray, Qd: np.ndarray, outputs) -> None:
        """Capture what will be read later, sample what is due at `step` (outputs: a callable → Outputs).

        Call it at step 0 too (the initial state, after a reset): every sensor samples there.
        """
        r = self.readings
        r.fresh = set()
        out = None
        for name, s in self.sensors.items():
            if s.captures_at(step) or step == 0:
                if out is None and name not in ("joint_position", "joint_velocity"):
                    out = outputs()
                x = exact_values(name, Q, Qd, out, self.N)
                if name == "joint_velocity" and self.velocity_from_position:
                    x = r.joint_position if "joint_position" in r.fresh else Q[:self.N]
                if step == 0:
                    s.initial = np.array(x, dtype=float)
                if s.captures_at(step):
                    s.capture(x)
            if step % s.every == 0:
                y = s.sample(step)
                setattr(r, name, y.reshape(self.N, WIDTH[name]) if name in ("tip_deflection", "root_wrench") else y)
                r.fresh.add(name)


def check_noise(name: str, p: NoiseParams, n_joints: int) -> NoiseParams:
    """ConfigError naming `sensors.<name>.<field>` unless p is a valid model for n_joints joints."""
    where = f"sensors.{name}"
    if p.type not in NOISE_TYPES:
        raise ConfigError(f"{where}.type: must be one of {', '.join(NOISE_TYPES)}, got {p.type!r}")
    n = n_joints if name in PER_JOINT else 1
    for f in NOISE_FIELDS:
        v = getattr(p, f)
        if len(v) != n:
            raise ConfigError(f"{where}.{f}: need {n} value{'s (one per joint)' if n > 1 else ''}, got {len(v)}")
        for k, x in enumerate(v):
            if not math.isfinite(x):
                raise ConfigError(f"{where}.{f}[{k}]: must be finite, got {x!r}")
            if f == "scale_factor" and not x > 0:  # before the >= 0 rule: 0 is refused too
                raise ConfigError(f"{where}.{f}[{k}]: must be > 0 (1: exact), got {x!r}")
            if f not in ("mean", "bias_mean") and x < 0:
                raise ConfigError(f"{where}.{f}[{k}]: must be >= 0, got {x!r}")
    if name != "joint_position" and any(p.counts_per_revolution):
        raise ConfigError(f"{where}.counts_per_revolution: only the joint encoders (joint_position) count")
    for k, (f_c, zeta) in enumerate(zip(p.lowpass_hz, p.lowpass_zeta)):
        if f_c > 0 and zeta <= 0:
            raise ConfigError(f"{where}.lowpass_zeta[{k}]: must be > 0 where lowpass_hz > 0, got {zeta!r}")
    if not isinstance(p.derivative_of_position, bool):
        raise ConfigError(f"{where}.derivative_of_position: must be true or false, got {p.derivative_of_position!r}")
    if p.derivative_of_position:
        if name != "joint_velocity":
            raise ConfigError(f"{where}.derivative_of_position: only joint_velocity differentiates a reading")
        if p.latency_steps:
            raise ConfigError(f"{where}.latency_steps: with derivative_of_position the delay is joint_position's "
                              f"(set sensors.joint_position.latency_steps), got {p.latency_steps!r}")
        if not all(f_c > 0 for f_c in p.lowpass_hz):
            raise ConfigError(f"{where}.lowpass_hz: derivative_of_position needs a cut-off > 0 for every joint, "
                              f"got {list(p.lowpass_hz)}")
    if isinstance(p.latency_steps, bool) or not isinstance(p.latency_steps, int) or p.latency_steps < 0:
        raise ConfigError(f"{where}.latency_steps: must be an integer >= 0, got {p.latency_steps!r}")
    return p
