"""Every benchmark script runs, on a tiny budget (seconds): the numbers in the docs stay reproducible by
the scripts that printed them. Nothing here is timed or compared: a smoke run checks the script
starts, talks to the sim and prints its table."""
import os
import subprocess
import sys

import pytest

from conftest import ROOT
from rosutil import with_root

pytestmark = pytest.mark.ros  # starts the sim and controllers as processes over DDS

CASES = {
    "bench_kernel": (["bench/bench_kernel.py", "--steps", "20"], "µs"),
    "bench_models": (["bench/bench_models.py", "--steps", "50", "--repeat", "1"], "| models | µs per step |"),
    "bench_core": (["bench/bench_core.py", "--t-end", "0.2", "--cases", "thin", "--no-reference"], "|"),
    "bench_node": (["bench/bench_node.py", "--seconds", "1"], "joint states received"),
    "bench_record": (["bench/bench_record.py", "--seconds", "0.5", "--repeat", "1", "--recorders", "drain"], "| `record`"),
    "controller_runs": (["bench/controller_runs.py", "--runs", "1", "--seconds", "2"], "of 1 runs"),
    "controller_runs_lockstep": (["bench/controller_runs.py", "--lockstep", "--runs", "1", "--sim-seconds", "0.3"],
                                 "distinct over 1 runs"),
    "bench_lockstep": (["bench/bench_lockstep.py", "--seconds", "0.5", "--runs", "1"], "closed-loop steps per wall s"),
    "bench_lockstep_sweep": (["bench/bench_lockstep.py", "--sweep-delay", "--max", "1", "--sim-seconds", "0.3"],
                             "| command_delay_steps |"),
    "soak_node": (["bench/soak_node.py", "--minutes", "0.05"], "samples lost"),
    "controller_design": (["bench/controller_design.py", "--duration", "1.5", "--move-time", "1.0"], "ratios PD / LQR"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_bench_script_runs(name):
    args, needle = CASES[name]
    res = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=900,
                         env={**os.environ, "PYTHONPATH": with_root()})
    assert res.returncode == 0, f"{name} exited {res.returncode}:\n{res.stdout[-2000:]}\n{res.stderr[-3000:]}"
    assert needle in res.stdout, res.stdout[-2000:]


def test_bench_peers_runs_where_mujoco_is_installed():
    pytest.importorskip("mujoco", reason="optional dependency: mujoco, bench-only (bench/requirements-bench.txt)")
    res = subprocess.run([sys.executable, "bench/bench_peers.py", "--quick"], cwd=ROOT, capture_output=True,
                         text=True, timeout=1800)
    assert res.returncode == 0, res.stderr[-3000:]
    assert not (ROOT / "MUJOCO_LOG.TXT").exists(), "MuJoCo's warning log was written into the checkout"


def test_controller_recording_script_draws_the_figure(tmp_path):
    out = tmp_path / "run.png"
    res = subprocess.run(["bash", "bench/controller_recording.sh", str(out), "0.5"], cwd=ROOT, capture_output=True,
                         text=True, timeout=900)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-3000:]
    assert out.stat().st_size > 10_000
