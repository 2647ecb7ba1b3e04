"""`identify`: fit named model parameters to a recording of the real arm (or to measured frequencies).

    python -m flexarm_ros.identify --job config/identify_quanser_2dsfl.yaml --out-dir calib/
    python -m flexarm_ros.identify run.mcap --config config/thin_arm.yaml --controller pd:2000,400 \\
        --free link1.root_stiffness=10:1e5 --segment 0:5
    python -m flexarm_ros.identify --config config/quanser_rotary_flexible_link.yaml --hold-joints \\
        --frequencies 2.94 --free link1.root_stiffness=0.1:100
    python -m flexarm_ros.identify rig.npz --map gauge_angle=X1[:,1],X2[:,1] --decay 58.2:60.2 --decay 63.2:65.2

A recording is a bag (`record`, `ros2 bag record`, `offline --out`: MCAP or sqlite3), a CSV, or an .npz
with a column map (--map CHANNEL=SRC,SRC per joint; calibration.recording lists the channels).
Closed loop (default) replays the recorded set-points through an in-process controller (--controller
quanser_lqr | pd:KP,KD); --open-loop applies the recorded torques. Outputs are compared through the
rig's logger filters (--filter CHANNEL=F_C:ZETA[:zoh|euler]; a rate channel is the derivative through
its angle's filter; euler: the discretisation of a Simulink logger under ode1, core.filters). Segments
(--segment, repeatable) are fitted; --check segments are only scored. --scan NAME=V1,V2,… replays each
value before the fit and keeps the cheapest on the fitted segments (a structure choice, or a starting
value where the cost is flat); --passes N repeats scans and fit, each round from the last one's values.
--cross-validate leaves each segment out in turn, scans and fits on the
others and scores the one left out (k-fold), then fits on all of them. --decay T0:T1
(repeatable) fits nothing: it reads each window of a free decay (or of ringing after a step) as a damped
sinusoid (calibration/ringing.py) and prints each gauge channel's frequency and damping ratio — the
numbers to give --frequencies, or to compare a model's replay with.

Writes to --out-dir: overlay.yaml (the fitted values: `sim --params-file BASE --params-file overlay.yaml`,
or `--config BASE --overlay overlay.yaml` for the offline commands), report.md (values, standard errors,
what the data do not pin down, NRMSE and RMS per channel and segment before and after, the first
modes before and after), fit.png (measured against simulated, before and after) and result.json.
A job file (--job) holds the same options as YAML keys (recording, config, map, controller, free,
segment, check, scan, passes, cross_validate, gauge_start, filter, compare, set, dt, frequencies, hold_joints); the command
line adds to it.
Exit status 0 on a fit, 2 on bad input (the message names it).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from .core.config import ConfigError, assignments

#: replays per fit round when neither the command line nor the job says
MAX_EVALUATIONS = 300
UNITS = {"theta": (180 / math.pi, "°"), "gauge_angle": (180 / math.pi, "°"), "theta_dot": (180 / math.pi, "°/s"),
         "gauge_rate": (180 / math.pi, "°/s"), "tip_v": (1e3, "mm"), "root_moment": (1.0, "N m")}


def controller_factory(spec: str | None):
    """A factory of the --controller's in-process controller (control.registry's grammar), or None."""
    from .control.registry import factory

    if spec is None:
        return None
    try:
        return factory(spec)
    except ConfigError as exc:
        raise ConfigError(f"--controller {exc}") from None


def _range(text: str, option: str) -> tuple[float, float]:
    a, colon, b = str(text).partition(":")
    try:
        return float(a), float(b)
    except ValueError:
        raise ConfigError(f"{option} {text!r}: write T0:T1 (s)") from None


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="identify", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument("recording", nargs="?", help="bag directory, .mcap, .db3, .csv or .npz")
    p.add_argument("--job", help="a YAML file of these options")
    p.add_argument("--config", help="the starting parameter file (a preset)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="change a starting value")
    p.add_argument("--map", action="append", default=[], metavar="CHANNEL=SRC,SRC", help="where a channel is")
    p.add_argument("--controller", help="quanser_lqr[:rig | :C1,C2] | pd:KP,KD[,PERIOD] (closed-loop replay, "
                   "control.registry's names; quanser_lqr's suffix: its amplifiers' current offsets, A, the "
                   "recorded rig's or given)")
    p.add_argument("--open-loop", action="store_true", help="replay the recorded torques instead")
    p.add_argument("--free", action="append", default=[], metavar="NAME=LOW:HIGH", help="a parameter to fit")
    p.add_argument("--segment", action="append", default=[], metavar="T0:T1", help="a window to fit, s")
    p.add_argument("--check", action="append", default=[], metavar="T0:T1", help="a window only scored, s")
    p.add_argument("--filter", action="append", default=[], metavar="CHANNEL=F_C:ZETA[:METHOD]",
                   help="logger filter (METHOD zoh, the default, or euler: core.filters)")
    p.add_argument("--compare", help="channels compared, comma separated, each with an optional weight of its "
                   "squared error, one or one per joint: NAME=W or NAME=W1:W2 (default theta,gauge_angle)")
    p.add_argument("--frequencies", help="fit the linear model's first frequencies to these, Hz (comma separated)")
    p.add_argument("--hold-joints", action="store_true", help="with --frequencies: joints held")
    p.add_argument("--decay", action="append", default=[], metavar="T0:T1",
                   help="a free-decay window: print its damped frequency and damping ratio per gauge, fit nothing")
    p.add_argument("--scan", action="append", default=[], metavar="NAME=V1,V2,…",
                   help="before the fit, replay each value and keep the cheapest (on the fitted segments only): the "
                   "starting value of a free parameter, the held value of any other (repeatable, in order)")
    p.add_argument("--passes", type=int, help="rounds of scans and fit, each from the last one's values "
                   "(default 1)")
    p.add_argument("--cross-validate", action="store_true",
                   help="k-fold over the segments: leave each out in turn, scan and fit on the others, score it; "
                   "then the fit on all of them")
    p.add_argument("--gauge-start", metavar="T1,T2", help="each gauge reads 0 until its time, s, to the controller "
                   "and the logger (a rig that switches its gauges in after removing their bias)")
    p.add_argument("--dt", type=float, help="replay step, s (default: the configuration's dt)")
    p.add_argument("--jobs", type=int, default=2, help="processes for the Jacobian (default 2)")
    p.add_argument("--max-evaluations", type=int, help=f"replays at most, per round (default {MAX_EVALUATIONS}; "
                   "a job's max_evaluations, which this overrides)")
    p.add_argument("--jacobian-step", type=float, help="finite-difference step per parameter, as a fraction of its "
                   "bounds (default: 1e-3 of its value there; 0.02 where the replay jumps, as a sticking hub's does)")
    p.add_argument("--out-dir", default="identify_out", help="where the report goes (default identify_out/)")
    p.add_argument("--no-progress", action="store_true")
    return p


def _options(argv) -> dict:
    a = _parser().parse_args(argv)
    job: dict = {}
    if a.job:
        import yaml

        try:
            with open(a.job, encoding="utf-8") as fh:
                job = yaml.safe_load(fh) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise ConfigError(f"--job: cannot read {a.job}: {exc}") from None
        if not isinstance(job, dict):
            raise ConfigError(f"--job: {a.job} must hold a mapping of options")
        known = {"recording", "config", "set", "map", "controller", "open_loop", "free", "segment", "check",
                 "filter", "compare", "frequencies", "hold_joints", "dt", "max_evaluations", "start", "decay",
                 "jacobian_step", "scan", "cross_validate", "gauge_start", "passes"}
        unknown = sorted(set(job) - known)
        if unknown:
            raise ConfigError(f"{unknown[0]}: unknown key in {a.job} (known: {', '.join(sorted(known))})")
        base = Path(a.job).parent
        for key in ("recording", "config"):  # relative to the job file
            if key in job and not Path(str(job[key])).is_absolute():
                job[key] = str((base / str(job[key])).resolve())
    o = dict(job)
    for key in ("recording", "config", "controller", "compare", "frequencies", "dt", "jacobian_step",
                "gauge_start", "passes"):
        if getattr(a, key) is not None:
            o[key] = getattr(a, key)
    for key in ("set", "map", "free", "segment", "check", "filter", "decay", "scan"):
        given = job.get(key, [])
        if isinstance(given, dict):  # a job's mapping; `set` keeps YAML's values (4e-05 would read back a string)
            given = list(given.items()) if key == "set" else [f"{k}={v}" for k, v in given.items()]
        o[key] = list(given) + list(getattr(a, key))
    o["open_loop"] = bool(job.get("open_loop")) or a.open_loop
    o["hold_joints"] = bool(job.get("hold_joints")) or a.hold_joints
    o["cross_validate"] = bool(job.get("cross_validate")) or a.cross_validate
    o["jobs"], o["out_dir"], o["progress"] = a.jobs, a.out_dir, not a.no_progress
    o["max_evaluations"] = int(a.max_evaluations if a.max_evaluations is not None
                               else job.get("max_evaluations", MAX_EVALUATIONS))
    o.setdefault("passes", 1)
    return o


def _mapping_of(items) -> dict:
    from .calibration.recording import sources

    out = {}
    for item in items:
        name, eq, src = str(item).partition("=")
        if not eq:
            raise ConfigError(f"--map {item!r}: write CHANNEL=SRC,SRC (one source per joint)")
        out[name.strip()] = sources(src)
    return out


def _filters_of(items) -> dict:
    out = {}
    for item in items:
        name, eq, spec = str(item).partition("=")
        parts = spec.split(":")
        try:
            if len(parts) not in (2, 3):
                raise ValueError
            out[name.strip()] = (float(parts[0]), float(parts[1])) + tuple(parts[2:])
        except ValueError:
            raise ConfigError(f"--filter {item!r}: write CHANNEL=F_C:ZETA[:METHOD], e.g. gauge_angle=2:0.9 or "
                              "gauge_angle=2:0.9:euler (METHOD zoh, the default, or euler)") from None
    return out


def base_configuration(o: dict) -> dict:
    """The full values (core.arm) of the options' --config with their --set applied."""
    from .core.arm import arm_values, default_config

    pairs = dict(x for x in o["set"] if isinstance(x, tuple))
    pairs.update(assignments([x for x in o["set"] if not isinstance(x, tuple)]))
    return arm_values(o.get("config") or default_config(), pairs)


