"""Fixed-step path against the adaptive reference on the paper's cases; mode convergence; divergence."""
import numpy as np
import pytest

from flexarm_ros.runs import offline
from flexarm_ros.runs.offline import OfflineOptions
from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.config import ChainParams, LinkParams
from flexarm_ros.core.integrators import GeneralizedAlpha, SimulationFault, reference_prescribed
from flexarm_ros.core.trajectories import paper_maneuver, spinup_maneuver

from conftest import thick_links, thin_links


def peak_errors(links, stiff, omega_s, dt, t_end):
    m = ChainModel(ChainParams(links=links, stiffening=stiff))
    motion = paper_maneuver(2, 15.0, omega_s)
    ga = GeneralizedAlpha(m, dt)
    st = ga.initial_state(np.zeros(m.n_dof), motion=motion)
    n = int(round(t_end / dt))
    tip, tau, t = [], [], []
    for _ in range(n):
        ga.step(st, motion=motion)
        t.append(st.t)
        tip.append(m.tip_deflection_rows @ st.Q)
        tau.append(st.tau.copy())
    # rtol 1e-6 agrees with rtol 1e-8 to 2e-8 of the peak here, and costs seconds instead of minutes
    atol = 1e-9 * (links[0].length / 8.0) ** 2
    _, Qr, _, taur = reference_prescribed(m, np.array(t), motion, rtol=1e-6, atol=atol)
    tipr = Qr @ m.tip_deflection_rows.T
    tip, tau = np.array(tip), np.array(tau)
    e_tip = np.abs(tip - tipr).max(0) / np.abs(tipr).max(0)
    e_tau = np.abs(tau - taur).max(0) / np.abs(taur).max(0)
    return e_tip, e_tau, ga.unconverged_steps


@pytest.mark.parametrize("theory", ["euler_bernoulli", "timoshenko"])
@pytest.mark.parametrize("stiff", [True, False])
def test_thin_arm_fixed_step_within_one_percent_of_reference(theory, stiff):
    e_tip, e_tau, unconverged = peak_errors(thin_links(theory=theory), stiff, 1.0, offline.default_dt(15.0, 1.0), 20.0)
    assert np.all(e_tip < 0.01), e_tip     # measured 0.06 % and 0.25 %
    assert np.all(e_tau < 0.01), e_tau
    assert unconverged == 0


@pytest.mark.slow  # over 28 s on a fresh clone (docs/benchmarks.md)
@pytest.mark.parametrize("theory", ["euler_bernoulli", "timoshenko"])
def test_thick_arm_fixed_step_within_one_percent_of_reference(theory):
    # 5 s of the 20 s run keeps the stiff reference affordable here; bench/ runs all 20 s
    e_tip, e_tau, _ = peak_errors(thick_links(theory=theory), True, 100.0, offline.default_dt(15.0, 100.0), 5.0)
    assert np.all(e_tip < 0.01), e_tip
    assert np.all(e_tau < 0.01), e_tau


def tip_peaks(n, basis):
    cols, data, _ = offline.run(OfflineOptions(modes=n, basis=basis, no_estimate=True))
    return np.array([np.abs(data[:, cols.index(c)]).max() for c in ("tip_v1", "tip_v2")])


def test_mode_convergence_of_paper_tip_peaks_and_the_static_correction_basis():
    """The clamped-free basis converges slowly on an inner link loaded at its tip; adding
    tip-force/moment shapes converges at once (the eigen basis alone converges slowly at the tip: docs/model.md)."""
    limit = tip_peaks(8, "eigen+static")
    err = [np.abs(tip_peaks(n, "eigen") - limit) / limit for n in (3, 5, 8)]
    assert np.all(err[0] > err[1]) and np.all(err[1] > err[2])     # monotone: 1.7 %, 1.0 %, 0.6 % (outer)
    assert err[0].max() > 0.01                                     # the paper's n = 3 is off by > 1 %
    static3 = tip_peaks(3, "eigen+static")
    assert np.all(np.abs(static3 - limit) / limit < 1e-4)          # converged with 3 modes


def test_unstiffened_model_above_critical_speed_is_reported_as_divergence():
    beam = LinkParams(length=8.0, area=7.3e-5, inertia=8.218e-9)   # first bending frequency 2.9 rad/s
    motion = spinup_maneuver(1, Ts=15.0, omega_s=6.0)
    for stiff, diverges in ((False, True), (True, False)):
        m = ChainModel(ChainParams(links=(beam,), stiffening=stiff))
        ga = GeneralizedAlpha(m, 0.01)
        st = ga.initial_state(np.zeros(m.n_dof), motion=motion)
        fault = None
        try:
            for _ in range(3000):
                ga.step(st, motion=motion)
        except SimulationFault as exc:
            fault = exc
        if diverges:
            assert fault is not None and fault.kind == "divergence"
            assert np.all(np.isfinite(st.Q))  # the last valid state is kept
        else:
            assert fault is None
            assert abs(m.tip_deflection_rows @ st.Q)[0] < 0.5


def series(options, t_end):
    cols, data, info = offline.run(OfflineOptions(no_estimate=True, t_end=t_end, **options))
    assert not info["fault"]
    return cols, data


def series_error(a, b, cols):
    """Worst over tip deflections and torques of max |a − b| over the run / max |b|."""
    return max(np.abs(a[:, cols.index(c)] - b[:, cols.index(c)]).max() / np.abs(b[:, cols.index(c)]).max()
               for c in cols if c.startswith(("tip_v", "tau")))


@pytest.mark.parametrize("case,theory,t_end", [("thin", "euler_bernoulli", 20.0), ("thin", "timoshenko", 20.0),
                                               ("thick", "euler_bernoulli", 5.0), ("thick", "timoshenko", 5.0)])
def test_the_shipped_basis_is_mode_converged_over_the_whole_time_series(root, case, theory, t_end):
    """The default (eigen+static, 2 modes, as shipped in config/*_arm.yaml) against the same model with 8
    modes, whole time series of tip deflections and torques: within 1 % (measured 0.1–0.4 %); the paper's
    basis (eigen, 3 modes) is several % off the same converged run."""
    cfg = {"config": str(root / "config" / f"{case}_arm.yaml"), "theory": theory}
    cols, shipped = series(cfg, t_end)
    _, converged = series({**cfg, "modes": 8}, t_end)
    _, paper = series({**cfg, "paper_basis": True}, t_end)
    assert series_error(shipped, converged, cols) < 0.01
    if case == "thin":  # the thick arm's paper basis is 0.2–0.4 % off over these 5 s (3.6 % over 20 s)
        assert series_error(paper, converged, cols) > 0.02


@pytest.mark.slow  # over 28 s on a fresh clone (docs/benchmarks.md)
def test_offline_step_follows_the_manoeuvre_time_scale(root):
    """The thick arm's manoeuvre a hundred times faster (T_s = 0.15 s, ω_s = 100 rad/s, t_end 0.2 s) with the
    default options stays within 1 % of its own adaptive reference, as the T_s = 15 s run does
    (test_thick_arm_fixed_step_within_one_percent_of_reference); a fixed 5 ms step gave 40 steps and 3–4 %."""
    args = OfflineOptions(config=str(root / "config" / "thick_arm.yaml"), Ts=0.15, omega_s=100.0, t_end=0.2)
    cols, data, info = offline.run(args)
    assert info["dt"] < 1e-4 and info["error_estimate"] <= offline.TARGET_ERROR
    args.reference, args.dt = True, info["dt"]  # the reference sampled at the same steps
    _, ref, _ = offline.run(args)
    assert series_error(data, ref, cols) < 0.01
