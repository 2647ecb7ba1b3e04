"""B arms doing the reach task: the one implementation behind the single and the vector environment.

Observation per arm (float32, N joints): [θ (N) rad, θ̇ (N) rad/s, v(L) (N) m, v̇(L) (N) m/s, θ* (N) rad]
— joint angles and rates, each link's transverse tip deflection and its rate, the target. Action per
arm: a ∈ [−1, 1]^N, scaled to the joints' effort_limit (N m: torque commands, through a current-mode
drive where a joint has a motor), or, on an arm whose every joint has a DC motor and no effort_limit is
set, to its voltage_limit (V: a voltage-driven rig).

Two ways to step, one physics (test_gym.py checks them against each other and against Simulator):
- torque commands through drives without a lag (torque sources or current-mode motors, friction),
  observed readings exact or encoder counts only:
  core.batch.ArmBatch, every arm's control period in one compiled call (the counts applied to θ as
  core.sensors does: round(θ/q)·q, q = 2π/counts_per_revolution);
- any other drive or sensor model (voltage commands, a lag, noise, latency, a filter): one
  core.simulator.Simulator per arm (the Python per step they need), its sensors sampled every step
  and read at the end of the period.

Randomness: each arm draws its targets from its own generator (gymnasium's seeding.np_random), so an
arm of a vector env seeded s + i is the single env seeded s + i, bit for bit.
"""
from __future__ import annotations

import math

import numpy as np

from ..core import kernel
from ..core.arm import Arm
from ..core.batch import STATUS_TEXT, ArmBatch
from ..core.config import ConfigError
from ..core.sensors import SENSORS, encoder_step, quantise, quantum
from .task import (ReachTask, _distances, _reward_and_reached, distances, goal_point, reward_and_reached,
                   task_constants)


@kernel.njit(**kernel._JIT)
def _period_end(Q, Qd, out, i_v, i_p, rows, q_step, target, goal, x, distance):
    """The compiled arms' readings after a period, in one call: x (B, 5N) = [θ (counts applied where
    q_step > 0: round(θ/q)·q, as core.sensors.quantise), θ̇, v(L) (out[:, i_v:]), v̇(L) = rows·Q̇, θ*], and
    distance (B,) m from the tip (out[:, i_p:i_p+2]) to goal."""
    B, N = x.shape[0], rows.shape[0]
    for b in range(B):
        for i in range(N):
            th = Q[b, i]
            if q_step[i] > 0.0:
                th = np.rint(th / q_step[i]) * q_step[i]
            x[b, i] = th
            x[b, N + i] = Qd[b, i]
            x[b, 2 * N + i] = out[b, i_v + i]
            r = 0.0
            for j in range(rows.shape[1]):
                r += rows[i, j] * Qd[b, j]
            x[b, 3 * N + i] = r
            x[b, 4 * N + i] = target[b, i]
    _distances(out[:, i_p:i_p + 2], goal, distance)


@kernel.njit(**kernel._JIT)
def _episode_ends(at_goal_for, ok, settle_steps, faulted, steps, episode_steps, period, worst, reward,
                  terminated, truncated):
    """Per arm: the count of periods at the goal (reset where not ok), terminated (settled that long, or a
    fault: then reward = −(time left + the period)·worst, so that a fault never pays), truncated (the time
    limit reached, not terminated)."""
    for b in range(reward.shape[0]):
        at_goal_for[b] = at_goal_for[b] + 1 if ok[b] else 0
        done = at_goal_for[b] >= settle_steps
        if faulted[b]:
            done = True
            reward[b] = -(max(episode_steps - steps[b], 0) * period + period) * worst
        terminated[b] = done
        truncated[b] = not done and steps[b] >= episode_steps


@kernel.njit(**kernel._JIT)
def _scaled_action(a, scale, applied, u):
    """applied = a clipped to [−1, 1], u = applied·scale (B, N); the flat index of the first non-finite
    entry of a, or −1."""
    for b in range(a.shape[0]):
        for i in range(a.shape[1]):
            v = a[b, i]
            if not math.isfinite(v):
                return b * a.shape[1] + i
            applied[b, i] = min(max(v, -1.0), 1.0)
            u[b, i] = applied[b, i] * scale[i]
    return -1