def decays(rec, windows) -> dict:
    """Each window's damped-sinusoid fit of every gauge channel of `rec`, printed; {"decay": [rows]}."""
    from .calibration.ringing import damped_sinusoid

    gauge = rec.need("gauge_angle")
    rows, lines = [], ["| window | gauge | f_d Hz | ζ | amplitude ° | residual / std |", "|---|---|---|---|---|---|"]
    for t0, t1 in windows:
        m = (rec.t >= t0) & (rec.t <= t1)
        if m.sum() < 20:
            raise ConfigError(f"--decay {t0:g}:{t1:g}: outside the recording or under 20 samples "
                              f"({rec.t[0]:g}–{rec.t[-1]:g} s)")
        for j in range(gauge.shape[1]):
            r = damped_sinusoid(rec.t[m], gauge[m, j])
            rows.append({"window": [t0, t1], "gauge": j + 1, "frequency": r.frequency, "zeta": r.zeta,
                         "amplitude": r.amplitude, "residual": r.residual})
            lines.append(f"| {t0:g}–{t1:g} s | {j + 1} | {r.frequency:.4g} | {r.zeta:.3f} | "
                         f"{math.degrees(r.amplitude):.3g} | {r.residual:.2f} |")
    print("\n".join(lines))
    return {"decay": rows}


