"""`sweep`: run a controller over many scenarios on Ray — a results table, a robustness report, the worst
cases' replay commands.

    python -m flexarm_ros.sweep config/sweep_example.yaml --out sweep_out
    python -m flexarm_ros.sweep my_sweep.yaml --address auto          # join the running Ray cluster
    python -m flexarm_ros.sweep my_sweep.yaml --replay 17 --out one    # one case alone: bag, plot, metrics
    python -m flexarm_ros.sweep config/sweep_example.yaml --search --out search_out   # the file's gain search

Without --address a local Ray cluster is started for the run and stopped after it. On a host where
processes must stay on loopback (these machines: root, util-linux's unshare), the command re-runs itself
inside a loopback-only network namespace first (--isolate auto; harness.netns). Rerunning with the same
--out skips the cases already finished. Exit 0 when every case passes, 1 when one fails or errs, 2 when
the sweep file is wrong or the run could not start.
"""
from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

from ..core.config import ConfigError


def _isolate(mode: str, address: str | None, argv: list[str]) -> int | None:
    """Re-run inside a loopback-only namespace when asked (or auto and a local cluster); its exit code."""
    from ..harness.netns import loopback_command, only_loopback

    if mode == "off" or only_loopback() or (address and mode == "auto"):
        return None
    cmd = loopback_command([sys.executable, "-m", "flexarm_ros.sweep", *argv, "--isolate", "off"])
    if cmd is None:
        if mode == "on":
            print("sweep: --isolate on: cannot make a loopback-only network namespace here (needs root and "
                  "unshare)", file=sys.stderr)
            return 2
        return None
    import subprocess

    print("sweep: running inside a loopback-only network namespace (Ray binds to loopback alone; --isolate off "
          "to run as is). Ray's warning 'Failed to determine local IP via external connectivity to: 8.8.8.8' "
          "is its address probe failing there, as it must: nothing leaves this host", file=sys.stderr)
    proc = subprocess.Popen(cmd)
    while True:
        try:
            return proc.wait()
        except KeyboardInterrupt:  # Ctrl-C reached the child too: it writes what finished and exits
            continue


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    p = argparse.ArgumentParser(prog="sweep", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", help="sweep YAML (see config/sweep_example.yaml)")
    p.add_argument("--out", default="sweep_out", help="directory: journal, results.csv/.parquet, report.md, "
                                                     "robustness.png, cases/")
    p.add_argument("--address", default=None, help="an existing Ray cluster (auto, or HOST:PORT); default: a local one")
    p.add_argument("--num-cpus", type=int, default=None, help="CPUs of the local cluster (default: every core)")
    p.add_argument("--replay", type=int, default=None, metavar="CASE", help="run this one case alone, in this "
                                                                            "process, writing its bag and plot")
    p.add_argument("--search", action="store_true", help="run the file's gain search (its search: block) instead")
    p.add_argument("--isolate", choices=("auto", "on", "off"), default="auto",
                   help="run inside a loopback-only network namespace (auto: for a local cluster, where possible)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    missing = [m for m in ("ray", "pyarrow") + (("optuna",) if a.search else ()) if importlib.util.find_spec(m) is None]
    if missing and a.replay is None:
        print(f"sweep: needs {', '.join(missing)}, of the extras: pip install -r requirements-extras.txt -c "
              "constraints.txt (`. scripts/setup.sh` installs them; ./run_sim.sh installs the runtime set only)",
              file=sys.stderr)
        return 2
    from .spec import load_spec

    try:
        spec = load_spec(a.file)
    except ConfigError as exc:
        print(f"sweep: {a.file}: {exc}", file=sys.stderr)
        return 2
    if a.replay is not None:
        return replay(spec, a.replay, Path(a.out))
    if a.search and spec.search is None:
        print(f"sweep: {a.file}: --search: the file has no search: block", file=sys.stderr)
        return 2
    rc = _isolate(a.isolate, a.address, argv)
    if rc is not None:
        return rc
    if a.search:
        from .search import PENALTY, search

        try:
            res = search(spec, a.out, address=a.address, num_cpus=a.num_cpus, progress=not a.quiet)
        except KeyboardInterrupt:
            print(f"sweep: interrupted; the trials so far are in {a.out}/trials.jsonl", file=sys.stderr)
            return 130
        print((Path(a.out) / "search.md").read_text())
        return 0 if res["best_score"] < PENALTY else 1
    from .report import write_report
    from .runner import run_sweep

    try:
        rows = run_sweep(spec, a.out, address=a.address, num_cpus=a.num_cpus, progress=not a.quiet)
    except KeyboardInterrupt:
        print(f"sweep: interrupted; the finished cases are in {a.out}/results.csv (rerun to go on)", file=sys.stderr)
        return 130
    text = write_report(spec, rows, a.out)
    print(text)
    print(f"table: {a.out}/results.csv, {a.out}/results.parquet; figure: {a.out}/robustness.png")
    return 0 if rows and all(r["verdict"] == "pass" for r in rows) and len(rows) == len(spec.cases()) else 1


def replay(spec, case_id: int, out: Path) -> int:
    """One case alone, in this process (no Ray): its bag, plot and metrics in out."""
    from ..runs.metrics import table, write_metrics
    from .cases import run_across_processes, run_in_process

    cases = {c["case"]: c for c in spec.cases()}
    if case_id not in cases:
        print(f"sweep: --replay: no case {case_id} (0 … {len(cases) - 1})", file=sys.stderr)
        return 2
    case = cases[case_id]
    out.mkdir(parents=True, exist_ok=True)
    if spec.in_process:
        from ..runs.plots import plot_run
        from ..runs.run_data import write_bag
        from .cases import case_scenario, sim_overrides
        from .spec import case_arm

        metrics, failed, cols, data = run_in_process(spec, case)
        scenario = case_scenario(spec, case)
        arm = case_arm(spec, sim_overrides(case), scenario)
        write_bag(str(out / "bag"), cols, data, arm.link_names, arm.joint_names)
        values = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                           for k, v in case.items() if k != "case")
        plot_run(cols, data, str(out / "run.png"), f"sweep case {case_id}: {values}", target=scenario.target,
                 tolerance=scenario.tolerance, settling_time=metrics.get("settling_time"),
                 disturbances=scenario.pulse_windows())
    else:
        metrics, failed = run_across_processes(spec, case, out)
    write_metrics(out / "metrics.json", {"case": case, "metrics": metrics, "failed": failed})
    print(f"case {case_id}: " + ", ".join(f"{k} = {v}" for k, v in case.items() if k != "case"))
    print(table(metrics))
    print(("FAIL: " + "; ".join(failed)) if failed else "PASS")
    print(f"bag: {out}/bag, plot: {out}/run.png, metrics: {out}/metrics.json")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
