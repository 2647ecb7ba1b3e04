"""Gymnasium environments of the flexible arm (gymnasium 1.x); importing this module registers them.

    import gymnasium as gym
    env = gym.make("flexarm_ros.gym:FlexArmReach-v0")            # the reach task, shaped reward
    env = gym.make("flexarm_ros.gym:FlexArmReachReference-v0")   # shamilmamedov/flexible_arm's task
    envs = gym.make_vec("flexarm_ros.gym:FlexArmReach-v0", num_envs=64, vectorization_mode="vector_entry_point")

Keywords of make: config (a parameter YAML), render_mode ("rgb_array", "human"), and any field of
gym.task.ReachTask (control_period, episode_time, target_low, …). docs/gym.md has the spaces, the
reward terms and weights, and the benchmark.
"""
try:
    from gymnasium.envs.registration import register, registry
except ImportError as exc:  # the runtime set (./run_sim.sh) has no gymnasium
    raise ImportError("flexarm_ros.gym needs gymnasium, of the extras: pip install -r requirements-extras.txt -c "
                      "constraints.txt (`. scripts/setup.sh` installs them)") from exc

from .env import FlexArmReachEnv
from .task import ReachTask

ENVIRONMENTS = {"FlexArmReach-v0": "shaped", "FlexArmReachReference-v0": "reference"}

for _id, _task in ENVIRONMENTS.items():
    if _id not in registry:
        register(id=_id, entry_point="flexarm_ros.gym.env:FlexArmReachEnv",
                 vector_entry_point="flexarm_ros.gym.vector:FlexArmReachVectorEnv", kwargs={"task": _task},
                 disable_env_checker=False)

__all__ = ["FlexArmReachEnv", "ReachTask", "ENVIRONMENTS"]
