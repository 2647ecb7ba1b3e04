"""Sweeps: the cases a sweep file makes, one case in process and across processes, and the sweep on Ray —
errors and timeouts retried once, a rerun that skips what finished, a gain search, a three-node cluster
and a node killed mid-sweep, all on one Ray cluster per test run (test/ray_sweeps.py), and the sweep command
(its own cluster, as a user runs it). Every Ray cluster runs inside a loopback-only network namespace
(test/ray_sweeps.py through harness.netns), as these machines require; where one cannot be made the
tests fail, never skip."""
import csv
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from flexarm_ros.core.config import ConfigError
from flexarm_ros.harness.netns import loopback_command
from flexarm_ros.sweep.cases import VOLATILE, run_case
from flexarm_ros.sweep.runner import read_journal
from flexarm_ros.sweep.spec import load_spec, spec_from_mapping

from conftest import ROOT

BASE = {
    "config": "thick_arm.yaml",
    "scenario": {"target": [0.6, -0.8], "duration": 1.5, "initial_positions": [1.5707963267948966, 0.0]},
    "controller": {"in_process": "pd", "kp": [5.0, 0.5], "kd": [0.2, 0.02]},
    "axes": {"payload_mass": {"grid": [0.0, 0.05]}, "link1.damping_ratio": {"uniform": [0.002, 0.02]}},
    "samples": 4, "seed": 3, "maxima": {"settling_time": 1.2, "faults": 0}, "cases_per_task": 3,
}
#: the sweeps test/ray_sweeps.py runs on its one cluster, in its order: {name: changes to BASE}
RAY_SPECS = {
    "base": {},
    "broken": {"controller": {"in_process": "pd", "kp": [5.0, 1.0, 1.0], "kd": [0.2, 0.02]},
               "axes": {"payload_mass": {"grid": [0.0, 0.05]}}},
    "slow": {"timeout": 0.01, "axes": {"payload_mass": {"grid": [0.0]}}, "scenario": {**BASE["scenario"], "duration": 5.0}},
    "search": {"axes": {"payload_mass": {"grid": [0.0, 0.1]}}, "seed": 1, "cases_per_task": 1,
               "scenario": {**BASE["scenario"], "duration": 6.0},
               "maxima": {"settling_time": 5.0, "residual_tip_rms": 1e-3, "faults": 0},
               "search": {"parameters": {"kp[0]": [1.0, 50.0], "kp[1]": [0.1, 5.0], "kd[0]": [0.02, 2.0],
                                         "kd[1]": [0.002, 0.2]}, "objective": "settling_time", "trials": 10}},
    "multi": {"cases_per_task": 1},
    "kill": {"cases_per_task": 1, "samples": 6, "scenario": {**BASE["scenario"], "duration": 3.0}},
}


def spec_file(tmp_path, name, **changes):
    doc = {**BASE, **changes}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))  # the axes in the order written
    return str(path)


@pytest.fixture(scope="module")
def on_ray(tmp_path_factory, worker_id):
    """(folder, result) of test/ray_sweeps.py: every sweep of this module on one Ray cluster, made once per
    test run whichever workers ask (a lock in the run's shared temporary folder)."""
    from filelock import FileLock

    root = tmp_path_factory.getbasetemp()
    root = root.parent if worker_id != "master" else root
    folder = root / "ray_sweeps"
    with FileLock(str(root / "ray_sweeps.lock")):
        if not (folder / "result.json").exists():
            folder.mkdir(exist_ok=True)
            specs = [spec_file(folder, name, **changes) for name, changes in RAY_SPECS.items()]
            cmd = loopback_command([sys.executable, str(ROOT / "test" / "ray_sweeps.py"), str(folder / "out"), *specs])
            assert cmd is not None, "Ray may run here only in a loopback-only network namespace: needs root, unshare and ip"
            r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=1800)
            assert r.returncode == 0, r.stderr[-4000:]
            (folder / "result.json").write_text(r.stdout.strip().splitlines()[-1])
    return folder, json.loads((folder / "result.json").read_text())


