"""FlexArmReach as a vector environment: N arms stepped in one compiled call per control period.

    envs = gymnasium.make_vec("flexarm_ros.gym:FlexArmReach-v0", num_envs=64, vectorization_mode="vector_entry_point")

The same arms, task and spaces as the single env (gym/arms.py is both), so arm i of a vector env reset
with seed s is the single env reset with seed s + i, step for step (tested to 1e-12; they are equal bit
for bit). Autoreset as Gymnasium's default (next step): the step after an arm's episode ends resets that
arm and returns its first observation, with reward 0 and neither flag set. An arm whose configuration
has drive or sensor models steps through core.simulator.Simulator one by one (no compiled batch).
"""
from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .arms import ReachArms
from .env import arm_config, make_task


class FlexArmReachVectorEnv(VectorEnv):
    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"]}

    def __init__(self, num_envs: int = 1, config: str | None = None, task="shaped", render_mode: str | None = None,
                 set: dict | None = None, **task_fields):  # noqa: A002 - as the single env
        if int(num_envs) < 1:
            raise ValueError(f"num_envs: need at least 1, got {num_envs!r}")
        if render_mode is not None and render_mode != "rgb_array":
            raise ValueError(f"render_mode: the vector env renders rgb_array (arm 0) or nothing, got {render_mode!r}")
        self.num_envs = int(num_envs)
        self.task = make_task(task, task_fields)
        self.arms = ReachArms(arm_config(config, set), self.task, self.num_envs)
        N = self.arms.N
        self.single_action_space = spaces.Box(-1.0, 1.0, (N,), np.float32)
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (5 * N,), np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.render_mode = render_mode
        self._renderer = None
        self._needs_reset = np.zeros(self.num_envs, dtype=bool)
        self._started = False

    def reset(self, *, seed=None, options=None):
        """Every arm starts a new episode; seed s seeds arm i with s + i (a list: one seed per arm)."""
        super().reset(seed=seed)
        seeds = seed if isinstance(seed, (list, tuple)) else [None if seed is None else seed + i
                                                              for i in range(self.num_envs)]
        if len(seeds) != self.num_envs:
            raise ValueError(f"seed: need {self.num_envs} seeds (one per arm), got {len(seeds)}")
        for i, s in enumerate(seeds):
            if s is not None or not self._started:
                self.arms.seed(i, s)
            self.arms.reset(i)
        self._needs_reset[:] = False
        self._started = True
        obs = self.arms.observe()
        return self.arms.observation(obs), self._info(np.linalg.norm(obs["tip_position"] - self.arms.goal, axis=1))

    def step(self, actions):
        if not self._started:
            raise RuntimeError("step: call reset() first")
        a = np.asarray(actions, dtype=float)
        if a.shape != (self.num_envs, self.arms.N):
            raise ValueError(f"actions: need shape ({self.num_envs}, {self.arms.N}), got {a.shape}")
        resetting = self._needs_reset.copy()
        for i in np.flatnonzero(resetting):
            self.arms.reset(i)
        self.arms.act(a, active=~resetting)
        obs, reward, terminated, truncated, distance = self.arms.period_end()
        reward[resetting] = 0.0
        terminated[resetting] = False
        truncated[resetting] = False
        self._needs_reset = terminated | truncated
        return obs, reward, terminated, truncated, self._info(distance)

    def _info(self, distance) -> dict:
        arms = self.arms
        info = {"distance": distance, "time": arms.steps * self.task.control_period,
                "target": arms.target.copy(), "goal": arms.goal.copy()}
        if arms.faulted.any():
            info["fault"] = np.array(arms.fault_text, dtype=object)
            info["_fault"] = arms.faulted.copy()
        return info

    def render(self):
        if self.render_mode is None:
            return None
        from .render import ArmRenderer

        if self._renderer is None:
            self._renderer = ArmRenderer(self.arms.model, human=False)
        return self._renderer.draw(self.arms.state(0)[0], self.arms.goal[0], float(self.arms.steps[0] * self.task.control_period))

    def close_extras(self, **kwargs):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

