"""A recording to calibrate against: sample times and named channels, from a bag, a CSV or an .npz.

Channels (each (K, N), one column per joint or link, SI units):

    theta        rad     joint angles                    theta_dot    rad/s   joint rates
    gauge_angle  rad     root strain gauge as a tip angle, α = M(0)·L/(3EI)
    gauge_rate   rad/s   its rate                        root_moment  N m     root bending moment
    tip_v        m       tip deflection                  torque       N m     joint torques (open-loop input)
    setpoint     rad     the controller's set-points (closed-loop input)

A column map says where each channel is, one source per joint: ``{"theta": ["X1[:,0]", "X2[:,0]"]}``
for an .npz (``KEY`` or ``KEY[:,j]``), ``{"theta": ["theta1", "theta2"]}`` for a CSV's columns or a bag
(a bag written by `record` or `ros2 bag record` of the sim's topics reads as the CSV columns of
runs.run_data: theta1…, theta_dot1…, tau1…, tip_v1…, root_moment1…). A bag or CSV of this tool needs
no map: :data:`DEFAULT_MAP` is used.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.parameters import ConfigError

CHANNELS = ("theta", "theta_dot", "gauge_angle", "gauge_rate", "root_moment", "tip_v", "torque", "setpoint")
#: the run_data columns of each channel, per joint ({i}: 1-based)
DEFAULT_MAP = {"theta": "theta{i}", "theta_dot": "theta_dot{i}", "torque": "tau{i}", "tip_v": "tip_v{i}",
               "root_moment": "root_moment{i}"}


@dataclass
class Recording:
    t: np.ndarray                    #: (K,) s
    channels: dict                   #: {channel: (K, N) array}
    source: str = ""
    #: the torque at sample k acted over the step that ended at t_k (this tool's joint_states effort and
    #: CSV columns), not over the one that starts there (a rig's logged command, held: the default)
    torque_ends_step: bool = False

    @property
    def n_joints(self) -> int:
        return next(iter(self.channels.values())).shape[1]

    def need(self, name: str) -> np.ndarray:
        if name not in self.channels:
            raise ConfigError(f"{name}: the recording {self.source} has no such channel (it has: "
                              f"{', '.join(self.channels) or 'none'}); map it with --map {name}=...")
        return self.channels[name]

    def segment(self, t0: float, t1: float) -> slice:
        """The samples t0 ≤ t < t1 as a slice; ConfigError if the segment is outside the recording."""
        if not t0 < t1:
            raise ConfigError(f"segment {t0:g}:{t1:g}: the start must be before the end")
        if t0 < self.t[0] - 1e-9 or t1 > self.t[-1] + 1e-6 + np.median(np.diff(self.t)):
            raise ConfigError(f"segment {t0:g}:{t1:g}: outside the recording ({self.t[0]:g} … {self.t[-1]:g} s)")
        a, b = np.searchsorted(self.t, [t0 - 1e-9, t1 - 1e-9])
        return slice(int(a), int(b))


_KEY = re.compile(r"^(?P<key>[A-Za-z_][A-Za-z0-9_]*)(\[:,\s*(?P<col>-?\d+)\])?$")


def _npz_column(arrays, expr: str, channel: str, path) -> np.ndarray:
    m = _KEY.match(expr.strip())
    if not m:
        raise ConfigError(f"{channel}: {expr!r} is not KEY or KEY[:,j]")
    key = m["key"]
    if key not in arrays:
        raise ConfigError(f"{channel}: {path} has no array {key!r} (it has: {', '.join(arrays)})")
    a = np.asarray(arrays[key], dtype=float)
    if m["col"] is not None:
        if a.ndim != 2 or not -a.shape[1] <= int(m["col"]) < a.shape[1]:
            raise ConfigError(f"{channel}: {key} has shape {a.shape}, no column {m['col']}")
        a = a[:, int(m["col"])]
    if a.ndim != 1:
        raise ConfigError(f"{channel}: {key} has shape {a.shape}; pick a column with {key}[:,j]")
    return a


def load(path: str, column_map: dict | None = None, n_joints: int | None = None, time_key: str = "t") -> Recording:
    """The recording at path (.npz, .csv, a bag directory or .mcap/.db3) through column_map (see module doc)."""
    p = Path(path)
    if not p.exists():
        raise ConfigError(f"recording: no such file or directory {path!r}")
    if p.suffix == ".npz":
        arrays = dict(np.load(p))
        if time_key not in arrays:
            raise ConfigError(f"recording: {path} has no time array {time_key!r}")
        t = np.asarray(arrays[time_key], dtype=float).ravel()
        if not column_map:
            raise ConfigError(f"recording: {path} is an .npz: give a column map (--map theta=KEY[:,0],KEY[:,1] …)")
        channels = {}
        for name, exprs in column_map.items():
            _known(name)
            channels[name] = np.column_stack([_npz_column(arrays, e, name, path) for e in sources(exprs)])
    else:
        from ..runs.run_data import read_run

        try:
            cols, data = read_run(str(p))
        except (OSError, ValueError) as exc:
            raise ConfigError(f"recording: cannot read {path}: {exc}") from None
        if "t" not in cols:
            raise ConfigError(f"recording: {path} has no column 't'")
        t = data[:, cols.index("t")]
        N = n_joints or sum(1 for c in cols if re.fullmatch(r"theta\d+", c))
        mapping = column_map or {k: [v.format(i=i + 1) for i in range(N)] for k, v in DEFAULT_MAP.items()}
        channels = {}
        for name, names in mapping.items():
            _known(name)
            missing = [c for c in sources(names) if c not in cols]
            if missing and column_map:
                raise ConfigError(f"{name}: {path} has no column {missing[0]!r} (it has: {', '.join(cols)})")
            if missing:
                continue
            block = np.column_stack([data[:, cols.index(c)] for c in sources(names)])
            if column_map or np.isfinite(block).any():
                channels[name] = block
    lengths = {k: v.shape[0] for k, v in channels.items()}
    if any(n != t.size for n in lengths.values()):
        raise ConfigError(f"recording: channel lengths {lengths} differ from the time base ({t.size})")
    if not np.all(np.diff(t) > 0):
        raise ConfigError(f"recording: {path}: the time base is not increasing")
    return Recording(t, channels, str(path), torque_ends_step=p.suffix != ".npz")


def sources(v) -> list:
    """'A,B[:,1]' or a list → the per-joint sources (the comma inside KEY[:,j] is not a separator)."""
    return [x.strip() for x in re.split(r",(?![^\[]*\])", v)] if isinstance(v, str) else list(v)


def _known(name: str) -> None:
    if name not in CHANNELS:
        raise ConfigError(f"{name}: unknown channel (known: {', '.join(CHANNELS)})")