def table(out):
    with open(out / "results.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def same(a, b):
    """Two rows' values (CSV text or numbers) equal, NaN equal to NaN, the volatile columns aside."""
    keys = (set(a) | set(b)) - set(VOLATILE)
    for k in keys:
        x, y = a.get(k, ""), b.get(k, "")
        try:
            fx, fy = float(x) if x != "" else math.nan, float(y) if y != "" else math.nan
        except (TypeError, ValueError):
            assert str(x) == str(y), (k, x, y)
            continue
        assert fx == fy or (math.isnan(fx) and math.isnan(fy)), (k, x, y)


def direct_rows(path):
    """Each case of a sweep file run alone in this process (no Ray), as CSV text would hold it."""
    spec = load_spec(str(path))
    return [{k: ("" if v is None else str(v)) for k, v in run_case(spec, c).items()} for c in spec.cases()]


# ---------------------------------------------------------------- the sweep file
def test_a_sweep_file_makes_its_cases_seeded_grid_crossed_latin_hypercube(tmp_path):
    spec = load_spec(spec_file(tmp_path, "s"))
    cases = spec.cases()
    assert len(cases) == 2 * 4 and [c["case"] for c in cases] == list(range(8))
    assert cases == load_spec(spec_file(tmp_path, "s")).cases()                 # the same file, the same list
    assert [c["link1.damping_ratio"] for c in load_spec(spec_file(tmp_path, "t", seed=4)).cases()] != \
        [c["link1.damping_ratio"] for c in cases]
    for payload in (0.0, 0.05):   # Latin hypercube: one draw in each quarter of the range, per grid value
        x = [c["link1.damping_ratio"] for c in cases if c["payload_mass"] == payload]
        strata = sorted(int((v - 0.002) / (0.018 / 4)) for v in x)
        assert strata == [0, 1, 2, 3]
    assert len({c["seed"] for c in cases}) == 8
    logs = [c["payload_mass"] for c in load_spec(spec_file(tmp_path, "l", axes={"payload_mass": {"log_uniform": [0.01, 1.0]}})).cases()]
    assert sorted(int((math.log10(v) + 2) / 0.5) for v in logs) == [0, 1, 2, 3]  # one draw in each quarter of the decades
    spec = load_spec(spec_file(tmp_path, "u", axes={"seed": {"values": [5, 6]}, "payload_mass": {"grid": [0.0, 0.1]}}))
    assert [(c["seed"], c["payload_mass"]) for c in spec.cases()] == [(5, 0.0), (5, 0.1), (6, 0.0), (6, 0.1)]


@pytest.mark.parametrize("change,message", [
    ({"colour": 1}, "colour: unknown key"),
    ({"axes": {"link9.damping_ratio": {"grid": [0.01]}}}, "axes.link9.damping_ratio:"),
    ({"axes": {"link1.damping_ratio": {"grid": [-1.0]}}}, "axes.link1.damping_ratio: link1.damping_ratio"),
    ({"axes": {"payload_mass": {"between": [0, 1]}}}, "axes.payload_mass: one of grid"),
    ({"axes": {"payload_mass": {"uniform": [1.0, 0.0]}}}, "axes.payload_mass.uniform: need [low, high]"),
    ({"maxima": {"settle": 1.0}}, "maxima.settle: unknown metric"),
    ({"controller": {"in_process": "mpc"}}, "controller.in_process: must be one of pd, quanser_lqr, lqg"),
    ({"controller": {}}, "controller: give either"),
    ({"config": "no_such_arm.yaml"}, "config: no such file"),
    ({"sampling": "sobol"}, "sampling: must be one of"),
    ({"timeout": 0}, "timeout: must be > 0 s and cases_per_task >= 1"),
    ({"search": [1]}, "search: a mapping of parameters, objective, trials"),
    ({"axes": {"payload_mass": {"uniform": [0.1, 0.1]}}},
     "axes.payload_mass.uniform: need [low, high] with low < high, got [0.1, 0.1]"),
    ({"axes": {"payload_mass": {"uniform": [0.1]}}}, "axes.payload_mass.uniform: need a list of 2 values, got [0.1]"),
    ({"axes": {"payload_mass": {"grid": []}}}, "axes.payload_mass.grid: need a list values, got []"),
    ({"axes": {"payload_mass": {"log_uniform": [0.0, 1.0]}}},
     "axes.payload_mass.log_uniform: the range must be > 0, got [0.0, 1.0]"),
    ({"search": {"parameters": {"kp[0]": [0.0, 2.0]}}},
     "search.parameters.kp[0]: need [low, high] with 0 < low < high (log-uniform)"),
    ({"search": {"parameters": {"kp[0]": [1.0, 2.0]}, "trials": 0}}, "search.trials: must be an integer >= 1, got 0"),
    ({"search": {"parameters": {"kp[0]": [1.0, 2.0]}, "trials": 2.5}}, "search.trials: must be an integer >= 1, got 2.5"),
])
def test_a_bad_sweep_file_is_refused_naming_the_key(tmp_path, change, message):
    with pytest.raises(ConfigError) as exc:
        spec_from_mapping({**BASE, **change}, source=str(tmp_path / "s.yaml"))
    assert message in str(exc.value)


def test_the_sweep_command_exits_2_on_a_bad_file_naming_the_key(tmp_path):
    path = spec_file(tmp_path, "bad", axes={"link1.dampingratio": {"grid": [0.01]}})
    r = subprocess.run([sys.executable, "-m", "flexarm_ros.sweep", path, "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 2 and "axes.link1.dampingratio" in r.stderr, r.stderr


# ---------------------------------------------------------------- one case
def test_an_axis_reaches_the_arm(tmp_path):
    """A heavier payload and a stiffer link change the run; the same case twice gives the same row."""
    spec = load_spec(spec_file(tmp_path, "s", axes={}))
    case = spec.cases()[0]
    a, b = run_case(spec, case), run_case(spec, case)
    same(a, b)
    heavy = run_case(spec, {**case, "payload_mass": 0.5})
    stiff = run_case(spec, {**case, "link2.youngs_modulus": 2 * 7.1e10})
    for other in (heavy, stiff):
        assert other["peak_root_moment"] != a["peak_root_moment"]
    assert a["verdict"] in ("pass", "fail") and a["error"] == ""
    # a sensor's noise (a scalar: every joint's) reaches what the controller reads; a disturbance is scaled
    noisy = run_case(spec, {**case, "sensors.joint_position.type": "gaussian", "sensors.joint_position.stddev": 1e-3})
    assert noisy["error"] == "" and noisy["peak_torque"] != a["peak_torque"]
    pulsed = load_spec(spec_file(tmp_path, "p", axes={}, scenario={
        **BASE["scenario"], "disturbances": [{"start": 0.5, "end": 0.55, "torque": [1.0, 0.1]}]}))
    c0 = pulsed.cases()[0]
    none, twice = run_case(pulsed, {**c0, "disturbance_scale": 0.0}), run_case(pulsed, {**c0, "disturbance_scale": 2.0})
    assert none["steady_state_error"] == pytest.approx(a["steady_state_error"], rel=1e-12)   # scale 0: no pulse
    assert twice["steady_state_error"] != none["steady_state_error"]


def test_an_in_process_lqg_case_grades_as_the_lqr_controller_node_in_lockstep(tmp_path):
    """The same case in process (control.lqg on core.simulator) and across processes (`evaluate` with the
    lqr_controller node over DDS): the runs agree to 1e-12 (test_ros_lqr_controller), so do their metrics."""
    doc = yaml.safe_load((ROOT / "config" / "spinup_beam.yaml").read_text())
    p = doc["/**"]["ros__parameters"]
    p["link1"]["damping_ratio"] = 0.01
    p["sensor_rate"] = p["publish_rate"]
    arm = tmp_path / "beam.yaml"
    arm.write_text(yaml.safe_dump(doc))
    common = {"config": str(arm), "scenario": {"target": [0.5], "duration": 3.0}, "axes": {},
              "maxima": {"settling_time": 2.8}}
    inp = spec_from_mapping({**common, "controller": {"in_process": "lqg", "move_time": 2.0}})
    node = spec_from_mapping({**common, "controller": {
        "command": f"{sys.executable} -m flexarm_ros.lqr_controller --ros-args -p config:={arm} "
                   "-p target:='{target}' -p move_time:=2.0"}})
    case = {"case": 0, "payload_mass": 0.2, "seed": 0}
    a = run_case(inp, case)
    b = run_case(node, case, out_dir=str(tmp_path / "node"))
    assert a["error"] == "" and b["error"] == "", (a["error"], b["error"])
    assert any((tmp_path / "node" / "cases" / "case_00000_try1").iterdir())  # the case's logs, where run_case says
    assert a["verdict"] == b["verdict"]
    for m in ("settling_time", "rise_time", "overshoot", "steady_state_error", "residual_tip_rms",
              "residual_tip_peak", "peak_root_moment", "peak_torque"):
        assert a[m] == pytest.approx(b[m], rel=1e-9, abs=1e-12), m


# ---------------------------------------------------------------- the table, the report, the search's scores
def _rows():
    """Four cases of BASE's axes as run_case writes them (out of order): two pass, one fails, one raised."""
    def row(case, payload, zeta, verdict, settling, **more):
        return {"case": case, "payload_mass": payload, "link1.damping_ratio": zeta, "seed": case,
                "settling_time": settling, "residual_tip_rms": 1e-6 * (case + 1), "peak_torque": 2.0 + case,
                "faults": 0.0, "verdict": verdict, "failed": "", "error": "", "attempts": 1, **more}
    return [row(2, 0.05, 0.004, "fail", 1.8, failed="settling_time 1.8 > 1.2"),
            row(0, 0.0, 0.003, "pass", 0.6), row(3, 0.05, 0.018, "error", None, error="Traceback …\nValueError: boom"),
            row(1, 0.0, 0.011, "pass", 0.9)]


def test_the_table_is_sorted_by_case_and_typed_column_by_column(tmp_path):
    """runner.write_table: results.csv in case order with "" for a missing value; results.parquet with each
    column's type: integers int64, numbers float64 (a missing one NaN), text string (a missing one null)."""
    import pyarrow.parquet as pq

    from flexarm_ros.sweep.runner import write_table

    rows = _rows()
    rows[0]["note"] = "late"  # a column only one row has
    csv_path, pq_path = write_table(tmp_path, rows)
    got = table(tmp_path)
    assert [r["case"] for r in got] == ["0", "1", "2", "3"] and got[3]["settling_time"] == ""
    assert [r["note"] for r in got] == ["", "", "late", ""]
    t = pq.read_table(pq_path)
    types = {f.name: str(f.type) for f in t.schema}
    assert types["case"] == "int64" and types["settling_time"] == "double" and types["verdict"] == "string"
    assert math.isnan(t.column("settling_time").to_pylist()[3]) and t.column("note").to_pylist() == [None, None, "late", None]
    assert t.column("payload_mass").to_pylist() == [0.0, 0.0, 0.05, 0.05]


def test_a_case_s_score_is_its_worst_ratio_to_a_threshold():
    """report.score: max over the maxima of value / limit and over the minima of limit / value; an error, a
    non-finite value over a limit, or a missing minimum is inf."""
    from flexarm_ros.sweep.report import score

    spec = spec_from_mapping({**BASE, "maxima": {"settling_time": 1.2, "peak_torque": 4.0},
                              "minima": {"residual_tip_rms": 1e-7}})
    rows = {r["case"]: r for r in _rows()}
    assert score(rows[0], spec) == pytest.approx(max(0.6 / 1.2, 2.0 / 4.0, 1e-7 / 1e-6))
    assert score(rows[2], spec) == pytest.approx(max(1.8 / 1.2, 4.0 / 4.0))
    assert score(rows[3], spec) == math.inf
    assert score({**rows[0], "settling_time": math.inf}, spec) == math.inf
    assert score({**rows[0], "residual_tip_rms": None}, spec) == math.inf
    zero = spec_from_mapping({**BASE, "maxima": {"faults": 0}})
    assert score(rows[0], zero) == 0.0 and score({**rows[0], "faults": 1.0}, zero) == math.inf


def test_the_report_counts_verdicts_bins_each_axis_and_lists_the_worst_first(tmp_path):
    from flexarm_ros.sweep.report import write_report

    spec = load_spec(spec_file(tmp_path, "s"))
    text = write_report(spec, _rows(), tmp_path)
    assert text == (tmp_path / "report.md").read_text()
    assert "4 cases: **2 pass (50.0 %)**, 1 fail, 1 error; thresholds: settling_time ≤ 1.2, faults ≤ 0" in text
    assert ("## payload_mass (grid)\n\n| value | cases | pass rate |\n|---|---|---|\n| 0.05 | 2 | 0.0 % |\n"
            "| 0 | 2 | 100.0 % |\n\n## link1.damping_ratio (uniform)\n") in text  # the grid axis: a row a value, as met
    section = text.split("## link1.damping_ratio (uniform)")[1].split("##")[0]
    quartiles = [line for line in section.splitlines() if " – " in line]
    assert len(quartiles) == 4 and quartiles[0].startswith("| 0.003 – ")  # the range axis: four quartile bins
    assert [line.split(" | ")[1] for line in quartiles] == ["1", "1", "1", "1"]  # each case in one bin
    worst = [line.split(" | ")[0] for line in text.split("## Worst cases")[1].splitlines() if line.startswith("| ")][1:]
    assert worst == ["| 3", "| 2", "| 1", "| 0"]  # the error, then 1.8 / 1.2, then the passes by their ratio
    assert "ValueError: boom" in text and f"--replay 3 --out {tmp_path / 'replay_00003'}" in text
    assert "\n| 2 | 0.05 | 0.004 | fail | settling_time 1.8 > 1.2 | `python -m flexarm_ros.sweep " in text
    assert (tmp_path / "robustness.png").stat().st_size > 10_000


def test_the_search_scores_gains_by_the_worst_case_and_writes_them_into_the_controller():
    from flexarm_ros.sweep.search import PENALTY, score, search_report, with_values

    rows = _rows()
    assert score([r for r in rows if r["verdict"] == "pass"], "settling_time") == 0.9
    assert score(rows, "settling_time") == PENALTY + 2  # a case that fails or raises: the penalty and their count
    assert score([{**rows[1], "settling_time": math.inf}], "settling_time") == PENALTY
    spec = spec_from_mapping({**BASE, "controller": {"in_process": "pd", "kp": [5.0, 0.5], "kd": [0.2, 0.02]}})
    tuned = with_values(spec, {"kp[1]": 0.7, "kd[0]": 0.3})
    assert tuned.controller["kp"] == [5.0, 0.7] and tuned.controller["kd"] == [0.3, 0.02]
    assert spec.controller["kp"] == [5.0, 0.5]  # a copy
    lqg = spec_from_mapping({**BASE, "controller": {"in_process": "lqg", "move_time": 2.0}})
    assert with_values(lqg, {"move_time": 1.5}).controller == {"in_process": "lqg", "move_time": 1.5}
    r = {"cases": 4, "objective": "settling_time", "best": {"kp[1]": 0.7}, "baseline": {"kp[1]": 0.5},
         "best_score": 0.9, "baseline_score": PENALTY + 1, "best_passed": 4, "baseline_passed": 3,
         "trials": [{"trial": 0, "kp[1]": 0.7, "score": 0.9, "passed": 4},
                    {"trial": 1, "kp[1]": 2.0, "score": PENALTY + 2, "passed": 2},
                    {"trial": 2, "kp[1]": 3.0, "score": PENALTY, "passed": 4}]}  # all pass, one never settles
    text = search_report(r)
    assert "| gains | kp[1] | worst settling_time |" in text
    assert "| the file's (baseline) | 0.5 | 3 of 4 pass |" in text and "| the best found | 0.7 | 0.9 (all 4 pass) |" in text
    assert "**beat the file's gains**" in text and "| 1 | 2 | fails | 2 |" in text and "| 2 | 3 | fails | 4 |" in text
    assert "did not beat" in search_report({**r, "best_score": PENALTY + 1})
    assert "| the file's (baseline) | 0.5 | 4 of 4 pass |" in search_report({**r, "baseline_score": PENALTY,
                                                                             "baseline_passed": 4})
    assert "| trial | kp[1] | score | cases passed |\n|---|---|---|---|\n" in text


def test_the_search_logs_every_trial_and_keeps_the_best_of_them(tmp_path, monkeypatch, capsys):
    """search() in process, its cases run here instead of as Ray tasks (run_cases: tested on Ray above): the
    baseline first, then each seeded trial logged as it ends (trials.jsonl), the best the lowest score, the
    report and search.json written, the progress shown when asked."""
    import ray

    from flexarm_ros.sweep import search as s

    spec = load_spec(spec_file(tmp_path, "s", axes={"payload_mass": {"grid": [0.0]}}, samples=1,
                               search={"parameters": {"kp[0]": [1.0, 50.0]}, "objective": "settling_time", "trials": 3}))
    runs = []
    monkeypatch.setattr(s, "run_cases", lambda sp: runs.append(sp.controller["kp"][0]) or
                        [run_case(sp, c) for c in sp.cases()])
    monkeypatch.setattr(ray, "is_initialized", lambda: True)  # Ray "running": search() starts none
    res = s.search(spec, tmp_path / "out", progress=True)
    assert runs[0] == 5.0 and len(runs) == 4 and re.search(r"(^|\r)search: ", capsys.readouterr().err)
    logged = [json.loads(line) for line in (tmp_path / "out" / "trials.jsonl").read_text().splitlines()]
    assert logged == res["trials"] and [t["trial"] for t in logged] == [0, 1, 2]
    assert [t["kp[0]"] for t in logged] == runs[1:] and all(1.0 <= k <= 50.0 for k in runs[1:])
    best = min(logged, key=lambda t: t["score"])
    assert res["best"] == {"kp[0]": best["kp[0]"]} and res["best_score"] == best["score"]
    assert res["baseline"] == {"kp[0]": 5.0} and res["cases"] == 1
    assert json.loads((tmp_path / "out" / "search.json").read_text())["best_score"] == res["best_score"]
    assert (tmp_path / "out" / "search.md").read_text() == s.search_report(res)
    assert s.search(spec, tmp_path / "out", progress=False)["trials"] == res["trials"]  # again, into the same folder


def test_a_replay_runs_one_case_alone_and_writes_its_bag_plot_and_metrics(tmp_path, capsys, monkeypatch):
    """sweep --replay in process: the case's row again, its bag, plot and metrics.json; a case the file has
    not is refused naming the range."""
    from flexarm_ros.sweep import cli

    spec = load_spec(spec_file(tmp_path, "s"))
    rc = cli.replay(spec, 1, tmp_path / "r")
    saved = json.loads((tmp_path / "r" / "metrics.json").read_text())
    row = run_case(spec, spec.cases()[1])
    assert rc == (0 if row["verdict"] == "pass" else 1) and saved["case"] == spec.cases()[1]
    assert saved["metrics"]["settling_time"] == row["settling_time"] or (row["settling_time"] == math.inf)
    assert (tmp_path / "r" / "run.png").stat().st_size > 10_000 and any((tmp_path / "r" / "bag").iterdir())
    out = capsys.readouterr().out
    assert out.startswith("case 1: payload_mass = 0.0, link1.damping_ratio = ") and "case = " not in out
    assert ("\nPASS\n" in out) == (rc == 0) and ("\nFAIL: " + row["failed"] + "\n" in out) == (rc == 1)
    titles = []
    from flexarm_ros.runs import plots

    monkeypatch.setattr(plots, "plot_run", lambda cols, data, path, title, **kw: titles.append(title))
    strict = load_spec(spec_file(tmp_path, "strict", maxima={"settling_time": 0.01}))
    assert cli.replay(strict, 1, tmp_path / "f") == 1
    assert "\nFAIL: settling_time " in capsys.readouterr().out
    zeta = strict.cases()[1]["link1.damping_ratio"]
    assert titles == [f"sweep case 1: payload_mass = 0, link1.damping_ratio = {zeta:.4g}, seed = {strict.cases()[1]['seed']}"]
    assert cli.replay(spec, 8, tmp_path / "x") == 2 and "no case 8 (0 … 7)" in capsys.readouterr().err


def test_a_sweep_file_s_config_is_found_beside_it_and_its_source_kept(tmp_path):
    import shutil

    shutil.copy(ROOT / "config" / "thick_arm.yaml", tmp_path / "my_arm.yaml")
    path = spec_file(tmp_path, "s", config="my_arm.yaml", cases_per_task=1)
    spec = load_spec(path)
    assert spec.source == path and spec.cases_per_task == 1 and spec.config == str(tmp_path / "my_arm.yaml")


def test_a_case_that_raises_is_a_row_with_its_error(tmp_path):
    spec = load_spec(spec_file(tmp_path, "broken", controller={"in_process": "pd", "kp": [5.0, 1.0, 1.0],
                                                               "kd": [0.2, 0.02]}))
    row = run_case(spec, spec.cases()[0], attempt=2)
    assert row["verdict"] == "error" and row["attempts"] == 2 and "controller.kp: need 2 gains" in row["error"]
    assert row["failed"] == "" and set(row) >= {"failed", "host", "wall_s"}
    assert math.isnan(row["settling_time"]) and row["wall_s"] >= 0


def test_the_sweep_command_hands_its_options_to_the_sweep_and_exits_by_the_verdicts(tmp_path, monkeypatch, capsys):
    """cli.main in process, the sweep itself stood in for (its Ray runs are tested above): --address, --num-cpus
    and --quiet reach run_sweep and search; the report is written; exit 0 only when every case ran and passed.
    --replay of a case the file has not: 2. --isolate on where no namespace can be made: 2, saying why."""
    from flexarm_ros.harness import netns
    from flexarm_ros.sweep import cli, runner, search

    path = spec_file(tmp_path, "s")
    n = len(load_spec(path).cases())
    calls = []

    def fake_sweep(spec, out, address=None, num_cpus=None, progress=True):
        calls.append((address, num_cpus, progress))
        Path(out).mkdir(parents=True, exist_ok=True)
        return [{**r, "case": k} for k, r in enumerate([_rows()[1]] * n)]

    monkeypatch.setattr(runner, "run_sweep", fake_sweep)
    args = [path, "--out", str(tmp_path / "o"), "--isolate", "off", "--address", "auto", "--num-cpus", "3", "--quiet"]
    assert cli.main(args) == 0 and calls == [("auto", 3, False)]
    assert (tmp_path / "o" / "report.md").is_file() and f"{n} cases: **{n} pass" in capsys.readouterr().out
    monkeypatch.setattr(runner, "run_sweep", lambda *a, **k: [{**_rows()[1], "case": 0}])
    assert cli.main(args) == 1  # a case missing
    found = []
    monkeypatch.setattr(search, "search", lambda spec, out, address=None, num_cpus=None, progress=True: (
        found.append((address, num_cpus, progress)), (tmp_path / "o" / "search.md").write_text("# s\n"),
        {"best_score": 0.5})[-1])
    with_search = spec_file(tmp_path, "t", search={"parameters": {"kp[0]": [1.0, 50.0]}})
    assert cli.main([with_search, *args[1:], "--search"]) == 0 and found == [("auto", 3, False)]
    assert cli.replay(load_spec(path), n, tmp_path / "r") == 2 and f"no case {n}" in capsys.readouterr().err
    monkeypatch.setattr(netns, "loopback_command", lambda cmd: None)
    monkeypatch.setattr(netns, "only_loopback", lambda: False)
    assert cli._isolate("on", None, [path]) == 2 and "--isolate on: cannot make" in capsys.readouterr().err
    assert cli._isolate("auto", None, [path]) is None
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    help_text = capsys.readouterr().out
    assert help_text.startswith("usage: sweep [-h]")
    assert ("--address ADDRESS an existing Ray cluster (auto, or HOST:PORT); default: a local one --num-cpus"
            in " ".join(help_text.split()))  # the help as written, whatever the terminal's width
    assert "file sweep YAML (see config/sweep_example.yaml)" in " ".join(help_text.split())
    assert "--num-cpus NUM_CPUS CPUs of the local cluster (default: every core)" in " ".join(help_text.split())
    assert ("--isolate {auto,on,off} run inside a loopback-only network namespace (auto: for a local cluster, where "
            "possible)" in " ".join(help_text.split()))


# ---------------------------------------------------------------- on Ray
def test_a_local_sweep_on_ray_equals_its_cases_run_alone_retries_errors_and_timeouts_and_resumes(on_ray):
    folder, res = on_ray
    out = folder / "out"
    rows = table(out / "base")
    direct = direct_rows(folder / "base.yaml")
    assert len(rows) == len(direct) == 8
    for r, d in zip(rows, direct):
        same(r, d)
    assert {r["verdict"] for r in rows} <= {"pass", "fail"}
    import pyarrow.parquet as pq

    pt = pq.read_table(out / "base" / "results.parquet").to_pylist()
    for r, p in zip(rows, pt):
        same(r, {k: ("" if v is None else v) for k, v in p.items()})
    for r in table(out / "broken"):   # a case that raises: recorded with its message, tried twice
        assert r["verdict"] == "error" and r["attempts"] == "2" and "controller.kp: need 2 gains" in r["error"]
    for r in table(out / "slow"):     # a case past its timeout: cancelled, tried twice, recorded
        assert r["verdict"] == "error" and r["attempts"] == "2" and "timeout" in r["error"]
    # resumable: a journal that lost its last three rows (a crash) runs only those again
    before, after = res["journal_lines"]
    assert before == after == 8
    for r, d in zip(table(out / "resumed"), direct):
        same(r, d)


def test_a_sweep_on_a_three_node_cluster_runs_on_several_and_equals_the_local_table(on_ray):
    folder, res = on_ray
    rows = table(folder / "out" / "multi")
    assert len(res["nodes"]) == 3
    assert {r["node"] for r in rows} <= set(res["nodes"]) and len({r["node"] for r in rows}) >= 2
    for r, d in zip(rows, direct_rows(folder / "multi.yaml")):
        same(r, d)


def test_a_node_killed_mid_sweep_costs_only_its_cases_which_run_elsewhere(on_ray):
    folder, res = on_ray
    rows = table(folder / "out" / "kill")
    assert res["removed"] in res["nodes"]
    assert res["finished_before"] < 12, "the node was removed after the sweep ended"
    assert sorted(int(r["case"]) for r in rows) == list(range(12))
    assert {r["verdict"] for r in rows} <= {"pass", "fail"}, [r["error"] for r in rows if r["error"]]
    assert len(read_journal(folder / "out" / "kill")) == 12


def test_the_readme_sweep_runs_reports_and_replays_its_worst_case(tmp_path):
    """The README's command as written (it isolates itself), then the report's first replay command."""
    out = tmp_path / "sweep_out"
    r = subprocess.run([sys.executable, "-m", "flexarm_ros.sweep", "config/sweep_example.yaml", "--out", str(out),
                        "--quiet"], capture_output=True, text=True, cwd=ROOT, timeout=1800)
    assert r.returncode in (0, 1), r.stderr[-3000:]
    rows = table(out)
    assert len(rows) == len(load_spec(str(ROOT / "config" / "sweep_example.yaml")).cases())
    assert r.returncode == (0 if all(x["verdict"] == "pass" for x in rows) else 1)
    report = (out / "report.md").read_text()
    assert (out / "robustness.png").stat().st_size > 10_000
    n_pass = sum(x["verdict"] == "pass" for x in rows)
    assert f"**{n_pass} pass" in report
    replay = next(line for line in report.splitlines() if "--replay" in line).split("`")[1]
    argv = replay.split()
    assert argv[:3] == ["python", "-m", "flexarm_ros.sweep"]
    rr = subprocess.run([sys.executable, *argv[1:]], capture_output=True, text=True, cwd=ROOT, timeout=600)
    case = int(argv[argv.index("--replay") + 1])
    row = next(x for x in rows if int(x["case"]) == case)
    assert rr.returncode == (0 if row["verdict"] == "pass" else 1), rr.stderr
    replay_out = out / f"replay_{case:05d}"
    assert argv[argv.index("--out") + 1] == str(replay_out)
    metrics = json.loads((replay_out / "metrics.json").read_text())["metrics"]
    for m in ("settling_time", "residual_tip_rms", "peak_torque"):   # the replay is the case, bit for bit
        assert (metrics[m] is None and row[m] == "inf") or float(row[m]) == metrics[m], m
    assert (replay_out / "bag").is_dir() and (replay_out / "run.png").is_file()


def test_the_loopback_namespace_has_only_loopback():
    """harness.netns: a command run through loopback_command sees lo alone (asked of the kernel)."""
    cmd = loopback_command([sys.executable, "-c", "from flexarm_ros.harness.netns import only_loopback; "
                            "import socket; print(only_loopback(), [n for _, n in socket.if_nameindex()])"])
    assert cmd is not None
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert r.returncode == 0 and r.stdout.split()[0] == "True", (r.stdout, r.stderr)


def test_a_gain_search_finds_gains_that_beat_the_recipes(on_ray):
    """The recipe's PD gains do not settle a 0.1 kg payload in 5 s; ten seeded TPE trials on Ray find gains
    that settle both the bare arm and the payload (the search is deterministic: seeded sampler, in-process
    runs). The best is then checked alone, in this process, without Ray."""
    from flexarm_ros.sweep.search import PENALTY, score, with_values

    folder, res = on_ray
    res = res["search"]
    assert res["baseline_score"] >= PENALTY and res["baseline_passed"] == 1
    assert res["best_score"] < PENALTY and res["best_passed"] == 2
    spec = with_values(load_spec(str(folder / "search.yaml")), res["best"])
    rows = [run_case(spec, c) for c in spec.cases()]
    assert score(rows, "settling_time") == res["best_score"]
    assert "beat the file's gains" in (folder / "out" / "search" / "search.md").read_text()


def test_a_search_block_is_checked_naming_the_key(tmp_path):
    with pytest.raises(ConfigError, match=r"^timeout: must be > 0 s and cases_per_task >= 1$"):
        spec_from_mapping({**BASE, "cases_per_task": 0})
    base = {**BASE, "search": {"parameters": {"kp[2]": [1.0, 2.0]}}}
    with pytest.raises(ConfigError, match=r"search.parameters.kp\[2\]: controller.kp has no element 2"):
        spec_from_mapping(base)
    with pytest.raises(ConfigError, match="^search.parameters: name at least one controller value to search"):
        spec_from_mapping({**BASE, "search": {"parameters": {}}})
    with pytest.raises(ConfigError, match="search.parameters.gain: not a key of the controller"):
        spec_from_mapping({**BASE, "search": {"parameters": {"gain": [1.0, 2.0]}}})
    with pytest.raises(ConfigError, match="search.objective: unknown metric"):
        spec_from_mapping({**BASE, "search": {"parameters": {"kp[0]": [1.0, 2.0]}, "objective": "speed"}})


def _interruptible():
    """In the child before exec: SIGINT back to its default. A test run started in the background of a
    non-interactive shell (`cmd &`, as CI scripts may) has SIGINT ignored, which a child inherits and
    Python then leaves ignored: the sweep would not see the Ctrl-C and would run to its end."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_stops_a_sweep_cleanly_and_keeps_what_finished(tmp_path):
    """SIGINT to the sweep command's process group (what Ctrl-C in a terminal sends), once some cases are in
    the journal: exit 130, the finished rows in results.csv, no traceback; a rerun finishes the rest."""
    import os
    import signal
    import time

    path = spec_file(tmp_path, "long", cases_per_task=1, samples=10, scenario={**BASE["scenario"], "duration": 4.0})
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "flexarm_ros.sweep", path, "--out", str(out), "--quiet"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=_interruptible)
    try:
        while len(read_journal(out)) < 2 and proc.poll() is None:   # waits for the event, whatever the speed
            time.sleep(0.1)
        assert proc.poll() is None, proc.communicate()[1][-3000:]
        os.killpg(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    finished = read_journal(out)
    assert proc.returncode == 130 and "interrupted" in stderr and "Traceback" not in stderr, stderr[-3000:]
    rows = table(out)
    assert 2 <= len(rows) == len(finished) < 20
    r = subprocess.run([sys.executable, "-m", "flexarm_ros.sweep", path, "--out", str(out), "--quiet"],
                       cwd=ROOT, capture_output=True, text=True, timeout=1800)
    assert r.returncode in (0, 1), r.stderr[-3000:]
    assert sorted(int(x["case"]) for x in table(out)) == list(range(20))


# ---------------------------------------------------------------- the driver, without Ray
class _Ref:
    def __init__(self, batch, attempt, rows, lost, hung):
        self.batch, self.attempt, self.rows, self.lost, self.hung = batch, attempt, rows, lost, hung


class _FakeRay:
    """The calls run_sweep makes of the ray module, in this process, on a clock of its own: a task runs when
    it is submitted (its rows from `outcome(case, attempt)`); `lost` cases' first task dies as a lost worker,
    `hung` cases' tasks never return (the driver must cancel them), `late` cases' first task returns but
    only after the clock passed the task's deadline. Records what was launched, cancelled and at most in
    flight."""

    def __init__(self, clock, cpus=2, lost=(), hung=(), late=(), started=False):
        self.clock, self.cpus, self.lost, self.hung, self.late = clock, cpus, set(lost), set(hung), set(late)
        self.initialized, self.inits, self.shutdowns = started, 0, 0
        self.launched, self.cancelled, self.most_in_flight, self.in_flight, self.waits = [], [], 0, set(), []

    # the module's functions
    def is_initialized(self):
        return self.initialized

    def init(self, **kw):
        self.initialized, self.inits, self.init_kw = True, self.inits + 1, kw

    def shutdown(self):
        self.initialized, self.shutdowns = False, self.shutdowns + 1

    def cluster_resources(self):
        return {"CPU": float(self.cpus)}

    def get_runtime_context(self):
        import types

        return types.SimpleNamespace(get_node_id=lambda: "node-a")

    def remote(self, **options):
        self.options = options
        fake = self

        class _Task:
            @staticmethod
            def remote(spec, batch, out_dir, attempt):
                cases = [c["case"] for c in batch]
                fake.launched.append((cases, attempt))
                first = attempt == 1
                ref = _Ref(cases, attempt, None, first and bool(fake.lost & set(cases)),
                           bool(fake.hung & set(cases)))
                if not ref.lost and not ref.hung:
                    ref.rows = fn(spec, batch, out_dir, attempt)
                    if first and fake.late & set(cases):
                        ref.late = True
                fake.in_flight.add(ref)
                fake.most_in_flight = max(fake.most_in_flight, len(fake.in_flight))
                return ref

        fn = None

        def wrap(f):
            nonlocal fn
            fn = f
            return _Task

        return wrap

    def wait(self, refs, num_returns=1, timeout=None):
        self.waits.append(timeout)
        ready = [r for r in refs if not r.hung][:num_returns]
        if not ready:
            self.clock.now += timeout + 1e-3  # nothing returns: the wait runs out (and time moves on)
        for r in ready:
            if getattr(r, "late", False):
                self.clock.now += 1e6  # it returned, long after its deadline
            self.in_flight.discard(r)
        return ready, [r for r in refs if r not in ready]

    def get(self, ref):
        if isinstance(ref, list):
            return [self.get(r) for r in ref]
        if ref.lost:
            raise RuntimeError("The worker died unexpectedly while executing this task")
        return ref.rows

    def cancel(self, ref, force=False):
        assert force
        self.cancelled.append(ref.batch)
        self.in_flight.discard(ref)


def _fake_sweep(monkeypatch, tmp_path, n=7, per=3, timeout=5.0, outcome=None, address=None, **ray_kw):
    """run_sweep on the fake Ray, with cases whose rows come from outcome(case, attempt) → verdict (default:
    pass); (rows, fake ray, the spec, the batches run_batch was handed)."""
    import types

    from flexarm_ros.sweep import runner

    clock = types.SimpleNamespace(now=0.0)
    fake = _FakeRay(clock, **ray_kw)
    monkeypatch.setitem(sys.modules, "ray", fake)
    monkeypatch.setattr(runner, "time", types.SimpleNamespace(monotonic=lambda: clock.now))
    handed = []

    def run_batch(spec, cases, out_dir, attempt):
        assert Path(out_dir).parent == tmp_path  # each task writes its cases' logs under the sweep's folder
        handed.append(([c["case"] for c in cases], attempt))
        verdicts = [(outcome or (lambda c, a: "pass"))(c["case"], attempt) for c in cases]
        return [{**c, "verdict": v, "attempts": attempt, "failed": "", "error": "boom" if v == "error" else ""}
                for c, v in zip(cases, verdicts)]

    monkeypatch.setattr(runner, "run_batch", run_batch)
    spec = types.SimpleNamespace(cases=lambda: [{"case": k, "payload_mass": 0.01 * k} for k in range(n)],
                                 in_process=True, cases_per_task=per, timeout=timeout, source="s.yaml")
    rows = runner.run_sweep(spec, tmp_path / "out", address=address, progress=False)
    return rows, fake, spec, handed


def test_the_sweep_driver_batches_retries_each_failure_alone_once_and_journals_every_row(tmp_path, monkeypatch):
    """Without Ray (a stand-in of its calls): cases in batches of cases_per_task, no more tasks in flight than
    CPUs; an error row, a lost task and a task past its timeout each retried alone, once (attempt 2); a hung
    task cancelled; every row journaled and in the table; Ray started and shut down here."""
    outcome = lambda c, a: "error" if c == 1 or (c == 2 and a == 1) else "fail" if c == 6 else "pass"  # noqa: E731
    rows, fake, spec, handed = _fake_sweep(monkeypatch, tmp_path, n=8, per=3, outcome=outcome,
                                           lost={3}, hung={7}, late={4})
    out = tmp_path / "out"
    by = {r["case"]: r for r in rows}
    assert [r["case"] for r in rows] == list(range(8))
    assert fake.inits == 1 and fake.shutdowns == 1 and not fake.initialized
    assert fake.init_kw == {"num_cpus": None, "_node_ip_address": "127.0.0.1", "include_dashboard": False,
                            "log_to_driver": False, "ignore_reinit_error": True}
    assert fake.options == {"num_cpus": 1, "max_retries": 1, "retry_exceptions": False}
    assert fake.most_in_flight <= 2
    assert fake.launched[:2] == [([0, 1, 2], 1), ([3, 4, 5], 1)] and ([6, 7], 1) in fake.launched
    assert fake.launched.index(([1], 2)) < fake.launched.index(([6, 7], 1))  # retries first
    # the retries: one case a task, attempt 2, each once
    retried = sorted(c for cases, a in fake.launched if a == 2 for c in cases)
    assert retried == [1, 2, 3, 4, 5, 6, 7] and all(len(cases) == 1 for cases, a in fake.launched if a == 2)
    # (0: passed first time; 1: an error twice; 2: an error, then passed; 3, 5: their task lost, then passed;
    # 4: past its timeout, then passed; 6: fail in a hung task's batch; 7: hung twice)
    assert by[0]["verdict"] == "pass" and by[0]["attempts"] == 1
    assert by[1]["verdict"] == "error" and by[1]["attempts"] == 2 and by[1]["error"] == "boom"
    assert by[2]["verdict"] == "pass" and by[2]["attempts"] == 2
    assert by[3]["verdict"] == by[5]["verdict"] == "pass" and by[3]["attempts"] == 2
    assert by[4]["verdict"] == "pass" and by[4]["attempts"] == 2
    assert by[6]["verdict"] == "fail" and by[6]["attempts"] == 2
    assert by[7] == {"case": 7, "payload_mass": 0.07, "verdict": "error", "error": "timeout: over 5 s per case",
                     "attempts": 2, "failed": ""}
    assert sorted(map(sorted, fake.cancelled)) == [[6, 7], [7]]
    assert min(fake.waits) < 1.0  # a wait ends at the nearest deadline (not a whole second later)
    assert all(r["node"] == "node-a" for r in rows if r["case"] != 7)
    # the journal: every row as recorded, the last one per case wins; the table from it
    lines = [json.loads(x) for x in (out / "journal.jsonl").read_text().splitlines()]
    assert sorted(r["case"] for r in lines) == list(range(8)) and read_journal(out) == by
    assert [int(r["case"]) for r in table(out)] == list(range(8))
    assert json.loads((out / "sweep.json").read_text()) == {"source": "s.yaml", "cases": 8}


def test_a_lost_retry_and_a_late_retry_are_recorded_as_errors_naming_why(tmp_path, monkeypatch):
    rows, fake, _, _ = _fake_sweep(monkeypatch, tmp_path, n=2, per=1, timeout=2.0, cpus=1, lost={0}, late={1})
    assert [r["verdict"] for r in rows] == ["pass", "pass"]  # a second attempt that returns in time: kept
    from flexarm_ros.sweep import runner

    fake2 = _FakeRay(fake.clock, cpus=1)
    fake2.get = lambda ref: (_ for _ in ()).throw(RuntimeError("node died"))  # every task lost, retries too
    monkeypatch.setitem(sys.modules, "ray", fake2)
    spec = type("S", (), {"cases": lambda self: [{"case": 0}], "in_process": False, "cases_per_task": 9,
                          "timeout": 2.0, "source": ""})()
    rows = runner.run_sweep(spec, tmp_path / "lost", progress=False)
    assert rows == [{"case": 0, "verdict": "error", "error": "task lost: RuntimeError: node died", "attempts": 2,
                     "failed": ""}]
    assert fake2.launched == [([0], 1), ([0], 2)] and fake2.most_in_flight == 1


def test_a_rerun_skips_finished_cases_and_a_caller_s_ray_stays_up(tmp_path, monkeypatch):
    """A case with a verdict (pass / fail) is not run again; an error row is. A caller's Ray (initialised
    before) is neither started nor shut down."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "journal.jsonl").write_text("".join(json.dumps(r) + "\n" for r in (
        {"case": 0, "verdict": "pass", "attempts": 1}, {"case": 1, "verdict": "fail", "attempts": 1},
        {"case": 2, "verdict": "error", "attempts": 2})) + '{"case": 3, "verd')  # a line cut by a crash
    rows, fake, _, handed = _fake_sweep(monkeypatch, tmp_path, n=4, per=8, started=True)
    assert handed == [([2, 3], 1)]
    assert [r["verdict"] for r in rows] == ["pass", "fail", "pass", "pass"] and rows[0] == {"case": 0, "verdict": "pass",
                                                                                          "attempts": 1}
    assert fake.inits == 0 and fake.shutdowns == 0 and fake.initialized


