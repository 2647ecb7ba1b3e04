"""The offline command and the figures command, as a user runs them."""
import csv
import subprocess
import sys

import numpy as np

from flexarm_ros import figures, offline


def test_offline_writes_the_documented_columns(tmp_path, root):
    out = tmp_path / "run.csv"
    rc = offline.main(["--config", str(root / "config" / "thin_arm.yaml"), "--maneuver", "paper", "--t-end", "1.0",
                       "--theory", "timoshenko", "--stiffening", "off", "--modes", "2", "--out", str(out), "--quiet"])
    assert rc == 0
    rows = list(csv.reader(out.open()))
    header = rows[0]
    for col in ("t", "theta1", "theta2", "tau1", "tau2", "tip_u1", "tip_u2", "tip_v1", "tip_v2"):
        assert col in header
    data = np.array(rows[1:], dtype=float)
    assert data.shape == (101, len(header))                      # 10 ms steps, t = 0 … 1 s
    np.testing.assert_allclose(data[-1, 0], 1.0)
    assert data[0, header.index("theta1")] == np.float64(f"{np.pi / 2:.10g}")   # the deployment starts at 90°


def test_offline_spinup_reference_and_module_entry(tmp_path, root):
    out = tmp_path / "spin.csv"
    res = subprocess.run([sys.executable, "-m", "flexarm_ros.offline", "--config", str(root / "config" / "spinup_beam.yaml"),
                          "--maneuver", "spinup", "--t-end", "0.5", "--reference", "--out", str(out), "--quiet"],
                         capture_output=True, text=True, cwd=str(root), timeout=120)
    assert res.returncode == 0, res.stderr
    rows = list(csv.reader(out.open()))
    assert rows[0][:3] == ["t", "theta1", "theta_dot1"]


def test_offline_bad_config_exits_1_naming_the_field(tmp_path, root):
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    links: [l1]\n    l1: {length: -2.0}\n")
    res = subprocess.run([sys.executable, "-m", "flexarm_ros.offline", "--config", str(bad), "--out",
                          str(tmp_path / "x.csv"), "--quiet"], capture_output=True, text=True, timeout=60,
                         cwd=str(root))
    assert res.returncode == 1 and "l1.length" in res.stderr


def test_figures_writes_the_eight_paper_figures(tmp_path):
    assert figures.main(["--out", str(tmp_path), "--t-end", "0.5", "--quiet"]) == 0
    for k in range(3, 11):
        png = tmp_path / f"fig{k}.png"
        assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "summary.json").exists()


def test_an_offline_bag_is_plotted_by_the_name_it_was_written_with(tmp_path):
    """`offline --out thin.mcap` writes the bag directory thin/; `plot thin.mcap` and `plot thin` both draw it."""
    from flexarm_ros import plot

    assert offline.main(["--t-end", "0.2", "--quiet", "--no-estimate", "--out", str(tmp_path / "thin.mcap")]) == 0
    assert (tmp_path / "thin" / "metadata.yaml").exists()
    for name in ("thin.mcap", "thin"):
        png = tmp_path / f"{name}.png"
        assert plot.main([str(tmp_path / name), "--out", str(png)]) == 0
        assert png.read_bytes()[:4] == b"\x89PNG"
    assert plot.main([str(tmp_path / "other.mcap"), "--out", str(tmp_path / "x.png")]) == 1  # still refused


def test_metrics_json_is_strict_json(tmp_path):
    """NaN (a metric that does not apply) and inf (never settled) are null, said in `nonfinite`."""
    import json
    import math

    from flexarm_ros.runs.metrics import write_metrics

    path = tmp_path / "metrics.json"
    write_metrics(path, {"metrics": {"tracking_rms": math.nan, "settling_time": math.inf, "overshoot": 0.25},
                         "failed": []})
    text = path.read_text()

    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")

    doc = json.loads(text, parse_constant=refuse)
    assert doc["metrics"] == {"tracking_rms": None, "settling_time": None, "overshoot": 0.25}
    assert doc["nonfinite"] == {"tracking_rms": "nan", "settling_time": "inf"}


def test_the_figures_summary_is_rounded_and_names_its_quantity(tmp_path):
    """summary.json (tracked in docs/figures) holds 4 significant digits, so a rerun on another machine
    does not rewrite it with last-digit float changes; each entry says what it measures."""
    import json

    assert figures.rounded(0.15777485442807845) == 0.1578 and figures.rounded(-2.0e-9 / 3) == -6.667e-10
    assert figures.main(["--out", str(tmp_path), "--t-end", "0.3", "--quiet"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    for fig, rows in summary.items():
        for label, row in rows.items():
            assert row["quantity"].endswith("]"), (fig, label, row)  # a unit
            for key in ("peak_abs", "final"):
                assert row[key] == float(f"{row[key]:.3e}"), (fig, label, key, row[key])


def test_the_offline_run_loops_in_the_compiled_code_and_equals_step_by_step(root):
    """offline.integrate on a compiled model (the loop in kernel.run, chunked as with a progress bar)
    gives the rows of the step-by-step loop bit for bit, on the paper manoeuvre of the thin arm."""
    from flexarm_ros.core.chain import ChainModel
    from flexarm_ros.core.arm import load_yaml
    from flexarm_ros.core.integrators import GeneralizedAlpha
    from flexarm_ros.core.trajectories import paper_maneuver
    from flexarm_ros.runs import offline as runs_offline

    class Bar:
        n = 0

        def update(self, k):
            self.n += k

    model = ChainModel(load_yaml(str(root / "config" / "thin_arm.yaml")))
    assert model.compiled
    motion = paper_maneuver(2, 15.0, 1.0)
    bar = Bar()
    old = runs_offline.BAR_CHUNK
    runs_offline.BAR_CHUNK = 70
    try:
        rows, fault, _ = runs_offline.integrate(model, motion, 0.01, 3.0, 1, bar)
    finally:
        runs_offline.BAR_CHUNK = old
    assert fault == "" and bar.n == 300 and len(rows) == 301
    ga = GeneralizedAlpha(model, 0.01)
    st = ga.initial_state(np.zeros(model.n_dof), motion=motion)
    ref = [runs_offline.row(model, st.t, st.Q, st.Qd, st.tau)]
    for _ in range(300):
        ga.step(st, motion=motion)
        ref.append(runs_offline.row(model, st.t, st.Q, st.Qd, st.tau))
    np.testing.assert_array_equal(np.array(rows), np.array(ref))
