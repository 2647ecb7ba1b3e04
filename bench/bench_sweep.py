"""Sweeps on Ray, measured: cases per minute in process and across processes, on one node and on a
two-node cluster (ray.cluster_utils.Cluster on this machine), against the same cases run one after
another without Ray; Ray's start-up time and the memory its processes hold.

    python bench/bench_sweep.py [--quick]

Runs itself inside a loopback-only network namespace where it can (harness.netns: these machines'
rule for Ray). The in-process cases are config/sweep_example.yaml's (the thick arm, 6 s each); the
across-process ones the same scenario with the pd_controller node over DDS (evaluate, lockstep).
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from machine import machine  # noqa: E402

from flexarm_ros.harness.netns import loopback_command, only_loopback  # noqa: E402


def ray_memory_mb() -> float:
    """Resident memory of every Ray process on this host (raylet, GCS, workers), MB (from /proc)."""
    total = 0
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ")
            if b"ray" not in cmd or b"bench_sweep" in cmd:
                continue
            for line in (d / "status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    total += int(line.split()[1])
        except OSError:
            continue
    return total / 1024.0


def spec_for(kind: str, n: int):
    import yaml

    from flexarm_ros.sweep.spec import spec_from_mapping

    doc = yaml.safe_load((ROOT / "config" / "sweep_example.yaml").read_text())
    doc["axes"] = {"payload_mass": {"uniform": [0.0, 0.2]}}
    doc["samples"] = n
    doc.pop("search", None)  # the example's gain search is for its in-process PD
    if kind == "process":
        doc["controller"] = {"command": f"{sys.executable} -m flexarm_ros.pd_controller --ros-args "
                                        "-p target:='{target}' -p kp:='[5.0, 0.5]' -p kd:='[0.2, 0.02]'"}
    return spec_from_mapping(doc, source=str(ROOT / "config" / "sweep_example.yaml"))


def per_minute(spec, **kw) -> tuple[float, float]:
    from flexarm_ros.sweep.runner import run_sweep

    out = tempfile.mkdtemp(prefix="bench_sweep_")
    w0 = time.perf_counter()
    rows = run_sweep(spec, out, progress=False, keep_ray=True, **kw)
    wall = time.perf_counter() - w0
    assert len(rows) == len(spec.cases()) and all(r["verdict"] != "error" for r in rows), \
        [r["error"] for r in rows if r["error"]]
    return 60.0 * len(rows) / wall, wall


def sequential(spec) -> float:
    from flexarm_ros.sweep.cases import run_case

    out = tempfile.mkdtemp(prefix="bench_sweep_seq_")
    w0 = time.perf_counter()
    for c in spec.cases():
        run_case(spec, c, out)
    return 60.0 * len(spec.cases()) / (time.perf_counter() - w0)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="a smoke run: 4 in-process cases, no across-process rows "
                                                         "(test_sweep runs those), its rates not the figures")
    a = p.parse_args()
    if not only_loopback() and not os.environ.get("FLEXARM_BENCH_ISOLATED"):
        os.environ["FLEXARM_BENCH_ISOLATED"] = "1"  # the child runs as it is, whatever it finds
        cmd = loopback_command([sys.executable, *sys.argv])
        if cmd is not None:
            import subprocess

            return subprocess.call(cmd)
        print("(not root: Ray runs on this host's network as usual)", file=sys.stderr)
    import ray

    n_in, n_proc = (4, 0) if a.quick else (48, 6)
    print(machine())
    base_mb = ray_memory_mb()
    w0 = time.perf_counter()
    ray.init(num_cpus=os.cpu_count(), include_dashboard=False, log_to_driver=False, _node_ip_address="127.0.0.1")
    start = time.perf_counter() - w0
    idle_mb = ray_memory_mb() - base_mb
    w0 = time.perf_counter()
    ray.get([ray.remote(lambda: 0).remote() for _ in range(os.cpu_count())])
    first_tasks = time.perf_counter() - w0
    print(f"Ray {ray.__version__}: ray.init (a local cluster, {os.cpu_count()} CPUs) {start:.1f} s; first task on "
          f"every CPU {first_tasks:.1f} s more; its processes hold {idle_mb:.0f} MB idle")
    rows = []
    inp = spec_for("in_process", n_in)
    seq = sequential(inp)
    rate, _ = per_minute(inp)
    busy_mb = ray_memory_mb() - base_mb
    rows.append(("in process, one node", os.cpu_count(), len(inp.cases()), rate, seq))
    if n_proc:
        proc = spec_for("process", n_proc)
        seq_p = sequential(proc)
        rate_p, _ = per_minute(proc)
        rows.append(("across processes (evaluate, DDS), one node", os.cpu_count(), len(proc.cases()), rate_p, seq_p))
    ray.shutdown()
    from ray.cluster_utils import Cluster

    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    cluster.add_node(num_cpus=1)
    cluster.wait_for_nodes()
    ray.init(address=cluster.address, include_dashboard=False, log_to_driver=False)
    rate2, _ = per_minute(inp)
    rows.append(("in process, two nodes (1 CPU each, one machine)", 2, len(inp.cases()), rate2, seq))
    if n_proc:
        rate2p, _ = per_minute(proc)
        rows.append(("across processes, two nodes (1 CPU each, one machine)", 2, len(proc.cases()), rate2p, seq_p))
    ray.shutdown()
    cluster.shutdown()
    print(f"memory of Ray's processes during the in-process sweep: {busy_mb:.0f} MB")
    print()
    print("| cases | CPUs | n | cases/min on Ray | cases/min one after another, no Ray | ratio |")
    print("|---|---|---|---|---|---|")
    for name, cpus, n, r, s in rows:
        print(f"| {name} | {cpus} | {n} | {r:.0f} | {s:.0f} | {r / s:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