def test_the_robustness_figure_draws_every_metric_against_every_axis_with_its_threshold(tmp_path, monkeypatch):
    """report._figure: a panel per (drawn metric, axis) — the thresholded metrics (faults aside) and DRAWN —
    each case a point coloured by its verdict at (its axis value, its metric), a case never settled (inf) a
    triangle at the top, each threshold a dashed line, a metric over more than two decades on a log scale;
    units on the left, axis names below, the file and case count in the title."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from flexarm_ros.sweep.report import _figure

    figures = []
    monkeypatch.setattr(plt, "close", figures.append)
    spec = load_spec(spec_file(tmp_path, "s", maxima={"settling_time": 1.2, "peak_torque": 4.0, "faults": 0}))
    rows = _rows()
    rows[1]["settling_time"] = math.inf  # case 0 passes ... but is drawn never settled, to see the triangle
    _figure(spec, rows, tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 10_000
    (fig,) = figures
    grid = np.array(fig.axes).reshape(3, 2)  # settling_time, peak_torque, residual_tip_rms × the two axes
    assert [a.get_ylabel() for a in grid[:, 0]] == ["settling_time\n[s]", "peak_torque\n[N m]", "residual_tip_rms\n[m]"]
    assert [a.get_xlabel() for a in grid[-1]] == ["payload_mass", "link1.damping_ratio"]
    assert all(a.get_xlabel() == "" for a in grid[:-1].ravel()) and all(a.get_ylabel() == "" for a in grid[:, 1])
    assert fig._suptitle.get_text() == "s.yaml: 4 cases, every metric against every swept parameter (dashed: its threshold)"
    by_verdict = lambda ax: {ln.get_label(): ln for ln in ax.get_lines() if not ln.get_label().startswith("_")}  # noqa: E731
    settle = by_verdict(grid[0, 1])
    assert set(settle) == {"pass", "fail", "error", "pass: never (inf)"}
    assert len(settle["error"].get_xdata()) == 0  # the error has no settling time: no point
    assert settle["pass"].get_color() == "tab:green" and settle["fail"].get_color() == "tab:red"
    assert list(settle["pass"].get_xdata()) == [0.011] and list(settle["pass"].get_ydata()) == [0.9]
    assert list(settle["fail"].get_ydata()) == [1.8] and settle["pass"].get_marker() == "o"
    never = settle["pass: never (inf)"]
    assert never.get_marker() == "^" and list(never.get_xdata()) == [0.003]
    assert list(never.get_ydata()) == [pytest.approx(1.8 * 1.3)]  # at the top: 1.3 × the largest value drawn
    dashed = [ln for ln in grid[0, 0].get_lines() if ln.get_linestyle() == "--"]
    assert len(dashed) == 1 and list(dashed[0].get_ydata()) == [1.2, 1.2] and dashed[0].get_linewidth() == 0.8
    torque = by_verdict(grid[1, 0])
    assert set(torque) == {"pass", "fail", "error"} and torque["error"].get_color() == "black"
    assert torque["error"].get_marker() == "x" and list(torque["error"].get_ydata()) == [5.0]
    assert grid[1, 0].get_yscale() == "linear" and grid[2, 0].get_yscale() == "linear"  # 1e-6 … 4e-6: no decades
    assert [t.get_text() for t in grid[0, 0].get_legend().get_texts()] == ["fail", "error", "pass", "pass: never (inf)"]
    rows[0]["residual_tip_rms"] = 1.0  # now 1e-6 … 1 m: a log scale
    figures.clear()
    _figure(spec, rows, tmp_path / "g.png")
    assert np.array(figures[0].axes).reshape(3, 2)[2, 0].get_yscale() == "log"
    figures.clear()
    _figure(spec, [], tmp_path / "none.png")  # no rows: no figure
    assert not figures and not (tmp_path / "none.png").exists()


def test_a_case_that_misses_a_threshold_is_a_fail_row_naming_it(tmp_path):
    spec = load_spec(spec_file(tmp_path, "strict", maxima={"settling_time": 0.01, "faults": 0},
                               axes={"payload_mass": {"grid": [0.0]}}))
    row = run_case(spec, spec.cases()[0])
    assert row["verdict"] == "fail" and row["failed"].startswith("settling_time ") and row["error"] == ""
    loose = load_spec(spec_file(tmp_path, "loose", maxima={"faults": 0}, axes={"payload_mass": {"grid": [0.0]}}))
    row = run_case(loose, loose.cases()[0])
    assert row["verdict"] == "pass" and row["failed"] == "" and row["faults"] == 0.0


def test_a_command_case_is_evaluate_s_run_of_the_case_s_scenario_and_sim_parameters(tmp_path, monkeypatch):
    """run_across_processes, `evaluate` stood in for (its lockstep runs are test_evaluate's): the scenario with
    the case's disturbance scale, the sim parameters with the case's values over the scenario's own, the
    file's command, config, thresholds and timeout; run_case makes its row from what evaluate returns, in
    <out>/cases/case_NNNNN_tryA."""
    import types

    from flexarm_ros.ros import evaluation

    seen = {}

    def evaluate(sc, command, config, out, maxima, minima, start_timeout):
        seen.update(sc=sc, command=command, config=config, out=out, maxima=maxima, minima=minima,
                    start_timeout=start_timeout)
        return types.SimpleNamespace(metrics={"settling_time": 0.7, "faults": 0}, failed=["overshoot 9 > 1"])

    monkeypatch.setattr(evaluation, "evaluate", evaluate)
    scenario = {**BASE["scenario"], "sim_params": {"dt": 0.0005, "payload_mass": 9.0},
                "disturbances": [{"start": 0.5, "end": 0.6, "torque": [1.0, 2.0]}]}
    spec = load_spec(spec_file(tmp_path, "cmd", controller={"command": "my_controller --fast"}, scenario=scenario,
                               axes={"payload_mass": {"grid": [0.05]}, "disturbance_scale": {"grid": [3.0]}},
                               minima={"rise_time": 0.01}, timeout=42))
    row = run_case(spec, spec.cases()[0], str(tmp_path / "o"), attempt=2)
    assert row["verdict"] == "fail" and row["failed"] == "overshoot 9 > 1" and row["settling_time"] == 0.7
    assert seen["command"] == "my_controller --fast" and seen["config"] == spec.config
    assert seen["out"] == tmp_path / "o" / "cases" / "case_00000_try2"
    assert seen["maxima"] == spec.maxima and seen["minima"] == {"rise_time": 0.01} and seen["start_timeout"] == 42
    assert seen["sc"].sim_params == {"dt": 0.0005, "payload_mass": 0.05, "seed": spec.cases()[0]["seed"]}
    assert seen["sc"].disturbances[0]["torque"] == [3.0, 6.0]


def test_an_in_process_lqg_is_designed_on_the_nominal_arm_and_a_pd_on_none(tmp_path, monkeypatch):
    from dataclasses import replace

    from flexarm_ros.control import registry
    from flexarm_ros.sweep import cases

    got = []
    monkeypatch.setattr(registry, "factory", lambda spec, ctx: (got.append((spec, ctx)), lambda: "law")[-1])
    for kind in ("pd", "lqg"):
        spec = load_spec(spec_file(tmp_path, kind, controller={"in_process": kind, "kp": [5.0, 0.5], "kd": [0.2, 0.02]}
                                   if kind == "pd" else {"in_process": "lqg"}))
        scenario = replace(spec.scenario, sim_params={"payload_mass": 0.3})  # the case's scenario, not the file's
        assert cases.in_process_controller(spec, 0.002, [3.0, 1.0], scenario) == "law"
    (pd_spec, pd_ctx), (lqg_spec, lqg_ctx) = got
    assert pd_ctx.arm is None and pd_spec["in_process"] == "pd" and pd_ctx.period == 0.002
    assert lqg_ctx.arm is not None and lqg_ctx.arm.values["payload_mass"] == 0.3  # the scenario's, no axis value
    assert list(lqg_ctx.target) == [0.6, -0.8] and list(lqg_ctx.effort_limit) == [3.0, 1.0]


def test_the_sweep_command_isolates_a_local_cluster_and_reports_what_it_needs(tmp_path, monkeypatch, capsys):
    """cli._isolate: off, already on loopback, or joining a cluster (auto): as is; else the same command
    again, `--isolate off`, inside the namespace, its exit code returned. cli.main: the extras it needs,
    named; --replay hands the file's spec on; the table's paths printed; sys.argv by default."""
    from flexarm_ros.harness import netns
    from flexarm_ros.sweep import cli, runner

    asked, ran = [], []
    monkeypatch.setattr(netns, "loopback_command", lambda cmd: (asked.append(cmd), ["ns", *cmd])[-1])
    monkeypatch.setattr(netns, "only_loopback", lambda: False)
    import subprocess

    monkeypatch.setattr(subprocess, "Popen", lambda cmd: (ran.append(cmd), type("P", (), {"wait": lambda self: 7})())[-1])
    assert cli._isolate("off", None, ["f.yaml"]) is None and cli._isolate("auto", "auto", ["f.yaml"]) is None
    assert not asked
    assert cli._isolate("on", "auto", ["f.yaml", "--out", "o"]) == 7
    assert asked == [[sys.executable, "-m", "flexarm_ros.sweep", "f.yaml", "--out", "o", "--isolate", "off"]]
    assert ran == [["ns", *asked[0]]] and "sweep: running inside a loopback-only network namespace" in capsys.readouterr().err
    assert cli._isolate("auto", None, ["f.yaml"]) == 7
    monkeypatch.setattr(netns, "only_loopback", lambda: True)
    assert cli._isolate("on", None, ["f.yaml"]) is None and len(ran) == 2
    path = spec_file(tmp_path, "s")
    replayed = []
    monkeypatch.setattr(cli, "replay", lambda spec, case, out: (replayed.append((spec.source, case, out)), 5)[-1])
    assert cli.main([path, "--replay", "1", "--out", str(tmp_path / "r")]) == 5
    assert replayed == [(path, 1, tmp_path / "r")]
    monkeypatch.setattr(runner, "run_sweep", lambda spec, out, **kw: (Path(out).mkdir(exist_ok=True),
                                                                      [{**_rows()[1], "case": k} for k in range(8)])[-1])
    monkeypatch.setattr(sys, "argv", ["sweep", path, "--out", str(tmp_path / "o"), "--isolate", "off"])
    assert cli.main() == 0
    assert capsys.readouterr().out.endswith(f"table: {tmp_path}/o/results.csv, {tmp_path}/o/results.parquet; "
                                            f"figure: {tmp_path}/o/robustness.png\n")
    assert cli.main([path, "--isolate", "on", "--out", str(tmp_path / "o")]) == 0  # "on" is a choice
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda m: None if m == "ray" else real(m))
    assert cli.main([path]) == 2
    assert capsys.readouterr().err == ("sweep: needs ray, of the extras: pip install -r requirements-extras.txt -c "
                                       "constraints.txt (`. scripts/setup.sh` installs them; ./run_sim.sh installs "
                                       "the runtime set only)\n")
    monkeypatch.setattr(importlib.util, "find_spec", real)
    no_block = spec_file(tmp_path, "n")
    assert cli.main([no_block, "--search", "--isolate", "off"]) == 2
    assert capsys.readouterr().err == f"sweep: {no_block}: --search: the file has no search: block\n"


def test_a_search_runs_each_trial_s_cases_as_ray_tasks_on_a_cluster_it_starts_and_stops(tmp_path, monkeypatch):
    """search() on the stand-in Ray: a local cluster of --num-cpus started (loopback) and shut down; each
    trial's cases in tasks of cases_per_task, their rows in case order."""
    import types

    from flexarm_ros.sweep import runner, search as s

    fake = _FakeRay(types.SimpleNamespace(now=0.0))
    monkeypatch.setitem(sys.modules, "ray", fake)
    monkeypatch.setattr(runner, "run_batch", lambda spec, cases, out, attempt: [
        {**c, "verdict": "pass", "settling_time": 0.5 + 0.1 * c["case"], "attempts": attempt} for c in cases])
    spec = load_spec(spec_file(tmp_path, "s", samples=2, cases_per_task=3,
                               search={"parameters": {"kp[0]": [1.0, 50.0]}, "trials": 2}))
    rows = s.run_cases(spec)
    assert [r["case"] for r in rows] == list(range(4)) and fake.launched == [([0, 1, 2], 1), ([3], 1)]
    assert {r["attempts"] for r in rows} == {1} and fake.options == {"num_cpus": 1, "max_retries": 1}
    fake.launched.clear()
    res = s.search(spec, tmp_path / "out", num_cpus=3, progress=False)
    assert fake.inits == 1 and fake.init_kw["num_cpus"] == 3 and fake.shutdowns == 1
    assert len(fake.launched) == 3 * 2 and res["baseline_score"] == pytest.approx(0.8) and res["best_score"] == pytest.approx(0.8)


def test_a_cluster_s_address_is_joined_a_batch_s_attempt_handed_on_and_a_trajectory_refused_in_process(tmp_path,
                                                                                                     monkeypatch):
    from dataclasses import replace

    from flexarm_ros.sweep import cases

    _, fake, _, _ = _fake_sweep(monkeypatch, tmp_path, n=1, address="10.0.0.2:6379")
    assert fake.init_kw == {"address": "10.0.0.2:6379", "include_dashboard": False, "log_to_driver": False,
                            "ignore_reinit_error": True}
    seen = []
    monkeypatch.setattr(cases, "run_case", lambda spec, c, out, attempt: (seen.append((spec, c["case"], out, attempt)),
                                                                          c)[-1])
    assert cases.run_batch("spec", [{"case": 4}, {"case": 2}], "o", 2) == [{"case": 4}, {"case": 2}]
    assert seen == [("spec", 4, "o", 2), ("spec", 2, "o", 2)]
    monkeypatch.undo()
    spec = load_spec(spec_file(tmp_path, "s"))
    spec = replace(spec, scenario=replace(spec.scenario, trajectory=[{"time_from_start": 1.0, "positions": [0.1, 0.2]}]))
    with pytest.raises(ConfigError, match="^scenario.trajectory: in-process controllers take a target; use a command "
                                          "for a trajectory scenario$"):
        cases.run_in_process(spec, spec.cases()[0])


def test_the_sweep_command_writes_to_sweep_out_by_default_and_returns_the_namespace_s_exit_code(tmp_path, monkeypatch):
    from flexarm_ros.sweep import cli, report, runner

    path = spec_file(tmp_path, "s")
    monkeypatch.chdir(tmp_path)
    outs = []
    monkeypatch.setattr(runner, "run_sweep", lambda spec, out, **kw: (outs.append(out), [])[-1])
    monkeypatch.setattr(report, "write_report", lambda spec, rows, out: "")
    assert cli.main([path, "--isolate", "off"]) == 1 and outs == ["sweep_out"]  # no rows: not every case passed
    monkeypatch.setattr(cli, "_isolate", lambda mode, address, argv: 9)
    assert cli.main([path]) == 9 and outs == ["sweep_out"]  # the re-run inside the namespace did the sweep


def test_an_axis_of_values_labels_each_value_as_written():
    from flexarm_ros.sweep.report import _bins

    labels = [label for label, _ in _bins(np.array([1234567, 0.25, 7], dtype=object), "values")]
    assert labels == ["1234567", "0.25", "7"]


def test_an_in_process_case_is_graded_as_evaluate_grades_its_run_and_a_fault_fails_it(tmp_path, monkeypatch):
    """run_in_process: the arm of the file (case_arm: the file's config, the scenario's parameters, the case's
    values), the metrics of runs.metrics on its run with the scenario's target, initial positions and
    tolerance; a run that faults fails on faults 1 > 0 whatever the file's thresholds."""
    from flexarm_ros.core.arm import build_arm
    from flexarm_ros.runs import closed_loop
    from flexarm_ros.runs.metrics import run_metrics
    from flexarm_ros.sweep.cases import run_in_process
    from flexarm_ros.sweep.spec import case_arm

    spec = load_spec(spec_file(tmp_path, "s", axes={}, maxima={"settling_time": 10.0}))
    case = spec.cases()[0]
    assert case_arm(spec, {}).values == build_arm(spec.config, spec.scenario.parameters()).values
    assert case_arm(spec, {}).values["link1.length"] != build_arm(None).values["link1.length"]  # thick, not thin
    metrics, failed, cols, data = run_in_process(spec, case)
    sc = spec.scenario
    assert metrics == {**run_metrics(cols, data, sc.target, sc.initial_positions, sc.tolerance), "faults": 0,
                       "lockstep_timeouts": 0}
    real = closed_loop.run
    monkeypatch.setattr(closed_loop, "run", lambda *a, **k: (*real(*a, **k)[:2], "divergence at t = 1 s"))
    metrics, failed, _, _ = run_in_process(spec, case)
    assert metrics["faults"] == 1 and failed == ["faults = 1 > 0"]


def test_the_report_keeps_its_table_when_a_reason_holds_a_bar_and_a_replay_makes_its_folders(tmp_path, capsys):
    from flexarm_ros.sweep import cli
    from flexarm_ros.sweep.report import write_report

    spec = load_spec(spec_file(tmp_path, "s"))
    rows = _rows()
    rows[0]["failed"] = "a | b"
    text = write_report(spec, rows, tmp_path)
    assert "| fail | a / b | `python" in text
    out = tmp_path / "deep" / "er"
    cli.replay(spec, 0, out)
    assert capsys.readouterr().out.endswith(f"bag: {out}/bag, plot: {out}/run.png, metrics: {out}/metrics.json\n")
