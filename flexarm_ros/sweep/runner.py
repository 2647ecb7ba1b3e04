"""A sweep on Ray: every case a task (in-process cases batched `cases_per_task` to a task), every finished
row journaled at once, the table written from the journal.

    from flexarm_ros.sweep.spec import load_spec
    from flexarm_ros.sweep.runner import run_sweep
    rows = run_sweep(load_spec("config/sweep_example.yaml"), "sweep_out")      # a local Ray cluster
    rows = run_sweep(spec, "sweep_out", address="auto")                         # an existing one

Nothing lost:
- ``<out>/journal.jsonl`` gets each row as its task returns (one JSON line, flushed): Ctrl-C, a crash of
  the driver or a dead node keep every finished case; a rerun with the same out skips the cases the
  journal has with a verdict (pass / fail) and runs the rest, errors included, again.
- A case that raises is an ``error`` row with its message; one whose task runs past its timeout
  (``timeout`` s per case) is cancelled; both are retried once, alone in a task, then recorded.
- A task whose worker or node dies is retried by Ray on another node (``max_retries=1``); a second
  death records its cases as errors.
``<out>/results.csv`` and ``results.parquet`` (one row per case, the latest attempt) are written at the
end, also after Ctrl-C.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

from .cases import run_batch
from .spec import SweepSpec

JOURNAL = "journal.jsonl"


def read_journal(out_dir: str | Path) -> dict[int, dict]:
    """{case: latest row} from a sweep directory's journal (empty when there is none)."""
    path = Path(out_dir) / JOURNAL
    rows: dict[int, dict] = {}
    if path.is_file():
        for line in path.read_text().splitlines():
            if line.strip():
                try:
                    r = json.loads(line)
                except json.JSONDecodeError:  # a line cut by a crash mid-write: that case runs again
                    continue
                rows[int(r["case"])] = r
    return rows