def job_options(path: str) -> dict:
    """The options a job file sets (as `identify --job PATH`; paths in it relative to the file)."""
    return _options(["--job", str(path)])


def problem_of(o: dict, base: dict, free=(), segments=None, rec=None):
    """The calibration.identify.Problem that options `o` (see _options; a job file's: job_options) describe on
    the parameter mapping `base`: their recording (or `rec`, already loaded), replay, controller, logger
    filters, compared channels and step; `segments` [(t0, t1)] s instead of theirs."""
    from .calibration import identify as idf
    from .calibration.recording import load

    if rec is None:
        rec = load(o["recording"], _mapping_of(o["map"]) or None)
    mode = "open_loop" if o["open_loop"] else "closed_loop"
    compare = o.get("compare") or "theta,gauge_angle"
    if isinstance(compare, str):  # NAME or NAME=W or NAME=W1:W2 (one weight per joint), comma separated
        compare = {c.partition("=")[0].strip(): _weights_of(c) for c in compare.split(",")}
    compare = dict(compare)
    if segments is None:
        segments = [_range(s, "--segment") for s in o["segment"]] or [(float(rec.t[0]), float(rec.t[-1]))]
    dt = float(o["dt"]) if o.get("dt") else None  # the replay's own step (None: the arm's dt)
    return idf.Problem(base, list(free), rec, list(segments), mode=mode,
                       controller=controller_factory(o.get("controller")), compare=compare,
                       filters=_filters_of(o["filter"]), dt=dt, start=o.get("start"),
                       gauge_start=_times_of(o.get("gauge_start"), "--gauge-start"))


