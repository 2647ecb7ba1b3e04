"""FlexArmReach: the reach task (gym/task.py) on one flexible arm, as a Gymnasium environment.

    import gymnasium as gym
    env = gym.make("flexarm_ros.gym:FlexArmReach-v0")                 # the De Luca–Siciliano arm
    env = gym.make("flexarm_ros.gym:FlexArmReach-v0", config="config/quanser_2dof_serial_flexible_link.yaml")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Spaces (N joints): action Box(−1, 1, (N,), float32), scaled to effort_limit (N m; volts on an arm with a
motor at every joint); observation Box(−inf, inf, (5N,), float32) = [θ, θ̇, v(L), v̇(L), θ*] (gym/arms.py).
One step is one control period (task.control_period, default 10 ms) of the simulator's dt steps.

Default arm: config/deluca_siciliano_two_link.yaml — two 0.5 m links, a standard test arm of the
flexible-manipulator literature, first modes at 0.4–2.7 Hz (well resolved by a 10 ms period), ideal
drives (so one compiled call steps a period), and small enough that a policy learns to reach in
minutes; the paper's thin arm (8 m links, a 15 s manoeuvre) is too slow for that. Two values differ
from the file, set here (DEFAULT_SET) and only when no `config` is given:
- damping_ratio 0.02 on both links: the paper's arm is undamped, and with no damping a random policy
  rings its links past the divergence limit (19 of 64 arms within 3 s at ±1/±0.5 N m); 2 % is an
  aluminium strip's order;
- effort_limit [1.0, 0.5] N m: the file's 10 / 5 N m bends a tip past 0.5 L within 0.18 s at full
  torque — a fault that is the physics, not the step (0.182, 0.181, 0.178 s at dt = 1, 0.2, 0.05 ms);
  at ±1/±0.5 N m no random policy faults (64 arms × 3 s) and a 1 rad reach still takes under a second.
"""
from __future__ import annotations

from dataclasses import replace

import gymnasium
import numpy as np
from gymnasium import spaces

from .arms import ReachArms, load_config
from .task import ReachTask

DEFAULT_CONFIG = "deluca_siciliano_two_link.yaml"
DEFAULT_SET = {"link1.damping_ratio": 0.02, "link2.damping_ratio": 0.02, "effort_limit": [1.0, 0.5]}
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
    """The environments' ArmConfig: `config` (default: the shipped De Luca–Siciliano arm with DEFAULT_SET)
    with `values` set on it."""
    from ..runs.offline import shipped_config

    if config is None:
        return load_config(shipped_config(DEFAULT_CONFIG), {**DEFAULT_SET, **(values or {})})
    return load_config(config, values)


class FlexArmReachEnv(gymnasium.Env):
    """One arm reaching for a seeded target. config: a parameter YAML (default: the De Luca–Siciliano arm);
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
        return self.arms.observation(self._obs)[0], self._info(np.linalg.norm(
            self._obs["tip_position"][0] - self.arms.goal[0]))

    def step(self, action):
        if self._obs is None:
            raise RuntimeError("step: call reset() first")
        a = np.asarray(action, dtype=float)
        if a.shape != (self.arms.N,):
            raise ValueError(f"action: need shape ({self.arms.N},), got {a.shape}")
        self.arms.act(a[None, :])
        self._obs = self.arms.observe()
        reward, terminated, truncated, distance = self.arms.outcome(self._obs, a[None, :])
        if self.render_mode == "human":
            self.render()
        return (self.arms.observation(self._obs)[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]),
                self._info(float(distance[0])))

    def _info(self, distance: float) -> dict:
        arms = self.arms
        info = {"distance": float(distance), "target": arms.target[0].copy(), "goal": arms.goal[0].copy(),
                "time": float(arms.steps[0] * self.task.control_period)}
        if arms.faulted[0]:
            info["fault"] = arms.fault_text[0]
        return info

    def state_vector(self) -> np.ndarray:
        """The arm's full state [Q, Q̇] (2 n_dof,) (θ, modal coordinates q), for tests and analysis."""
        arms = self.arms
        if arms.sims is not None:
            st = arms.sims[0].state
            return np.concatenate([st.Q, st.Qd])
        return np.concatenate([arms.batch.Q[0], arms.batch.Qd[0]])

    def render(self):
        if self.render_mode is None:
            return None
        from .render import ArmRenderer

        if self._renderer is None:
            self._renderer = ArmRenderer(self.arms.model, human=self.render_mode == "human")
        Q = self.state_vector()[: self.arms.model.n_dof]
        return self._renderer.draw(Q, self.arms.goal[0], float(self.arms.steps[0] * self.task.control_period))

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
