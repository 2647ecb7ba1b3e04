"""A gain search on top of a sweep: the controller values of the file's `search:` block that pass every
case with the best worst-case metric — Optuna's TPE sampler (seeded) proposing, each trial's cases
run as Ray tasks.

    python -m flexarm_ros.sweep config/sweep_example.yaml --search --out search_out

A trial's score is the worst `objective` over the cases when every case passes; otherwise
PENALTY + the number of cases that did not (so fewer failures rank better, and any trial that passes
them all beats one that does not). The file's own gains are scored the same way first (the baseline),
and the report says whether the search beat them. Written: ``<out>/trials.jsonl`` (one line a trial),
``<out>/search.md`` (the best values, their score against the baseline's, the trials).
"""
from __future__ import annotations

import copy
import json
import math
import re
from pathlib import Path

from .spec import SweepSpec

#: the score of a trial that fails n cases: PENALTY + n (a finite number: the sampler needs one)
PENALTY = 1e6


def with_values(spec: SweepSpec, values: dict) -> SweepSpec:
    """A copy of the spec whose controller has `values` ({"kp[0]": 3.0, "move_time": 1.5}) set."""
    s = copy.deepcopy(spec)
    for name, v in values.items():
        m = re.fullmatch(r"([A-Za-z_]\w*)(?:\[(\d+)\])?", name)
        key, index = m.group(1), m.group(2)
        if index is None:
            s.controller[key] = float(v)
        else:
            s.controller[key] = list(s.controller[key])
            s.controller[key][int(index)] = float(v)
    return s


def score(rows: list[dict], objective: str) -> float:
    bad = sum(1 for r in rows if r["verdict"] != "pass")
    if bad:
        return PENALTY + bad
    worst = max(float(r[objective]) for r in rows)
    return worst if math.isfinite(worst) else PENALTY


def run_cases(spec: SweepSpec) -> list[dict]:
    """Every case of spec as Ray tasks (Ray already started); the rows in case order."""
    import ray

    from .runner import batch_task

    task = ray.remote(num_cpus=1, max_retries=1)(batch_task)
    cases = spec.cases()
    per = spec.cases_per_task
    refs = [task.remote(spec, cases[k:k + per], "", 1) for k in range(0, len(cases), per)]
    return [r for batch in ray.get(refs) for r in batch]


def search(spec: SweepSpec, out_dir, address: str | None = None, num_cpus: int | None = None,
           progress: bool = True) -> dict:
    """Run the search; {"best": values, "best_score", "baseline": values, "baseline_score", "trials"}."""
    import optuna
    import ray

    from .runner import start_ray

    s = spec.search
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    started = not ray.is_initialized()
    if started:
        start_ray(address, num_cpus)
    baseline = {}
    for name in s.parameters:
        key, _, index = name.partition("[")
        v = spec.controller[key]
        baseline[name] = float(v[int(index.rstrip("]"))] if index else v)
    trials = []
    bar = None
    try:
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=s.trials + 1, unit="trial", desc="search")
        rows = run_cases(spec)
        base_score = score(rows, s.objective)
        base_pass = sum(r["verdict"] == "pass" for r in rows)
        if bar is not None:
            bar.update(1)
        study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=spec.seed))
        with open(out_dir / "trials.jsonl", "w", encoding="utf-8") as log:
            for k in range(s.trials):
                trial = study.ask()
                values = {n: trial.suggest_float(n, lo, hi, log=True) for n, (lo, hi) in s.parameters.items()}
                rows = run_cases(with_values(spec, values))
                sc = score(rows, s.objective)
                study.tell(trial, sc)
                rec = {"trial": k, **values, "score": sc, "passed": sum(r["verdict"] == "pass" for r in rows)}
                trials.append(rec)
                log.write(json.dumps(rec) + "\n")
                log.flush()
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(best=f"{study.best_value:.4g}", refresh=False)
    finally:
        if bar is not None:
            bar.close()
        if started:
            ray.shutdown()
    best = min(trials, key=lambda t: t["score"])
    result = {"best": {n: best[n] for n in s.parameters}, "best_score": best["score"], "best_passed": best["passed"],
              "baseline": baseline, "baseline_score": base_score, "baseline_passed": base_pass,
              "cases": len(spec.cases()), "objective": s.objective, "trials": trials}
    (out_dir / "search.json").write_text(json.dumps(result, indent=1))
    (out_dir / "search.md").write_text(search_report(result))
    return result


def _fmt(score: float, passed: int, n: int) -> str:
    return f"{score:.4g} (all {n} pass)" if score < PENALTY else f"{passed} of {n} pass"


def search_report(r: dict) -> str:
    n = r["cases"]
    names = list(r["best"])
    beat = r["best_score"] < r["baseline_score"]
    lines = [f"# Gain search: the worst {r['objective']} over {n} cases, {len(r['trials'])} trials", "",
             "| gains | " + " | ".join(names) + f" | worst {r['objective']} |", "|---|" + "---|" * (len(names) + 1),
             "| the file's (baseline) | " + " | ".join(f"{r['baseline'][k]:.4g}" for k in names)
             + f" | {_fmt(r['baseline_score'], r['baseline_passed'], n)} |",
             "| the best found | " + " | ".join(f"{r['best'][k]:.4g}" for k in names)
             + f" | {_fmt(r['best_score'], r['best_passed'], n)} |", "",
             ("The search **beat the file's gains**." if beat else "The search did not beat the file's gains."), "",
             "| trial | " + " | ".join(names) + " | score | cases passed |", "|---|" + "---|" * (len(names) + 2)]
    for t in r["trials"]:
        lines.append(f"| {t['trial']} | " + " | ".join(f"{t[k]:.4g}" for k in names)
                     + f" | {t['score']:.4g} | {t['passed']} |" if t["score"] < PENALTY else
                     f"| {t['trial']} | " + " | ".join(f"{t[k]:.4g}" for k in names) + f" | fails | {t['passed']} |")
    return "\n".join(lines) + "\n"
