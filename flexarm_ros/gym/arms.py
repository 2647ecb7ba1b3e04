"""B arms doing the reach task: the one implementation behind the single and the vector environment.

Observation per arm (float32, N joints): [θ (N) rad, θ̇ (N) rad/s, v(L) (N) m, v̇(L) (N) m/s, θ* (N) rad]
— joint angles and rates, each link's transverse tip deflection and its rate, the target. Action per
arm: a ∈ [−1, 1]^N, scaled to the joints' effort_limit (N m), or on an arm whose every joint has a DC
motor to its voltage_limit (V).

Two ways to step, one physics (test_gym.py checks them against each other and against Simulator):
- torque drives with at most Coulomb friction, readings exact or encoder counts only:
  core.batch.ArmBatch, every arm's control period in one compiled call (the counts applied to θ as
  core.sensors does: round(θ/q)·q, q = 2π/counts_per_revolution);
- any other drive or sensor model (a motor, a lag, noise, latency, a filter): one
  core.simulator.Simulator per arm (the Python per step they need), its sensors sampled every step
  and read at the end of the period.

Randomness: each arm draws its targets from its own generator (gymnasium's seeding.np_random), so an
arm of a vector env seeded s + i is the single env seeded s + i, bit for bit.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import kernel
from ..core.actuators import ActuatorParams
from ..core.batch import STATUS_TEXT, ArmBatch
from ..core.chain import ChainModel
from ..core.config import ConfigError, chain_from_mapping, parameters_from_yaml
from ..core.named import configured
from ..core.sensors import SENSORS, encoder_step, models_from_mapping, quantise, quantum
from ..core.simulator import SimSettings, Simulator
from .task import ReachTask, at_goal, goal_point, step_reward


@dataclass(frozen=True)
class ArmConfig:
    """What the environments take from a parameter file (its names; SI units)."""

    chain: object                  #: core.config.ChainParams
    dt: float                      #: s, integration step
    rho_inf: float
    max_iterations: int
    divergence_limit: float
    effort_limit: np.ndarray       #: (N,) N m, the action's scale for torques
    initial_positions: np.ndarray  #: (N,) rad, where every episode starts (at rest)
    actuators: ActuatorParams | None  #: None: ideal torque sources
    sensors: dict                  #: {sensor: NoiseParams}, the active models only
    seed: int                      #: the sensors' seed (SimSettings.seed)


def load_config(path: str, values: dict | None = None) -> ArmConfig:
    """An ArmConfig from a parameter YAML (any preset) with `values` ({name: value}, core.named's names)
    set on it; ConfigError naming the field."""
    data = configured(parameters_from_yaml(path), values or {})
    chain = chain_from_mapping(data)
    N = len(chain.links)
    defaults = SimSettings()

    def per_joint(name, default):
        v = data.get(name, default)
        v = [v] * N if isinstance(v, (int, float)) else list(v)
        if len(v) != N:
            raise ConfigError(f"{name}: need {N} values (one per joint), got {len(v)}")
        return np.asarray(v, dtype=float)

    effort = per_joint("effort_limit", [0.0] * N)
    theta0 = per_joint("initial_positions", [0.0] * N)
    drives = ActuatorParams.from_mapping(data, N)
    return ArmConfig(chain=chain, dt=float(data.get("dt", defaults.dt)),
                     rho_inf=float(data.get("rho_inf", defaults.rho_inf)),
                     max_iterations=int(data.get("max_iterations", defaults.max_iterations)),
                     divergence_limit=float(data.get("divergence_limit", defaults.divergence_limit)),
                     effort_limit=effort, initial_positions=theta0,
                     actuators=drives if drives.active else None, sensors=models_from_mapping(data, N),
                     seed=int(data.get("seed", 0)))


def _encoder_only(sensors: dict, n_joints: int) -> np.ndarray | None:
    """The joints' counts per revolution (N,) when the only sensor model is joint_position's encoder counts
    (no noise, latency or filter: a pure function of θ at the period's end), else None."""
    if not sensors:
        return np.zeros(n_joints)
    p = sensors.get("joint_position")
    if set(sensors) != {"joint_position"} or p.type != "none" or p.latency_steps or any(p.lowpass_hz) \
            or p.derivative_of_position:
        return None
    return np.asarray(p.counts_per_revolution, dtype=float)


def _seeded(seed):
    from gymnasium.utils import seeding

    return seeding.np_random(seed)[0]


class ReachArms:
    """B arms of one configuration, each in its own episode of `task`; compiled None: the compiled loop
    where the models allow it, False: Simulator whatever they are (for comparisons)."""

    def __init__(self, config: ArmConfig, task: ReachTask, B: int, compiled: bool | None = None):
        self.config, self.task, self.B = config, task, int(B)
        self.model = ChainModel(config.chain)
        N = self.N = self.model.layout.n_joints
        self.lengths = self.model.link_lengths.copy()
        self.substeps = int(round(task.control_period / config.dt))
        if self.substeps < 1 or abs(self.substeps * config.dt - task.control_period) > 1e-9 * task.control_period:
            raise ConfigError(f"control_period: {task.control_period:g} s must be a whole multiple of dt = "
                              f"{config.dt:g} s")
        self.target_low, self.target_high = task.target_range(N)
        drives = config.actuators
        self.voltage = drives is not None and bool(drives.motors().all())
        if self.voltage:
            self.scale = np.asarray(drives.voltage_limit, dtype=float)
            if not np.all(self.scale > 0):
                raise ConfigError("actuator.voltage_limit: the action is scaled to it; set one > 0 per joint")
        else:
            self.scale = config.effort_limit
            if not np.all(self.scale > 0):
                raise ConfigError(f"effort_limit: the action is scaled to it; set one > 0 per joint, got "
                                  f"{list(self.scale)}")
        self.counts = _encoder_only(config.sensors, N)
        if (drives is not None and not drives.friction_only) or self.counts is None or compiled is False:
            settings = SimSettings(dt=config.dt, rho_inf=config.rho_inf, max_iterations=config.max_iterations,
                                   initial_positions=tuple(config.initial_positions), command_timeout=0.0,
                                   effort_limit=tuple(config.effort_limit), divergence_limit=config.divergence_limit,
                                   actuators=drives, sensors=config.sensors,
                                   sensor_every={name: 1 for name in SENSORS}, seed=config.seed)
            self.sims = [Simulator(self.model, settings) for _ in range(self.B)]
            self.batch = None
        else:
            self.sims = None
            self.batch = ArmBatch(self.model, self.B, config.dt, config.rho_inf, config.max_iterations,
                                  config.divergence_limit, drives=drives)
            #: the encoders' quantum (core.sensors.quantum), None without encoder counts
            self._count = quantum(encoder_step(self.counts)) if self.counts.any() else None
        self.rngs = [_seeded(None) for _ in range(self.B)]
        self.target = np.zeros((self.B, N))
        self.goal = np.zeros((self.B, 2))
        self.steps = np.zeros(self.B, dtype=np.int64)
        self.at_goal_for = np.zeros(self.B, dtype=np.int64)
        self.faulted = np.zeros(self.B, dtype=bool)
        self.fault_text = [""] * self.B
        self._episode_steps, self._settle_steps = task.episode_steps, task.settle_steps
        self.worst = task.worst_rate(float(self.lengths.sum()), N, config.divergence_limit * float(self.lengths.max()))

    # ------------------------------------------------------------------ episodes
    def seed(self, index: int, seed: int | None) -> None:
        self.rngs[index] = _seeded(seed)

    def reset(self, index: int) -> None:
        """Arm `index` at rest at the initial positions with a new target from its generator."""
        self.target[index] = self.rngs[index].uniform(self.target_low, self.target_high)
        self.goal[index] = goal_point(self.lengths, self.target[index])
        self.steps[index] = 0
        self.at_goal_for[index] = 0
        self.faulted[index] = False
        self.fault_text[index] = ""
        if self.sims is not None:
            self.sims[index].reset()
        else:
            self.batch.reset(index, self.config.initial_positions)

    def state(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """(Q, Q̇) (n_dof,) of arm `index`: θ and the modal coordinates q, exact."""
        if self.sims is not None:
            st = self.sims[index].state
            return st.Q, st.Qd
        return self.batch.Q[index], self.batch.Qd[index]

    # ------------------------------------------------------------------ one control period
    def act(self, action: np.ndarray, active: np.ndarray | None = None) -> None:
        """Apply action (B, N) in [−1, 1] for one control period to the arms `active` (B,) (default all)."""
        a = np.asarray(action, dtype=float).reshape(self.B, self.N)
        if not np.isfinite(a).all():
            bad = np.argwhere(~np.isfinite(a))[0]
            raise ValueError(f"action[{bad[-1]}]: must be finite, got {float(a[tuple(bad)])!r}")
        self.applied = a.clip(-1.0, 1.0)  #: the action of the period, clipped to [−1, 1] (the reward's)
        u = self.applied * self.scale
        if self.sims is None:
            mask = None if active is None else np.asarray(active, dtype=bool)
            self.batch.advance(u, self.substeps, mask)
            status = self.batch.status
            faulted = status >= kernel.NONFINITE
            if mask is not None:
                faulted &= mask
            for b in np.flatnonzero(faulted) if faulted.any() else ():
                self.faulted[b] = True
                self.fault_text[b] = f"{STATUS_TEXT[status[b]]} at t = {self.batch.t[b] + self.config.dt:.6g} s"
        else:
            for b in np.arange(self.B) if active is None else np.flatnonzero(active):
                sim = self.sims[b]
                (sim.command_voltage if self.voltage else sim.command_torque)(u[b])
                for _ in range(self.substeps):
                    if not sim.update():
                        self.faulted[b] = True
                        self.fault_text[b] = sim.status.fault
                        break
        if active is None:
            self.steps += 1
        else:
            self.steps[np.asarray(active, dtype=bool)] += 1

    def observe(self) -> dict:
        """Per arm (B, N) arrays: theta, theta_dot, tip_v, tip_v_rate (the readings where a sensor model is
        on, else exact), and (B, 2) tip_position (exact: the reward's)."""
        if self.sims is None:
            b = self.batch
            theta = b.Q[:, :self.N]
            if self._count is not None:
                theta = quantise(theta, *self._count)
            return {"theta": theta, "theta_dot": b.Qd[:, :self.N], "tip_v": b.tip_v(),
                    "tip_v_rate": b.tip_v_rate(), "tip_position": b.tip_position()}
        rows = {k: [] for k in ("theta", "theta_dot", "tip_v", "tip_v_rate", "tip_position")}
        rates = self.model.tip_deflection_rows
        for sim in self.sims:
            st, out, r = sim.state, sim.outputs, sim.readings
            read = (lambda name, exact: exact if r is None or getattr(r, name) is None else getattr(r, name))
            rows["theta"].append(read("joint_position", st.Q[:self.N]))
            rows["theta_dot"].append(read("joint_velocity", st.Qd[:self.N]))
            td = None if r is None else r.tip_deflection
            rows["tip_v"].append(out.tip_v if td is None else td[:, 1])
            rows["tip_v_rate"].append(rates @ st.Qd)
            rows["tip_position"].append(out.tip_position)
        return {k: np.array(v, dtype=float) for k, v in rows.items()}

    def observation(self, obs: dict) -> np.ndarray:
        return np.concatenate([obs["theta"], obs["theta_dot"], obs["tip_v"], obs["tip_v_rate"], self.target],
                              axis=1).astype(np.float32)

    def outcome(self, obs: dict):
        """(reward, terminated, truncated) (B,) of the period just stepped (act's action), and the distance (B,) m."""
        task = self.task
        gap = obs["tip_position"] - self.goal
        distance = np.sqrt((gap * gap).sum(axis=1))
        reward = step_reward(task, distance, obs["tip_v"], obs["tip_v_rate"], self.applied)
        ok = at_goal(task, distance, obs["theta_dot"], obs["tip_v"])
        self.at_goal_for += 1
        self.at_goal_for *= ok
        terminated = self.at_goal_for >= self._settle_steps
        if self.faulted.any():
            terminated |= self.faulted
            left = np.maximum(self._episode_steps - self.steps, 0) * task.control_period
            reward = np.where(self.faulted, -(left + task.control_period) * self.worst, reward)
        truncated = ~terminated & (self.steps >= self._episode_steps)
        return reward, terminated, truncated, distance