#: the sensors whose readings the observation holds (a model of another, e.g. a gauge's scale_factor on
#: root_wrench, changes nothing the env returns)
OBSERVED = ("joint_position", "joint_velocity", "tip_deflection")


def _encoder_only(sensors: dict, n_joints: int) -> np.ndarray | None:
    """The joints' counts per revolution (N,) when the only sensor model the observation reads is
    joint_position's encoder counts (no noise, latency, filter or scale: a pure function of θ at the period's
    end), else None."""
    sensors = {k: v for k, v in sensors.items() if k in OBSERVED}
    if not sensors:
        return np.zeros(n_joints)
    p = sensors.get("joint_position")
    if set(sensors) != {"joint_position"} or p.type != "none" or p.latency_steps or any(p.lowpass_hz) \
            or p.derivative_of_position or any(s != 1.0 for s in p.scale_factor):
        return None
    return np.asarray(p.counts_per_revolution, dtype=float)


def _seeded(seed):
    from gymnasium.utils import seeding

    return seeding.np_random(seed)[0]


class ReachArms:
    """B arms of one configuration, each in its own episode of `task`; compiled None: the compiled loop
    where the models allow it, False: Simulator whatever they are (for comparisons)."""

    def __init__(self, arm: Arm, task: ReachTask, B: int, compiled: bool | None = None):
        self.arm, self.task, self.B = arm, task, int(B)
        s = arm.settings
        self.dt = s.dt
        self.initial_positions = np.asarray(s.initial_positions, dtype=float)
        self.model = arm.model
        N = self.N = self.model.layout.n_joints
        self.lengths = self.model.link_lengths.copy()
        self.substeps = int(round(task.control_period / s.dt))
        if self.substeps < 1 or abs(self.substeps * s.dt - task.control_period) > 1e-9 * task.control_period:
            raise ConfigError(f"control_period: {task.control_period:g} s must be a whole multiple of dt = "
                              f"{s.dt:g} s")
        self.target_low, self.target_high = task.target_range(N)
        drives = s.actuators if s.actuators.active else None
        # a motor at every joint and no torque clamp: a voltage-driven rig (an effort_limit is a current-mode
        # amplifier's current limit times its torque per amp: torque commands)
        self.voltage = drives is not None and bool(drives.motors().all()) and not any(s.effort_limit)
        if self.voltage:
            self.scale = np.asarray(drives.voltage_limit, dtype=float)
            if not np.all(self.scale > 0):
                raise ConfigError("actuator.voltage_limit: the action is scaled to it; set one > 0 per joint")
        else:
            self.scale = np.asarray(s.effort_limit, dtype=float)
            if not np.all(self.scale > 0):
                raise ConfigError(f"effort_limit: the action is scaled to it; set one > 0 per joint, got "
                                  f"{list(self.scale)}")
        self.counts = _encoder_only(s.sensors, N)
        if self.voltage or (drives is not None and not drives.lag_free) or self.counts is None or compiled is False:
            # torques every period (no watchdog), every sensor sampled each step (read at the period's end),
            # the task's own pulses only (none of the file's disturbance)
            self.sims = [arm.simulator(command_timeout=0.0, disturbance=(), sensor_every={n: 1 for n in SENSORS})
                         for _ in range(self.B)]
            self.batch = None
        else:
            self.sims = None
            self.batch = ArmBatch(arm, self.B)
            #: the encoders' quantum (core.sensors.quantum), None without encoder counts
            self._q_step = encoder_step(self.counts)  #: rad per count (N,), 0: exact θ (for _period_end)
            self._count = quantum(self._q_step) if self.counts.any() else None
            layout = self.batch.layout
            self._i_v, self._i_p = layout["tip_v"].start, layout["tip_position"].start
            self._rows = np.ascontiguousarray(self.model.tip_deflection_rows, dtype=float)
            self._x = np.zeros((self.B, 5 * N))
            self._distance, self._reward = np.zeros(self.B), np.zeros(self.B)
            self._reached = np.zeros(self.B, dtype=np.bool_)
            self._task_constants = task_constants(task)
        self.rngs = [_seeded(None) for _ in range(self.B)]
        #: the last period's action, clipped to [−1, 1] (the reward's); _u its efforts, N m or V
        self.applied, self._u = np.zeros((self.B, N)), np.zeros((self.B, N))
        self.target = np.zeros((self.B, N))
        self.goal = np.zeros((self.B, 2))
        self.steps = np.zeros(self.B, dtype=np.int64)
        self.at_goal_for = np.zeros(self.B, dtype=np.int64)
        self.faulted = np.zeros(self.B, dtype=bool)
        self.fault_text = [""] * self.B
        self._episode_steps, self._settle_steps = task.episode_steps, task.settle_steps
        self.worst = task.worst_rate(float(self.lengths.sum()), N, s.divergence_limit * float(self.lengths.max()))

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
            self.batch.reset(index, self.initial_positions)

    def state(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """(Q, Q̇) (n_dof,) of arm `index`: θ and the modal coordinates q, exact."""
        if self.sims is not None:
            st = self.sims[index].state
            return st.Q, st.Qd
        return self.batch.Q[index], self.batch.Qd[index]

    # ------------------------------------------------------------------ one control period
    def act(self, action: np.ndarray, active: np.ndarray | None = None) -> None:
        """Apply action (B, N) in [−1, 1] for one control period to the arms `active` (B,) (default all)."""
        a = np.ascontiguousarray(action, dtype=float).reshape(self.B, self.N)
        u = self._u
        bad = _scaled_action(a, self.scale, self.applied, u)
        if bad >= 0:
            raise ValueError(f"action[{bad % self.N}]: must be finite, got {float(a.flat[bad])!r}")
        if self.sims is None:
            mask = None if active is None else np.asarray(active, dtype=bool)
            self.batch.advance(u, self.substeps, mask)
            status = self.batch.status
            faulted = () if status.max() < kernel.NONFINITE else np.flatnonzero(
                (status >= kernel.NONFINITE) & (True if mask is None else mask))
            for b in faulted:
                self.faulted[b] = True
                self.fault_text[b] = f"{STATUS_TEXT[status[b]]} at t = {self.batch.t[b] + self.dt:.6g} s"
        else:
            for b in np.arange(self.B) if active is None else np.flatnonzero(active):
                sim = self.sims[b]
                (sim.command_voltage if self.voltage else sim.command_torque)(u[b].copy())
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
        distance = distances(obs["tip_position"], self.goal)
        reward, ok = reward_and_reached(self.task, distance, obs["tip_v"], obs["tip_v_rate"], obs["theta_dot"],
                                        self.applied)
        return self._ends(reward, ok) + (distance,)

    def period_end(self):
        """(observation (B, 5N) float32, reward, terminated, truncated, distance (B,) m) of the period just
        stepped: observe, observation and outcome in one, the compiled arms' in two compiled calls (the
        Python between the physics' calls is the single env's overhead)."""
        if self.sims is not None:
            obs = self.observe()
            return (self.observation(obs),) + self.outcome(obs)
        b, x, distance, N = self.batch, self._x, self._distance, self.N
        _period_end(b.Q, b.Qd, b.out, self._i_v, self._i_p, self._rows, self._q_step, self.target, self.goal,
                    x, distance)
        _reward_and_reached(*self._task_constants, distance, x[:, 2 * N:3 * N], x[:, 3 * N:4 * N], x[:, N:2 * N],
                            self.applied, self._reward, self._reached)
        return (x.astype(np.float32),) + self._ends(self._reward.copy(), self._reached) + (distance.copy(),)

    def _ends(self, reward, ok):
        """(reward, terminated, truncated) from this period's reward and reached flags (B,): the settle
        count, the fault's reward, the time limit (reward is changed in place)."""
        terminated, truncated = np.empty(self.B, dtype=np.bool_), np.empty(self.B, dtype=np.bool_)
        _episode_ends(self.at_goal_for, ok, self._settle_steps, self.faulted, self.steps, self._episode_steps,
                      self.task.control_period, self.worst, reward, terminated, truncated)
        return reward, terminated, truncated