def _weights_of(item: str):
    """'NAME' → 1.0; 'NAME=W' → W; 'NAME=W1:W2' → [W1, W2] (--compare's weights); ConfigError naming it."""
    name, _, w = item.partition("=")
    try:
        v = [float(x) for x in w.split(":")] if w else [1.0]
    except ValueError:
        raise ConfigError(f"--compare: {name.strip()}'s weight must be W or W1:W2…, got {w!r}") from None
    return v[0] if len(v) == 1 else v


def _times_of(given, option: str):
    """'T1,T2' or a job's [T1, T2] → a tuple of floats (None stays None); ConfigError naming the option."""
    if given is None:
        return None
    items = given if isinstance(given, (list, tuple)) else str(given).split(",")
    try:
        return tuple(float(x) for x in items)
    except (TypeError, ValueError):
        raise ConfigError(f"{option} {given!r}: write T1,T2 (s, one per gauge)") from None


def run(o: dict) -> dict:
    """Run one identification from options (see _options); returns the result's summary (result.json)."""
    from .calibration import identify as idf
    from .calibration import report

    base = base_configuration(o)
    free = [idf.parse_free(s) for s in o["free"]]
    out_dir = Path(o["out_dir"])
    if o.get("frequencies") is not None:
        targets = [float(x) for x in str(o["frequencies"]).split(",")]
        res = idf.fit_frequencies(base, free, targets, hold_joints=o["hold_joints"])
        out_dir.mkdir(parents=True, exist_ok=True)
        summary = report.write_frequency_fit(res, out_dir)
        print(summary["text"])
        return summary
    if not o.get("recording"):
        raise ConfigError("recording: give a recording (or --frequencies to fit frequencies)")
    from .calibration.recording import load

    rec = load(o["recording"], _mapping_of(o["map"]) or None)
    if o["decay"]:
        return decays(rec, [_range(s, "--decay") for s in o["decay"]])
    checks = [_range(s, "--check") for s in o["check"]]
    prob = problem_of(o, base, free, rec=rec)
    if not free:
        raise ConfigError("--free: name at least one parameter to fit (NAME=LOW:HIGH)")
    step = o.get("jacobian_step")
    scans = [idf.parse_scan(s) for s in o["scan"]]

    def fit(p):
        return idf.identify(p, max_evaluations=o["max_evaluations"], jobs=o["jobs"], progress=o["progress"],
                            jacobian_step=None if step is None else float(step))

    def fit_staged(p):
        return idf.staged(p, fit, scans, int(o["passes"]), o["jobs"])

    folds = idf.cross_validate(prob, fit_staged) if o["cross_validate"] else []
    res, scanned = fit_staged(prob)
    out_dir.mkdir(parents=True, exist_ok=True)
    summary = report.write(res, out_dir, checks, UNITS, scanned, folds)
    print(summary["text"])
    return summary


def main(argv=None) -> int:
    try:
        run(_options(argv))
    except (ConfigError, ValueError, OSError) as exc:
        print(f"identify: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
