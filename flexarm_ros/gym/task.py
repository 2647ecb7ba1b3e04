"""The reach task: what an episode asks of the arm, its reward and its ends, for B arms at once.

Frame and signs as the simulator's (docs/model.md): joint angles θ_i counter-clockwise, θ_2 relative to
link 1's tip frame; v_i(L) the transverse tip deflection of link i in its own frame; the end effector
p = the last link's tip in the world frame, m.

    world y
      ^        link 2 (bent: v_2)
      |      .----~~----o p (end effector)
      |     / θ_2
      |    o joint 2
      |   /  link 1 (bent: v_1)
      |  / θ_1
      o----------------> world x
    joint 1

An episode starts at rest at the configuration's initial_positions and asks for a target θ* drawn
uniformly from [target_low, target_high] (per joint, rad) by the env's own generator; the goal point
p* is where the *undeformed* arm's tip is at θ* (rigid forward kinematics). Two reward variants:

``shaped`` (FlexArmReach-v0): per step of length Δt (the control period)

    r = −Δt · ( w_distance·‖p − p*‖  +  w_vibration·Σ_i (v_i² + (τ_v·v̇_i)²)  +  w_effort·mean(a²) )

    ‖p − p*‖ m; v_i m, v̇_i m/s, τ_v = 0.05 s (a rate of v/τ_v counts as much as a deflection v);
    a ∈ [−1, 1]^N the action; the weights' values and units: ReachTask

terminated when the arm has been *reached and settled* for settle_time: ‖p − p*‖ < reach_tolerance,
every |θ̇_i| < settle_rate and every |v_i| < settle_deflection.

``reference`` (FlexArmReachReference-v0): the task of shamilmamedov/flexible_arm — r = −‖p − p*‖·Δt,
Δt = 10 ms, 3 s episodes, terminated after 30 ms within 1 cm (no settling asked).

Both: an episode is truncated at episode_time; a fault (the state diverges: a tip past
divergence_limit·L, or non-finite) terminates it with the reward −(time left)·(the largest per-second
cost the reward can charge), so that ending an episode by a fault never pays.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.kernel import _JIT, njit

TAU_V = 0.05  #: s, the rate weight of the vibration term (v̇·τ_v is a deflection)


@dataclass(frozen=True)
class ReachTask:
    """The task's constants (SI units); the defaults are FlexArmReach-v0's."""

    reward: str = "shaped"           #: shaped | reference
    control_period: float = 0.01     #: s, one env step (the simulator's dt steps inside it)
    episode_time: float = 3.0        #: s, truncated after this
    target_low: tuple = (-1.0, -1.5)   #: rad per joint, the targets' range (one value: every joint)
    target_high: tuple = (1.0, 1.5)    #: rad per joint
    w_distance: float = 1.0          #: reward per s and per m of end-effector distance
    w_vibration: float = 100.0       #: per s and per m² of Σ v_i² + (τ_v v̇_i)² (1 cm ≙ 1 cm of distance)
    w_effort: float = 0.01           #: per s and per unit of mean(a²)
    reach_tolerance: float = 0.01    #: m, "reached": end effector within this of p*
    settle_rate: float = 0.05        #: rad/s, "settled": every |θ̇_i| below this (shaped only)
    settle_deflection: float = 1e-3  #: m, "settled": every |v_i| below this (shaped only)
    settle_time: float = 0.03        #: s, reached (and settled) this long ends the episode

    def __post_init__(self):
        if self.reward not in ("shaped", "reference"):
            raise ValueError(f"reward: must be 'shaped' or 'reference', got {self.reward!r}")
        for name in ("control_period", "episode_time", "reach_tolerance"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name}: must be > 0, got {v!r}")
        if self.episode_time < self.control_period:
            raise ValueError(f"episode_time: must be at least one control_period ({self.control_period:g} s), "
                             f"got {self.episode_time!r}")

    @property
    def episode_steps(self) -> int:
        return int(round(self.episode_time / self.control_period))

    @property
    def settle_steps(self) -> int:
        return max(1, int(round(self.settle_time / self.control_period)))

    def target_range(self, n_joints: int) -> tuple[np.ndarray, np.ndarray]:
        lo = np.broadcast_to(np.asarray(self.target_low, dtype=float), (n_joints,)) \
            if np.size(self.target_low) in (1, n_joints) else None
        hi = np.broadcast_to(np.asarray(self.target_high, dtype=float), (n_joints,)) \
            if np.size(self.target_high) in (1, n_joints) else None
        if lo is None or hi is None:
            raise ValueError(f"target_low, target_high: need 1 or {n_joints} values, got {self.target_low!r}, "
                             f"{self.target_high!r}")
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo <= hi)):
            raise ValueError(f"target_low, target_high: need finite values with low <= high, got {lo}, {hi}")
        return np.array(lo), np.array(hi)

    def worst_rate(self, reach: float, n_joints: int, deflection_limit: float) -> float:
        """The largest per-second cost the reward can charge (for the fault's reward): distance 2·reach m,
        every tip at its deflection limit (m) with the rate term alike, full effort."""
        if self.reward == "reference":
            return 2.0 * reach
        return (self.w_distance * 2.0 * reach + self.w_vibration * n_joints * 2.0 * deflection_limit ** 2
                + self.w_effort)


def goal_point(lengths: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """(..., 2) m: the undeformed arm's tip at joint angles theta (..., N) rad (θ_i relative, summed)."""
    phi = np.cumsum(theta, axis=-1)
    return np.stack([np.sum(lengths * np.cos(phi), axis=-1), np.sum(lengths * np.sin(phi), axis=-1)], axis=-1)


# The per-step arithmetic of B arms in one compiled call each (numba, as the physics kernel; plain Python
# where the kernel is off): some thirty numpy calls on (B, N) arrays were a fifth of a single env's step.
@njit(**_JIT)
def _distances(tip_position, goal, out):
    """out (B,) m = ‖tip_position − goal‖ per arm ((B, 2) each)."""
    for b in range(tip_position.shape[0]):
        dx, dy = tip_position[b, 0] - goal[b, 0], tip_position[b, 1] - goal[b, 1]
        out[b] = math.sqrt(dx * dx + dy * dy)


@njit(**_JIT)
def _reward_and_reached(reference, dt, w_distance, w_vibration, w_effort, reach_tolerance, settle_rate,
                        settle_deflection, distance, tip_v, tip_v_rate, theta_dot, action, reward, reached):
    """reward (B,) and reached (B,) bool of each arm: the module docstring's formulas."""
    N, M = tip_v.shape[1], action.shape[1]
    for b in range(tip_v.shape[0]):
        d = distance[b]
        if reference:
            reward[b] = -d * dt
        else:
            vib = 0.0
            for i in range(N):
                r = TAU_V * tip_v_rate[b, i]
                vib += tip_v[b, i] * tip_v[b, i] + r * r
            effort = 0.0
            for i in range(M):
                effort += action[b, i] * action[b, i]
            reward[b] = -dt * (w_distance * d + w_vibration * vib + w_effort * (effort / M))
        ok = d < reach_tolerance
        if ok and not reference:
            for i in range(N):
                if not (abs(theta_dot[b, i]) < settle_rate and abs(tip_v[b, i]) < settle_deflection):
                    ok = False
        reached[b] = ok


def task_constants(task: ReachTask) -> tuple:
    """The task's numbers in the order _reward_and_reached takes them (its first eight arguments)."""
    return (task.reward == "reference", task.control_period, task.w_distance, task.w_vibration, task.w_effort,
            task.reach_tolerance, task.settle_rate, task.settle_deflection)


def _evaluate(task: ReachTask, distance, tip_v, tip_v_rate, theta_dot, action) -> tuple[np.ndarray, np.ndarray]:
    B = len(distance)
    reward, reached = np.empty(B), np.empty(B, dtype=np.bool_)
    f = np.ascontiguousarray
    _reward_and_reached(*task_constants(task), f(distance, dtype=float), f(tip_v, dtype=float),
                        f(tip_v_rate, dtype=float), f(theta_dot, dtype=float), f(action, dtype=float), reward, reached)
    return reward, reached


def distances(tip_position, goal) -> np.ndarray:
    """(B,) m: the end effector's distance to the goal, tip_position and goal (B, 2) m."""
    out = np.empty(len(tip_position))
    _distances(np.ascontiguousarray(tip_position, dtype=float), np.ascontiguousarray(goal, dtype=float), out)
    return out


def step_reward(task: ReachTask, distance, tip_v, tip_v_rate, action) -> np.ndarray:
    """(B,) the reward of one step: distance (B,) m, tip_v and tip_v_rate (B, N) m and m/s, action (B, N)."""
    tip_v = np.asarray(tip_v, dtype=float)
    return _evaluate(task, distance, tip_v, tip_v_rate, np.zeros_like(tip_v), action)[0]


def at_goal(task: ReachTask, distance, theta_dot, tip_v) -> np.ndarray:
    """(B,) bool: reached (and for the shaped task settled) at this step."""
    tip_v = np.asarray(tip_v, dtype=float)
    return _evaluate(task, distance, tip_v, np.zeros_like(tip_v), theta_dot, np.zeros((len(tip_v), 1)))[1]


def reward_and_reached(task: ReachTask, distance, tip_v, tip_v_rate, theta_dot, action):
    """(reward (B,), reached (B,) bool) of one step in one call: step_reward and at_goal together."""
    return _evaluate(task, distance, tip_v, tip_v_rate, theta_dot, action)
