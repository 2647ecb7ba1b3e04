"""Mutation testing: mutmut mutates one core module (or a whole package: calibration, gym, sweep) at a time and
runs the tests that cover it; a mutant the tests do not notice (survived) is a claim no test backs. Slow: not in CI.

    pip install -r bench/requirements-bench.txt -c constraints.txt     # mutmut (bench only)
    python bench/bench_mutation.py [--modules goals trajectories ...] [--max-children 2] [--list-survivors]
    python bench/bench_mutation.py --modules integrators --sample 60 --seed 1   # an estimate, for big modules
    python bench/bench_mutation.py --modules calibration gym sweep --sample 30 --seed 2   # the packages, sampled

Each module is run in a scratch copy of the checkout (flexarm_ros/, test/, config/; mutmut's own
mutants/ inside it), so the checkout is never touched; the tests marked slow are left out (SELECT).
Printed, with the machine it ran on: per module the mutants, killed, survived, not reached (in a function the selected tests never call),
timed out, other, and the score killed / (killed + survived + not reached + timed out);
--list-survivors names each surviving or unreached mutant (`mutmut show NAME` in the scratch
directory shows its diff; --keep keeps the directory). With --sample N only N mutants drawn by a
seeded random.Random run, and the score, an estimate then, comes with its 95 % Wilson interval.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from machine import machine  # noqa: E402

#: module of flexarm_ros/core → the tests that exercise it (physics only: no ROS process per mutant)
TESTS = {
    "config": ["test/test_config.py", "test/test_presets.py"],
    "modes": ["test/test_modes.py"],
    "link": ["test/test_modes.py", "test/test_dynamics.py"],
    "chain": ["test/test_dynamics.py", "test/test_kernel.py"],
    "integrators": ["test/test_dynamics.py", "test/test_kernel.py", "test/test_simulator.py"],
    "trajectories": ["test/test_trajectories.py"],
    "goals": ["test/test_goals.py"],
    "sensors": ["test/test_sensors.py"],
    "actuators": ["test/test_actuators.py"],
    "linear": ["test/test_linear.py", "test/test_spectra.py"],
    "lqg": ["test/test_lqg.py"],
    # whole packages (every module of flexarm_ros/<name>/; measured by seeded samples)
    "calibration": ["test/test_calibration.py"],
    "gym": ["test/test_gym.py"],
    "sweep": ["test/test_sweep.py"],
}
PACKAGES = ("calibration", "gym", "sweep")
#: more mutmut settings per module: the gym's tests run numba's threaded loops, and the sweep's take
#: multiprocessing locks (tqdm's among them); either hangs in a child forked from a parent that has run them
#: (mutmut's default isolation): each mutant in a fresh process instead
MUTMUT = {"gym": "process_isolation=spawn\n", "sweep": "process_isolation=spawn\n"}
#: more pytest arguments per module: the sweep's Ray tests (a cluster a mutant), its command-line runs (mutmut
#: cannot follow a mutant into another process) and its across-process case (two mutants' ROS runs at once share
#: the parent's ROS domain and answer each other's sims) left out; its in-process tests run what they drive
EXTRA = {"sweep": ["-k", "not on_ray and not three_node and not node_killed and not gain_search and not readme_sweep "
                         "and not ctrl_c and not loopback_namespace and not in_process_lqg_case"]}
#: the tests marked slow (over ~28 s each) are left out: hours per module otherwise; a mutant only they
#: would kill counts as survived, so the score is a lower bound
SELECT = ["-m", "not slow"]
#: mutmut's exit codes (its stats.status_by_exit_code)
KILLED, SURVIVED, TIMEOUT, NO_TESTS = {1, 3}, {0}, {36, 24, -24, 152}, {5, 33}


def run_module(module: str, children: int, keep: bool, sample: int = 0, seed: int = 0) -> dict:
    work = Path(tempfile.mkdtemp(prefix=f"mutation_{module}_"))
    for d in ("flexarm_ros", "test", "config", "docs", "examples"):
        shutil.copytree(ROOT / d, work / d, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    tests = TESTS[module]
    where = f"flexarm_ros/{module}/*" if module in PACKAGES else f"flexarm_ros/core/{module}.py"
    (work / "setup.cfg").write_text(
        "[mutmut]\nsource_paths=flexarm_ros/\n"
        f"only_mutate={where}\n"
        "pytest_add_cli_args_test_selection=\n" + "".join(f"    {t}\n" for t in tests + SELECT + EXTRA.get(module, []))
        + "also_copy=\n    config/\n    docs/\n    examples/\n" + MUTMUT.get(module, ""))
    env = dict(os.environ)
    # the scratch copy's package, not the checkout's (scripts/setup.sh puts the checkout on PYTHONPATH)
    # (and the mutated copy first, so that a process a test starts, `python -m flexarm_ros.…`, runs the mutant)
    env["PYTHONPATH"] = os.pathsep.join([str(work / "mutants")] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep)
                                                                    if p and Path(p).resolve() != ROOT])
    mutmut = shutil.which("mutmut") or str(Path(sys.executable).parent / "mutmut")
    metas = (lambda: sorted((work / "mutants" / "flexarm_ros" / module).glob("*.py.meta"))) if module in PACKAGES \
        else (lambda: [m for m in [work / "mutants" / "flexarm_ros" / "core" / f"{module}.py.meta"] if m.is_file()])
    run = [mutmut, "run", "--max-children", str(children)]
    w0 = time.perf_counter()
    names: list[str] = []
    if sample:
        # a name that matches nothing: mutmut generates every mutant and maps the tests, then stops
        dotted = f"flexarm_ros.{module}" if module in PACKAGES else f"flexarm_ros.core.{module}"
        subprocess.run(run + [f"{dotted}.no_such_mutant"], cwd=work, env=env, capture_output=True, text=True)
        if not metas():
            raise RuntimeError(f"{module}: mutmut generated no mutants")
        every = sorted(k for m in metas() for k in json.loads(m.read_text())["exit_code_by_key"])
        names = sorted(random.Random(seed).sample(every, min(sample, len(every))))
    r = subprocess.run(run + names, cwd=work, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - w0
    if not metas():
        raise RuntimeError(f"{module}: mutmut wrote no results (exit {r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
    codes = {k: c for m in metas() for k, c in json.loads(m.read_text())["exit_code_by_key"].items()}
    total = len(codes)
    if names:
        codes = {k: codes[k] for k in names}
    count = Counter("killed" if c in KILLED else "survived" if c in SURVIVED else "timeout" if c in TIMEOUT
                    else "no tests" if c in NO_TESTS else "other" for c in codes.values())
    survivors = sorted(k for k, c in codes.items() if c in SURVIVED | NO_TESTS)
    if not keep:
        shutil.rmtree(work, ignore_errors=True)
    return {"module": module, "mutants": total, "run": len(codes), **count, "survivors": survivors,
            "wall_s": wall, "work": str(work) if keep else ""}


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval (95 % for z = 1.96) of a proportion k / n, as fractions: a sample's score
    is an estimate of the module's, and this is how far it may be off."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    mid, half = (p + z * z / (2 * n)), z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (mid - half) / (1 + z * z / n), (mid + half) / (1 + z * z / n)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--modules", nargs="+", default=list(TESTS), choices=list(TESTS))
    p.add_argument("--max-children", type=int, default=os.cpu_count() or 1)
    p.add_argument("--list-survivors", action="store_true")
    p.add_argument("--keep", action="store_true", help="keep each module's scratch directory")
    p.add_argument("--sample", type=int, default=0, metavar="N",
                   help="run a seeded random sample of N mutants per module (0: every one); the score is then "
                        "an estimate, printed with its 95 %% Wilson interval")
    p.add_argument("--seed", type=int, default=0, help="the sample's seed")
    a = p.parse_args()
    if a.sample < 0:
        p.error(f"--sample: {a.sample}: a count of mutants, 0 or more")
    print(machine(), flush=True)
    if a.sample:
        print(f"a sample of {a.sample} mutants per module, seed {a.seed}")
    print("| module | tests | mutants | run | killed | survived | not reached by the tests | timeout | other | score "
          "| 95 % interval | wall [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    results = []
    for m in a.modules:
        res = run_module(m, a.max_children, a.keep, a.sample, a.seed)
        results.append(res)
        k, s, t, n = (res.get(x, 0) for x in ("killed", "survived", "timeout", "no tests"))
        lo, hi = wilson(k, k + s + t + n)
        score = 100.0 * k / max(k + s + t + n, 1)
        print(f"| {m} | {', '.join(Path(x).name for x in TESTS[m])} | {res['mutants']} | {res['run']} | {k} | {s} | "
              f"{n} | {t} | {res.get('other', 0)} | {score:.1f} % | {100 * lo:.1f}–{100 * hi:.1f} % | "
              f"{res['wall_s']:.0f} |", flush=True)
    if a.list_survivors:
        for res in results:
            print(f"\n{res['module']}: {len(res['survivors'])} survived" + (f" (in {res['work']})" if res["work"] else ""))
            for name in res["survivors"]:
                print(f"  {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
