"""Helpers shared by the test modules (no rclpy here: rosutil.py has the ROS ones). A test module imports
from here or rosutil, never from another test module."""
import collections
import math

import numpy as np

from conftest import ROOT

THICK = ROOT / "config" / "thick_arm.yaml"
#: the README recipe's damping, and the lockstep tests' sim parameters
DAMPED = {"link1.damping_ratio": 0.01, "link2.damping_ratio": 0.01}
LOCK = {"lockstep": True, "command_timeout": 0.0, **DAMPED}


def random_state(m, rng, scale=1e-2, bending_only=False):
    """Random joint angles and rates, random elastic coordinates of size `scale` (m).

    bending_only: axial coordinates and rates zero and q_ψ = q_v (the exact Timoshenko modes),
    so that the stiff axial and shear modes start quiet and an adaptive reference stays cheap.
    """
    Q = np.zeros(m.n_dof)
    N = m.layout.n_joints
    Q[:N] = rng.uniform(-np.pi, np.pi, N)
    Qd = rng.normal(0, 0.3, m.n_dof)
    if not bending_only:
        Q[m.layout.elastic] = rng.normal(0, scale, m.n_dof - N)
        return Q, Qd
    Qd[N:] = 0.0
    for i, lk in enumerate(m.links):
        o = m.layout.link_offsets[i]
        qv = rng.normal(0, scale, lk.n_v)
        Q[o + lk.sl_v.start:o + lk.sl_v.stop] = qv
        if lk.timoshenko:
            Q[o + lk.sl_psi.start:o + lk.sl_psi.stop] = qv
    return Q, Qd


def read_independently(bag_dir):
    """{topic: [(log time ns, message)]} with mcap-ros2-support."""
    out = collections.defaultdict(list)
    (mcap,) = bag_dir.glob("*.mcap")
    from mcap_ros2.reader import read_ros2_messages  # a required test dependency: fails loudly if missing

    for m in read_ros2_messages(str(mcap)):
        out[m.channel.topic].append((m.log_time_ns, m.ros_msg))
    return out


def ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def by_stamp(states) -> dict:
    """{stamp ns: first sample with it} (a paused or waiting sim republishes its state)."""
    out = {}
    for m in states:
        out.setdefault(ns(m), m)
    return out


def torque(k: int) -> list[float]:
    """An open-loop torque sequence, N m, answer to the state of step k."""
    return [0.05 * math.sin(k / 20.0), 0.01 * math.cos(k / 30.0)]


def offline_states(steps: int, delay: int = 0, params=None) -> list:
    """(θ, θ̇) after each step of the core fed the same sequence, each answer applied `delay` steps late."""
    from dataclasses import replace

    from flexarm_ros.core.chain import ChainModel
    from flexarm_ros.core.arm import load_yaml
    from flexarm_ros.core.simulator import SimSettings, Simulator

    chain = load_yaml(str(THICK))
    chain = replace(chain, links=tuple(replace(lk, damping_ratio=0.01) for lk in chain.links))
    sim = Simulator(ChainModel(chain), SimSettings(initial_positions=(math.pi / 2, 0.0), command_timeout=0.0))
    out = []
    for k in range(steps):
        if k - delay >= 0:
            sim.command_torque(np.array(torque(k - delay)))
        assert sim.update()
        out.append((sim.state.Q[:2].copy(), sim.state.Qd[:2].copy()))
    return out