def write_table(out_dir: str | Path, rows: list[dict]) -> tuple[Path, Path]:
    """results.csv and results.parquet (pyarrow) from rows, sorted by case; their paths."""
    import csv

    import pyarrow as pa
    import pyarrow.parquet as pq

    out_dir = Path(out_dir)
    rows = sorted(rows, key=lambda r: r["case"])
    names: list[str] = []
    for r in rows:
        names += [k for k in r if k not in names]
    csv_path, pq_path = out_dir / "results.csv", out_dir / "results.parquet"
    with open(csv_path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=names)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in names})
    cols = {}
    for k in names:
        vals = [r.get(k) for r in rows]
        if all(v is None or isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            cols[k] = pa.array([math.nan if v is None else float(v) for v in vals], type=pa.float64()) \
                if any(isinstance(v, float) or v is None for v in vals) else pa.array(vals, type=pa.int64())
        else:
            cols[k] = pa.array([None if v is None else str(v) for v in vals], type=pa.string())
    pq.write_table(pa.table(cols), pq_path)
    return csv_path, pq_path


def batch_task(spec: SweepSpec, cases: list[dict], out_dir: str, attempt: int) -> list[dict]:
    """One Ray task: run_batch, each row stamped with the Ray node that ran it."""
    import ray

    node = ray.get_runtime_context().get_node_id()
    return [{**r, "node": node} for r in run_batch(spec, cases, out_dir, attempt)]


def start_ray(address: str | None, num_cpus: int | None):
    """ray.init: a local cluster (address None; num_cpus None: every core) or an existing one. A local
    cluster is on loopback (127.0.0.1)."""
    import ray

    kw = dict(include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
    if address:
        return ray.init(address=address, **kw)
    return ray.init(num_cpus=num_cpus, _node_ip_address="127.0.0.1", **kw)


def run_sweep(spec: SweepSpec, out_dir: str | Path, address: str | None = None, num_cpus: int | None = None,
              progress: bool = True, keep_ray: bool = False) -> list[dict]:
    """Run every case not yet finished in out_dir; the table's rows (every case, sorted). Starts Ray (or
    joins `address`) and shuts it down at the end unless keep_ray (a caller's own cluster stays)."""
    import ray

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cases = spec.cases()
    (out_dir / "sweep.json").write_text(json.dumps({"source": spec.source, "cases": len(cases)}))
    done = read_journal(out_dir)
    todo = [c for c in cases if done.get(c["case"], {}).get("verdict") not in ("pass", "fail")]
    started_here = not ray.is_initialized()
    if started_here:
        start_ray(address, num_cpus)
    task = ray.remote(num_cpus=1, max_retries=1, retry_exceptions=False)(batch_task)
    per = spec.cases_per_task if spec.in_process else 1
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(cases), initial=len(cases) - len(todo), unit="case", desc="sweep")
    journal = open(out_dir / JOURNAL, "a", encoding="utf-8")
    pending: dict = {}  # ObjectRef → (cases, attempt, started)
    queue = [(todo[k:k + per], 1) for k in range(0, len(todo), per)]

    def submit(batch, attempt):
        queue.insert(0, (batch, attempt))  # retries first

    def launch():
        # no more tasks in flight than the cluster has CPUs: a task's clock (its timeout) starts when it can
        # run, and a node that joins later adds slots
        slots = max(1, int(ray.cluster_resources().get("CPU", 1)))
        while queue and len(pending) < slots:
            batch, attempt = queue.pop(0)
            ref = task.remote(spec, batch, str(out_dir), attempt)
            pending[ref] = (batch, attempt, time.monotonic())

    def record(rows):
        for r in rows:
            done[int(r["case"])] = r
            journal.write(json.dumps(r) + "\n")  # NaN / Infinity kept (Python's JSON): never settled ≠ n/a
        journal.flush()
        if bar is not None:
            bar.update(len(rows))
            bar.set_postfix(failed=sum(1 for r in done.values() if r["verdict"] == "fail"),
                            errors=sum(1 for r in done.values() if r["verdict"] == "error"), refresh=False)

    def retry_or_record(batch, attempt, why):
        if attempt == 1:
            for c in batch:
                submit([c], 2)
        else:
            record([{**c, "verdict": "error", "error": why, "attempts": attempt, "failed": ""} for c in batch])

    try:
        launch()
        while pending or queue:
            launch()
            deadline = {ref: t0 + spec.timeout * len(batch) for ref, (batch, _, t0) in pending.items()}
            wait = min(1.0, max(0.0, min(deadline.values()) - time.monotonic())) if deadline else 1.0
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=wait)
            now = time.monotonic()
            for ref in ready:
                batch, attempt, _ = pending.pop(ref)
                if now > deadline[ref]:  # done, but past its timeout: a timeout all the same
                    retry_or_record(batch, attempt, f"timeout: over {spec.timeout:g} s per case")
                    continue
                try:
                    rows = ray.get(ref)
                except Exception as exc:  # noqa: BLE001 - the task died twice (worker or node lost)
                    retry_or_record(batch, attempt, f"task lost: {type(exc).__name__}: {str(exc)[:500]}")
                    continue
                errors = [r for r in rows if r["verdict"] == "error"]
                record([r for r in rows if r["verdict"] != "error"] + (errors if attempt > 1 else []))
                if attempt == 1:
                    for r in errors:
                        submit([next(c for c in batch if c["case"] == r["case"])], 2)
            for ref, (batch, attempt, _) in list(pending.items()):
                if now > deadline[ref]:
                    ray.cancel(ref, force=True)
                    pending.pop(ref)
                    retry_or_record(batch, attempt, f"timeout: over {spec.timeout:g} s per case")
    except KeyboardInterrupt:
        # no ray.cancel here: Ctrl-C reached the workers too (one process group), and a forced cancel racing
        # their replies trips Ray's own check ("not pending", a C++ abort: exit 1, not 130); shutdown ends them
        raise
    finally:
        journal.close()
        if bar is not None:
            bar.close()
        rows = [done[c["case"]] for c in cases if c["case"] in done]
        if rows:
            write_table(out_dir, rows)
        if started_here and not keep_ray:
            ray.shutdown()
    return rows
