"""The README's controller-in-the-loop recipe, exactly as written, N times in real time: how many reach the target.

    python bench/controller_runs.py [--runs 10] [--seconds 12]

Each run starts `sim` (thick_arm.yaml, 1 % modal damping on both links, real time, 1 kHz) and
`pd_controller` (target [0.6, -0.8] rad, kp [5.0, 0.5], kd [0.2, 0.02]) as two processes, as the
README shows, and watches /joint_states and /diagnostics from a third. A run succeeds when both
joints are within 5e-3 rad of the target and at rest (|θ̇| < 1e-2 rad/s) before --seconds of wall
time, with no fault reported. Prints one line per run and the count.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "test"))

from flexarm_ros.ros.dds import ensure_loopback  # noqa: E402

ensure_loopback()
os.environ["ROS_DOMAIN_ID"] = str(os.getpid() % 200 + 1)  # its own: no cross-talk with a sim you run

import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from rosutil import SimProcess, spin_in_thread  # noqa: E402

TARGET = np.array([0.6, -0.8])
SIM_PARAMS = {"link1.damping_ratio": 0.01, "link2.damping_ratio": 0.01}
PD_PARAMS = {"target": [0.6, -0.8], "kp": [5.0, 0.5], "kd": [0.2, 0.02]}


class Watch(Node):
    def __init__(self):
        super().__init__("flexarm_controller_watch")
        self.last = None
        self.fault = ""
        self.create_subscription(JointState, "/joint_states", self._js, 100)
        self.create_subscription(DiagnosticArray, "/diagnostics", self._diag, 10)

    def _js(self, m):
        self.last = (np.array(m.position), np.array(m.velocity))

    def _diag(self, m):
        st = m.status[0]
        level = st.level if isinstance(st.level, int) else ord(st.level)
        if level == 2:
            self.fault = st.message


def one_run(watch: Watch, seconds: float) -> tuple[bool, str]:
    watch.last, watch.fault = None, ""
    sim = SimProcess(params_file=ROOT / "config" / "thick_arm.yaml", params=SIM_PARAMS)
    pd = None
    try:
        t0 = time.monotonic()
        while watch.last is None and time.monotonic() - t0 < 60:
            time.sleep(0.05)
        if watch.last is None:
            return False, f"no joint states from the sim within 60 s:\n{sim.output()[-2000:]}"
        pd = SimProcess(params=PD_PARAMS, module="flexarm_ros.pd_controller")
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            time.sleep(0.05)
            if watch.fault:
                return False, f"fault: {watch.fault}"
            th, thd = watch.last
            if np.abs(th - TARGET).max() < 5e-3 and np.abs(thd).max() < 1e-2:
                return True, f"at the target after {time.monotonic() - t0:.1f} s"
        th, _ = watch.last
        return False, f"not at the target after {seconds:g} s (error {np.abs(th - TARGET).max():.3g} rad)"
    finally:
        if pd is not None:
            pd.stop()
        sim.stop()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--seconds", type=float, default=12.0)
    a = p.parse_args()
    rclpy.init()
    watch = Watch()
    ex = SingleThreadedExecutor()
    ex.add_node(watch)
    spinner = spin_in_thread(ex)
    ok = 0
    try:
        for k in range(a.runs):
            success, why = one_run(watch, a.seconds)
            ok += success
            print(f"run {k + 1}: {'ok' if success else 'FAILED'} ({why})", flush=True)
    finally:
        rclpy.try_shutdown()
        spinner.join(5.0)
        ex.shutdown()
        watch.destroy_node()
    print(f"{ok} of {a.runs} runs reached the target without a fault (thick arm, 1 % damping, real time, 1 kHz; "
          f"pd_controller kp {PD_PARAMS['kp']}, kd {PD_PARAMS['kd']})")


if __name__ == "__main__":
    main()
