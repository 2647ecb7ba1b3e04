"""Every benchmark script runs, on a tiny budget (seconds): the numbers in the docs stay reproducible by
the scripts that printed them. Nothing here is timed or compared: a smoke run checks the script
starts, talks to the sim and prints its table."""
import os
import re
import subprocess
import sys

import pytest

from conftest import ROOT
from rosutil import with_root

pytestmark = pytest.mark.ros  # starts the sim and controllers as processes over DDS

#: name: (command, a regular expression its output must match: a figure, not just a heading)
NUM = r"[0-9]+(?:\.[0-9]+)?(?:e[-+]?[0-9]+)?"
CASES = {
    "bench_kernel": (["bench/bench_kernel.py", "--steps", "20"],
                     rf"\| euler_bernoulli \| on \| eigen, 3 \| 14 \| {NUM} \| {NUM} \| {NUM}× \|"),
    "bench_kernel_bound": (["bench/bench_kernel.py", "--bound", "--steps", "40"],
                           rf"\| calibrated Quanser 2-DOF, the rig's LQR \| 14, 26 \| {NUM} \| {NUM} \| [0-9,]+ \| {NUM} "
                           rf"GFLOP/s \| {NUM} µs \| {NUM} \|"),
    "bench_kernel_arms": (["bench/bench_kernel.py", "--arms", "--steps", "20"],
                          rf"\| 16 \| {NUM} \| {NUM} \| {NUM} \| True \|"),
    "bench_models": (["bench/bench_models.py", "--steps", "50", "--repeat", "1"], r"\| models \| µs per step \|"),
    "bench_core": (["bench/bench_core.py", "--t-end", "0.2", "--cases", "thin", "--no-reference"],
                   rf"\| thin \| euler_bernoulli \| on \| 14 \| {NUM} \| {NUM} \| {NUM} \|"),
    "bench_node": (["bench/bench_node.py", "--seconds", "1"], r"joint states received"),
    "bench_record": (["bench/bench_record.py", "--seconds", "0.5", "--repeat", "1"],  # both recorders
                     r"\| `record`"),
    # real time: whether the one run reaches the target depends on the machine; that it reports does not
    "controller_runs": (["bench/controller_runs.py", "--runs", "1", "--seconds", "2"],
                        r"run 1: (ok|FAILED) \(.*worst after 1 s: \|θ − target\| .* command age p50 / p99 / max "
                        r"\S+ / \S+ / \S+ ms\)\n[01] of 1 runs held the target"),
    # two runs, so that the run-to-run identity the README claims (lockstep: bit-identical) can fail here
    "controller_runs_lockstep": (["bench/controller_runs.py", "--lockstep", "--runs", "2", "--sim-seconds", "0.3"],
                                 r"final states at t = 0\.3 s: 1 distinct over 2 runs"),
    "bench_lockstep": (["bench/bench_lockstep.py", "--seconds", "0.5", "--runs", "1"],
                       rf"\| 1 \| {NUM} \| {NUM} / {NUM} ms \|"),
    "bench_lockstep_sweep": (["bench/bench_lockstep.py", "--sweep-delay", "--max", "1", "--sim-seconds", "0.3"],
                             r"\| command_delay_steps \|"),
    "soak_node": (["bench/soak_node.py", "--minutes", "0.05"], r"samples lost"),
    # Ray inside a loopback-only namespace (the bench makes it), a local and a two-node cluster
    "bench_sweep": (["bench/bench_sweep.py", "--quick"],
                    rf"\| in process, one node \| {NUM} \| 4 \| {NUM} \| {NUM} \| {NUM} \|(.|\n)*"
                    rf"\| in process, two nodes \(1 CPU each, one machine\) \| 2 \| 4 \| {NUM} \| {NUM} \| {NUM} \|"),
    "bench_identify": (["bench/bench_identify.py", "--seconds", "0.5", "--repeat", "1"],
                       rf"outputs identical: True\n(.|\n)*\| step by step \| {NUM} \| {NUM} \|"),
    "bench_env": (["bench/bench_env.py", "--seconds", "0.4", "--rounds", "2", "--sizes", "2"],
                  rf"Python overhead -?{NUM} % of a step, median of 2 paired rounds(.|\n)*"
                  rf"\| 2 \| [0-9,]+ \| [0-9,]+ \| [0-9,]+ \| {NUM} \| {NUM} \|"),
    "controller_design": (["bench/controller_design.py", "--duration", "1.5", "--move-time", "1.0"],
                          rf"ratios PD / LQR: residual_tip_rms {NUM}, tip_vibration_after_move (?:{NUM}|nan), "
                          rf"settling_time (?:{NUM}|nan|inf)"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_bench_script_runs(name, tmp_path):
    args, needle = CASES[name]
    # what a bench leaves in the temporary directory (its output folders, the node processes' parameter files)
    # goes to this test's, which pytest prunes; Ray keeps its own root (a unix socket path has ~107 characters)
    env = {**os.environ, "PYTHONPATH": with_root(), "TMPDIR": str(tmp_path),
           "RAY_TMPDIR": os.environ.get("RAY_TMPDIR", "/tmp")}
    res = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=900, env=env)
    assert res.returncode == 0, f"{name} exited {res.returncode}:\n{res.stdout[-2000:]}\n{res.stderr[-3000:]}"
    assert re.search(needle, res.stdout), f"no {needle!r} in:\n{res.stdout[-2000:]}"


def test_bench_peers_runs_where_mujoco_is_installed():
    pytest.importorskip("mujoco", reason="optional dependency: mujoco, bench-only (bench/requirements-bench.txt)")
    res = subprocess.run([sys.executable, "bench/bench_peers.py", "--quick"], cwd=ROOT, capture_output=True,
                         text=True, timeout=1800)
    assert res.returncode == 0, res.stderr[-3000:]
    assert not (ROOT / "MUJOCO_LOG.TXT").exists(), "MuJoCo's warning log was written into the checkout"


def _goals_row(stdout: str) -> tuple[float, ...]:
    """bench_mutation's row for goals: (mutants, run, killed, score %, interval low %, high %)."""
    row = re.search(rf"\| goals \| test_goals.py \| ({NUM}) \| ({NUM}) \| ({NUM}) \| {NUM} \| {NUM} \| {NUM} \| {NUM} \| "
                    rf"({NUM}) % \| ({NUM})–({NUM}) % \|", stdout)
    assert row, stdout[-2000:]
    return tuple(map(float, row.groups()))


def test_bench_mutation_runs_where_mutmut_is_installed():
    """One small module's mutation score (mutmut is bench-only: bench/requirements-bench.txt)."""
    pytest.importorskip("mutmut", reason="optional dependency: mutmut, bench-only (bench/requirements-bench.txt)")
    res = subprocess.run([sys.executable, "bench/bench_mutation.py", "--modules", "goals", "--max-children", "1"],
                         cwd=ROOT, capture_output=True, text=True, timeout=1800)
    assert res.returncode == 0, res.stderr[-3000:]
    mutants, run, killed, score, lo, hi = _goals_row(res.stdout)
    assert run == mutants > 0 and abs(score - 100 * killed / run) < 0.06 and lo <= score <= hi


def test_bench_mutation_samples_a_module():
    """--sample N runs N of the module's mutants, seeded, and brackets the estimate with its interval."""
    pytest.importorskip("mutmut", reason="optional dependency: mutmut, bench-only (bench/requirements-bench.txt)")
    res = subprocess.run([sys.executable, "bench/bench_mutation.py", "--modules", "goals", "--max-children", "1",
                          "--sample", "12", "--seed", "3"], cwd=ROOT, capture_output=True, text=True, timeout=1800)
    assert res.returncode == 0, res.stderr[-3000:]
    mutants, run, killed, score, lo, hi = _goals_row(res.stdout)
    assert run == 12 < mutants and lo < score <= hi and hi - lo > 10   # twelve mutants: a wide interval


def test_controller_recording_script_draws_the_figure(tmp_path):
    out = tmp_path / "run.png"
    res = subprocess.run(["bash", "bench/controller_recording.sh", str(out), "0.5"], cwd=ROOT, capture_output=True,
                         text=True, timeout=900)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-3000:]
    assert out.stat().st_size > 10_000
