"""What evaluate runs: a scenario (initial state, target or trajectory, duration, disturbances, payload).

No ROS: the sim parameters a scenario sets (:meth:`Scenario.parameters`) and its reference trajectory as
numbers; ros.observer turns the trajectory into a trajectory_msgs/JointTrajectory.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


#: rad: the settling band of evaluate's metrics (angles only) and of "at the target"
SETTLING_TOLERANCE = 5e-3
#: rad/s: "at the target" also asks every joint at rest within this (the controllers' log line, the benches)
AT_REST = 1e-2


def at_target(theta, theta_dot, target, tolerance: float = SETTLING_TOLERANCE) -> bool:
    """"At the target", the one definition (the controllers' log line, bench/controller_runs.py, the
    README): every joint within `tolerance` rad of its target and turning slower than AT_REST rad/s.
    evaluate's settling_time asks the angles only, and that they stay (runs.metrics)."""
    return bool(np.all(np.abs(np.asarray(theta) - target) < tolerance) and np.all(np.abs(theta_dot) < AT_REST))


@dataclass
class Scenario:
    """What to run: all times in simulation time (s), angles rad, torques N m.

    A trajectory to track instead of a step to a target: ``trajectory`` is a list of points
    ``{time_from_start: s, positions: [rad, ...], velocities: [rad/s, ...] (optional)}``, as a
    trajectory_msgs/JointTrajectory's; the initial state is its first point and time counts from the
    start of the run (t = 0), joint_trajectory_controller's rule. evaluate publishes it (reliable,
    transient local, header stamp 0) on ``reference_topic`` before it starts the controller, whose
    command line gets ``{reference_topic}`` replaced; target defaults to its last point, and the
    tracking metrics compare the run with it.
    """
    target: list | None = None  #: None: the trajectory's last point
    duration: float = 10.0
    initial_positions: list | None = None  #: None: the configuration's
    tolerance: float = SETTLING_TOLERANCE  #: rad, for settling
    disturbances: list = field(default_factory=list)  #: [{start, end, torque: [...]}, ...]
    payload_mass: float | None = None
    payload_inertia: float | None = None
    sim_params: dict = field(default_factory=dict)  #: extra sim parameters (name: value)
    trajectory: list = field(default_factory=list)  #: [{time_from_start, positions, velocities?}, ...]
    joint_names: list | None = None  #: of the reference trajectory; None: joint1 … jointN
    reference_topic: str = "/flexarm_eval/reference_trajectory"

    def __post_init__(self):
        if self.trajectory:
            times, P, V = self.reference_points()
            if self.target is None:
                self.target = [float(x) for x in P[-1]]
        elif self.target is None:
            raise ValueError("target: required (or a trajectory to track)")

    def reference_points(self):
        """(times (K,) s, positions (K, N) rad, velocities (K, N) rad/s or None) of the trajectory, validated."""
        from ..core.trajectories import PreparedTrajectory, TrajectoryError

        times, P, V = [], [], []
        for k, pt in enumerate(self.trajectory):
            if not isinstance(pt, dict) or "time_from_start" not in pt or "positions" not in pt:
                raise ValueError(f"trajectory[{k}]: need time_from_start and positions")
            unknown = set(pt) - {"time_from_start", "positions", "velocities"}
            if unknown:
                raise ValueError(f"trajectory[{k}]: unknown key {sorted(unknown)[0]!r}")
            times.append(pt["time_from_start"])
            P.append(pt["positions"])
            V.append(pt.get("velocities"))
        if any(v is None for v in V) and not all(v is None for v in V):
            raise ValueError("trajectory: velocities on every point or on none")
        try:
            times = np.asarray(times, dtype=float)
            P = np.asarray(P, dtype=float)
            V = None if V[0] is None else np.asarray(V, dtype=float)
            PreparedTrajectory(times, P, V)
        except (TrajectoryError, ValueError) as exc:
            raise ValueError(f"trajectory: {exc}") from None
        return times, P, V

    def reference(self, theta0, theta_dot0):
        """The trajectory as the controller tracks it from the initial state (core.trajectories.JointTrajectory)."""
        from ..core.trajectories import from_waypoints

        times, P, V = self.reference_points()
        return from_waypoints(0.0, theta0, theta_dot0, times, P, V)

    @classmethod
    def from_yaml(cls, path: str, **overrides) -> "Scenario":
        import yaml

        data = yaml.safe_load(Path(path).read_text()) or {}
        unknown = set(data) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"{path}: unknown scenario key {sorted(unknown)[0]!r} "
                             f"(known: {', '.join(cls.__dataclass_fields__)})")
        data.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**data)

    def parameters(self) -> dict:
        """The sim parameters this scenario sets (besides the configuration file)."""
        p = {"lockstep": True, "end_time": float(self.duration), "command_timeout": 0.0, **self.sim_params}
        if self.initial_positions is not None:
            p["initial_positions"] = [float(x) for x in self.initial_positions]
        if self.payload_mass is not None:
            p["payload_mass"] = float(self.payload_mass)
        if self.payload_inertia is not None:
            p["payload_inertia"] = float(self.payload_inertia)
        if self.disturbances:
            flat = []
            for k, d in enumerate(self.disturbances):
                try:
                    flat += [float(d["start"]), float(d["end"])] + [float(x) for x in d["torque"]]
                except (KeyError, TypeError, ValueError) as exc:
                    raise ValueError(f"disturbances[{k}]: need start, end and torque (one per joint): {exc}") from None
            p["disturbance"] = flat
        return p

    def pulse_windows(self) -> list[tuple[float, float]]:
        """[(start, end)] s of the torque pulses (what the plots shade); parameters() checks them."""
        return [(float(d["start"]), float(d["end"])) for d in self.disturbances]
