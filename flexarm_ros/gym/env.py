"""FlexArmReach: the reach task (gym/task.py) on one flexible arm, as a Gymnasium environment.

    import gymnasium as gym
    env = gym.make("flexarm_ros.gym:FlexArmReach-v0")                 # the Quanser 2-DOF Serial Flexible Link
    env = gym.make("flexarm_ros.gym:FlexArmReach-v0", config="config/deluca_siciliano_two_link.yaml")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Spaces (N joints): action Box(−1, 1, (N,), float32), scaled to effort_limit (N m; volts to voltage_limit
on an arm with a motor at every joint and no effort_limit); observation Box(−inf, inf, (5N,), float32) =
[θ, θ̇, v(L), v̇(L), θ*] (gym/arms.py).
One step is one control period (task.control_period, default 10 ms) of the simulator's dt steps.

Default arm: config/quanser_2dof_serial_flexible_link.yaml — a real lab arm (two 0.2 m steel links,
a heavy elbow stage, harmonic drives), calibrated against a real rig's run (docs/lab_arms.md), first
modes at 1.7–2.3 Hz (well resolved by a 10 ms period), its current-mode amplifiers (their 28 V speed
ceiling), friction and encoders stepped in the compiled loop; small enough that a policy learns to reach
in minutes. One value is set here
(DEFAULT_SET, only when no `config` is given): effort_limit [8.39, 1.044] N m, the rig's amplifier
limits (0.94 A and 1.2 A at 8.925 and 0.87 N m/A; the preset leaves torques unclamped). Two others
were tried and not taken: the paper's thin arm (8 m links, a 15 s manoeuvre: too slow to learn on),
and the De Luca–Siciliano arm, whose joint 2 has almost no inertia of its own (the elbow motor's stator
has none: 6e-6 kg m² with the links free), so that a 10 ms sampled PD rings it unstable.
"""
from __future__ import annotations

from dataclasses import replace

import gymnasium
import numpy as np
from gymnasium import spaces

from ..control.quanser_lqr import CURRENT_LIMIT, TORQUE_PER_AMP
from .arms import ReachArms
from .task import ReachTask

DEFAULT_CONFIG = "quanser_2dof_serial_flexible_link.yaml"
#: the rig's amplifier limits as joint torques (control.quanser_lqr: current limit × torque per amp)
DEFAULT_SET = {"effort_limit": [round(i * k, 6) for i, k in zip(CURRENT_LIMIT, TORQUE_PER_AMP)]}
TASKS = {"shaped": ReachTask(), "reference": ReachTask(reward="reference")}


def make_task(task, overrides: dict) -> ReachTask:
    """A ReachTask from a variant name or a ReachTask, with field overrides (ValueError naming them)."""
    base = TASKS.get(task) if isinstance(task, str) else task
    if not isinstance(base, ReachTask):
        raise ValueError(f"task: must be one of {', '.join(TASKS)} or a ReachTask, got {task!r}")
    unknown = set(overrides) - set(ReachTask.__dataclass_fields__)
    if unknown:
        raise ValueError(f"{sorted(unknown)[0]}: not a task field (fields: {', '.join(ReachTask.__dataclass_fields__)})")
    return replace(base, **overrides)


def arm_config(config: str | None, values: dict | None):
    """The environments' Arm (core.arm): `config` (default: the shipped calibrated Quanser arm with
    DEFAULT_SET) with `values` ({sim parameter name: value}) set on it; ConfigError naming the field."""
    from ..core.arm import build_arm, shipped_config

    if config is None:
        return build_arm(shipped_config(DEFAULT_CONFIG), {**DEFAULT_SET, **(values or {})})
    return build_arm(config, values)


class FlexArmReachEnv(gymnasium.Env):
    """One arm reaching for a seeded target. config: a parameter YAML (default: the calibrated Quanser arm);
    set: {parameter name: value} on top of it (e.g. {"payload_mass": 0.2, "link1.damping_ratio": 0.01});
    task: "shaped" or "reference" or a ReachTask; any ReachTask field as a keyword overrides it."""

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 30}

    def __init__(self, config: str | None = None, task="shaped", render_mode: str | None = None,
                 set: dict | None = None, **task_fields):  # noqa: A002 - the CLI's --set, by its name
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: must be one of {', '.join(self.metadata['render_modes'])} or None, "
                             f"got {render_mode!r}")
        self.task = make_task(task, task_fields)
        self.arms = ReachArms(arm_config(config, set), self.task, 1)
        N = self.arms.N
        self.action_space = spaces.Box(-1.0, 1.0, (N,), np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (5 * N,), np.float32)
        self.render_mode = render_mode
        self._renderer = None
        self._obs = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.arms.rngs[0] = self.np_random  # all randomness from the env's own generator
        self.arms.reset(0)
        self._obs = self.arms.observe()
        if self.render_mode == "human":
            self.render()
        info = self._info(float(np.linalg.norm(self._obs["tip_position"][0] - self.arms.goal[0])))
        info.update(target=self.arms.target[0].copy(), goal=self.arms.goal[0].copy())
        return self.arms.observation(self._obs)[0], info

    def step(self, action):
        if self._obs is None:
            raise RuntimeError("step: call reset() first")
        a = np.asarray(action, dtype=float)
        if a.shape != (self.arms.N,):
            raise ValueError(f"action: need shape ({self.arms.N},), got {a.shape}")
        self.arms.act(a[None, :])
        obs, reward, terminated, truncated, distance = self.arms.period_end()
        if self.render_mode == "human":
            self.render()
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), self._info(float(distance[0]))

    def _info(self, distance: float) -> dict:
        """distance m (end effector to the goal point) and time s; at reset also target (N,) rad and goal (2,) m;
        after a fault its text."""
        arms = self.arms
        info = {"distance": distance, "time": float(arms.steps[0]) * self.task.control_period}
        if arms.faulted[0]:
            info["fault"] = arms.fault_text[0]
        return info

    def state_vector(self) -> np.ndarray:
        """The arm's full state [Q, Q̇] (2 n_dof,) (θ, modal coordinates q), for tests and analysis."""
        return np.concatenate(self.arms.state(0))

    def render(self):
        if self.render_mode is None:
            return None
        from .render import ArmRenderer

        if self._renderer is None:
            self._renderer = ArmRenderer(self.arms.model, human=self.render_mode == "human")
        return self._renderer.draw(self.arms.state(0)[0], self.arms.goal[0], float(self.arms.steps[0] * self.task.control_period))

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
