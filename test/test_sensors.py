"""Sensor models (core/sensors.py) against their definitions: statistics, quantisation, latency, drift, seeds.

Statistical bounds: a mean of n samples of standard deviation σ is off by 4σ/√n at most (a failure
rate of 6e-5 per check); a sample standard deviation by 4σ/√(2n); a sample variance by 4·√(2/n) of
itself. Every stream is seeded, so each check passes or fails the same way every run.
"""
import math

import numpy as np
import pytest

from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.config import ChainParams, ConfigError
from flexarm_ros.core.sensors import NoiseParams, Sensor, check_noise
from flexarm_ros.core.simulator import SimSettings, Simulator

from conftest import thick_links


def sensor(n=1, every=1, sample_dt=0.001, seed=1, **kw):
    return Sensor("s", NoiseParams.make(1, **kw), n, np.zeros(n, dtype=int), sample_dt, every,
                  np.random.Generator(np.random.PCG64(seed)))


def readings(s, xs, every=1):
    """Feed exact values xs[k] (step k) through the capture / sample cycle; the samples' readings."""
    out = []
    for k, x in enumerate(xs):
        if k == 0:
            s.initial = np.atleast_1d(np.asarray(x, dtype=float))
        if s.captures_at(k):
            s.capture(np.atleast_1d(x))
        if k % every == 0:
            out.append(s.sample(k).copy())
    return np.array(out)


def test_white_noise_has_its_mean_and_standard_deviation():
    n = 20000
    y = readings(sensor(mean=0.1, stddev=0.5), np.zeros(n))[:, 0]
    assert abs(y.mean() - 0.1) < 4 * 0.5 / math.sqrt(n)
    assert abs(y.std(ddof=1) - 0.5) < 4 * 0.5 / math.sqrt(2 * n)
    # white: neighbouring samples uncorrelated
    assert abs(np.corrcoef(y[:-1], y[1:])[0, 1]) < 4 / math.sqrt(n)


def test_bias_is_constant_in_a_run_and_drawn_per_run():
    s = sensor(bias_mean=0.2, bias_stddev=0.05)
    runs = []
    for _ in range(4000):
        y = readings(s, np.zeros(5))[:, 0]
        assert np.all(y == y[0])  # no white noise, no drift: the bias alone, constant
        runs.append(y[0])
        s.reset()
    runs = np.array(runs)
    n = len(runs)
    assert abs(runs.mean() - 0.2) < 4 * 0.05 / math.sqrt(n)
    assert abs(runs.std(ddof=1) - 0.05) < 4 * 0.05 / math.sqrt(2 * n)


def test_quantisation_is_exact():
    x = np.linspace(-1.0, 1.0, 2001) + 1e-4 * np.sin(np.arange(2001))
    y = readings(sensor(type="gaussian_quantized", precision=0.01), x)[:, 0]
    np.testing.assert_array_equal(y, np.round(x / 0.01) * 0.01)
    assert np.max(np.abs(y - x)) <= 0.005 + 1e-15
    # type gaussian ignores the precision (SDF), as none does
    np.testing.assert_array_equal(readings(sensor(type="gaussian", precision=0.01, stddev=0.0), x)[:, 0], x)


def test_encoder_counts_whole_counts_of_a_revolution():
    counts = 4096
    x = np.linspace(-7.0, 7.0, 5001)
    y = readings(sensor(type="none", counts_per_revolution=counts), x)[:, 0]
    step = 2 * math.pi / counts
    np.testing.assert_allclose(y / step, np.round(y / step), atol=1e-9)
    np.testing.assert_array_equal(y, np.round(x / step) * step)
    assert len(np.unique(y)) == len(np.unique(np.round(x / step)))


@pytest.mark.parametrize("latency, every", [(7, 1), (7, 5), (20, 10), (3, 10)])
def test_latency_is_exact_in_steps(latency, every):
    x = np.arange(200.0)  # the exact value at step k is k
    y = readings(sensor(type="none", latency_steps=latency, every=every), x, every)[:, 0]
    k = np.arange(0, 200, every)
    expected = np.where(k >= latency, k - latency, 0.0)  # before `latency` steps: the initial state
    np.testing.assert_array_equal(y, expected)


def test_bias_drift_variance_grows_as_a_random_walk_then_settles():
    channels, dt = 4000, 0.01
    sigma_b = 0.3

    def variance_after(tau, samples):
        s = sensor(n=channels, sample_dt=dt, dynamic_bias_stddev=sigma_b, dynamic_bias_correlation_time=tau)
        y = readings(s, np.zeros((samples + 1, channels)))
        return y[-1].var(ddof=1)

    bound = 4 * math.sqrt(2 / channels)
    # τ ≫ t: Var β(t) = σ_b² τ/2 (1 − e^{−2t/τ}) ≈ σ_b² t, doubling with t
    tau = 1000.0
    for samples in (100, 400):
        t = samples * dt
        exact = sigma_b ** 2 * tau / 2 * -math.expm1(-2 * t / tau)
        assert abs(variance_after(tau, samples) / exact - 1) < bound
        assert abs(exact / (sigma_b ** 2 * t) - 1) < 1e-2
    # t ≫ τ: stationary at σ_b² τ/2
    tau = 0.05
    assert abs(variance_after(tau, 300) / (sigma_b ** 2 * tau / 2) - 1) < bound


def suite_sim(seed=7, **kw):
    n = 2
    sensors = {"joint_position": NoiseParams.make(n, stddev=1e-3, bias_stddev=1e-3, counts_per_revolution=4096.0),
               "joint_velocity": NoiseParams.make(n, stddev=1e-2, latency_steps=2),
               "tip_deflection": NoiseParams.make(n, type="gaussian_quantized", stddev=1e-5, precision=1e-6),
               "root_wrench": NoiseParams.make(n, stddev=1e-3, dynamic_bias_stddev=1e-3,
                                               dynamic_bias_correlation_time=1.0),
               "tip_acceleration": NoiseParams.make(1, stddev=0.1),
               "end_effector_pose": NoiseParams.make(1, stddev=1e-4, latency_steps=5)}
    every = {"joint_position": 1, "joint_velocity": 1, "tip_deflection": 10, "root_wrench": 10,
             "tip_acceleration": 10, "end_effector_pose": 10}
    settings = SimSettings(kp=(20.0, 2.0), kd=(0.4, 0.04), sensors=sensors, sensor_every=every, seed=seed, **kw)
    return Simulator(ChainModel(ChainParams(links=thick_links())), settings)


def run(sim, steps=300):
    sim.command_torque(np.array([0.05, -0.01]))
    log = []
    for _ in range(steps):
        sim.update()
        r = sim.readings
        log.append(np.concatenate([r.joint_position, r.joint_velocity, r.tip_deflection.ravel(),
                                   r.root_wrench.ravel(), np.nan_to_num(r.tip_acceleration), r.end_effector_pose]))
    return np.array(log)


def test_a_seed_reproduces_every_reading_bit_for_bit_and_the_physics_is_untouched():
    a, b, c = suite_sim(seed=7), suite_sim(seed=7), suite_sim(seed=8)
    la, lb, lc = run(a), run(b), run(c)
    np.testing.assert_array_equal(la, lb)
    assert np.any(la != lc)
    # after a reset the same seed goes on with its stream: a new bias, not a replay
    a.reset()
    assert np.any(run(a) != lb)
    # the state is exact: the same as a simulator without sensors
    plain = Simulator(ChainModel(ChainParams(links=thick_links())), SimSettings(kp=(20.0, 2.0), kd=(0.4, 0.04)))
    assert plain.readings is None
    plain.command_torque(np.array([0.05, -0.01]))
    for _ in range(300):
        plain.update()
    np.testing.assert_array_equal(plain.state.Q, b.state.Q)
    # the readings are the state plus what the models add: near it, not equal to it
    r = b.readings
    assert 0 < np.max(np.abs(r.joint_position - b.state.Q[:2])) < 0.02


def test_sensor_configuration_errors_name_the_field():
    with pytest.raises(ConfigError, match=r"sensors.joint_position.stddev\[1\]: must be >= 0"):
        check_noise("joint_position", NoiseParams.make(2, stddev=(0.1, -1.0)), 2)
    with pytest.raises(ConfigError, match="sensors.tip_deflection.mean: need 2 values"):
        check_noise("tip_deflection", NoiseParams.make(3), 2)
    with pytest.raises(ConfigError, match="sensors.root_wrench.type: must be one of"):
        check_noise("root_wrench", NoiseParams.make(2, type="uniform"), 2)
    with pytest.raises(ConfigError, match="sensors.joint_velocity.counts_per_revolution: only the joint encoders"):
        check_noise("joint_velocity", NoiseParams.make(2, counts_per_revolution=100.0), 2)
    with pytest.raises(ConfigError, match="sensors.end_effector_pose.latency_steps"):
        check_noise("end_effector_pose", NoiseParams.make(1, latency_steps=-1), 2)


def test_a_lowpass_reading_is_the_filtered_reading_and_a_channel_without_cut_off_passes():
    """The filter is core.filters' (its step response is tested against the closed form in test_calibration)."""
    from flexarm_ros.core.filters import filtered
    dt = 0.002
    x = np.column_stack([np.sin(2 * np.pi * 3.0 * np.arange(500) * dt), np.cos(np.arange(500) * 0.01)])
    s = Sensor("s", NoiseParams.make(2, type="none", lowpass_hz=(2.0, 0.0), lowpass_zeta=(0.9, 0.7)), 2,
               np.arange(2), dt, 1, np.random.Generator(np.random.PCG64(0)))
    y = readings(s, x)
    np.testing.assert_allclose(y[:, 0], filtered(x[:, 0], 2.0, 0.9, dt)[0], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(y[:, 1], x[:, 1])
    # a 3 Hz sine through a 2 Hz, ζ 0.9 filter: |H| = 1/√((1−r²)² + (2ζr)²), r = 1.5 (the last cycles)
    r = 1.5
    gain = 1 / math.sqrt((1 - r * r) ** 2 + (2 * 0.9 * r) ** 2)
    assert abs(np.max(np.abs(y[-200:, 0])) / gain - 1) < 0.01


def test_the_derivative_of_position_reads_a_ramp_s_slope_and_is_the_filter_s_rate_of_the_encoder():
    n, dt, slope = 2, 0.001, 0.7
    sensors = {"joint_position": NoiseParams.make(n, type="none", counts_per_revolution=(4096.0, 0.0)),
               "joint_velocity": NoiseParams.make(n, type="none", lowpass_hz=40.0, lowpass_zeta=0.9,
                                                  derivative_of_position=True)}
    from flexarm_ros.core.filters import filtered
    from flexarm_ros.core.sensors import SensorSuite
    every = {name: 1 for name in ("joint_position", "joint_velocity")}
    suite = SensorSuite(sensors, n, dt, every, seed=0)
    theta = slope * np.arange(2000) * dt
    pos, vel = [], []
    for k, th in enumerate(theta):
        Q = np.array([th, -th])
        suite.after_step(k, Q, np.zeros(2), None)
        pos.append(suite.readings.joint_position.copy())
        vel.append(suite.readings.joint_velocity.copy())
    pos, vel = np.array(pos), np.array(vel)
    # joint 1's encoder reads whole counts, and each velocity is the filter's rate of its readings
    count = 2 * np.pi / 4096
    np.testing.assert_allclose(pos[:, 0] / count, np.round(pos[:, 0] / count), atol=1e-9)
    np.testing.assert_array_equal(pos[:, 1], -theta)
    np.testing.assert_allclose(vel, filtered(pos, 40.0, 0.9, dt)[1], rtol=0, atol=1e-9)
    # past the transient (e^(−ζω_c t) < 1e-12) the exact ramp's filtered derivative is its slope, up to the
    # held input's staircase: O((ω_c dt)²), ≈ (ω_c dt)²/12 = 0.53 % here
    w_dt = 2 * np.pi * 40.0 * dt
    assert np.max(np.abs(vel[-500:, 1] / -slope - 1)) < w_dt ** 2 / 6


def test_filter_configuration_errors_name_the_field():
    with pytest.raises(ConfigError, match=r"sensors.joint_position.lowpass_zeta\[0\]: must be > 0"):
        check_noise("joint_position", NoiseParams.make(2, lowpass_hz=5.0, lowpass_zeta=0.0), 2)
    with pytest.raises(ConfigError, match="sensors.tip_deflection.derivative_of_position: only joint_velocity"):
        check_noise("tip_deflection", NoiseParams.make(2, lowpass_hz=5.0, derivative_of_position=True), 2)
    with pytest.raises(ConfigError, match="sensors.joint_velocity.lowpass_hz: derivative_of_position needs"):
        check_noise("joint_velocity", NoiseParams.make(2, lowpass_hz=(5.0, 0.0), derivative_of_position=True), 2)
    with pytest.raises(ConfigError, match="sensors.joint_velocity.latency_steps: with derivative_of_position"):
        check_noise("joint_velocity", NoiseParams.make(2, lowpass_hz=5.0, derivative_of_position=True,
                                                       latency_steps=2), 2)
    with pytest.raises(ConfigError, match="sensors.root_wrench.lowpass_hz\\[1\\]: must be >= 0"):
        check_noise("root_wrench", NoiseParams.make(2, lowpass_hz=(1.0, -1.0)), 2)


# ---------------------------------------------------------------- what mutation testing found unbacked
def test_sensor_models_from_a_parameter_file_block():
    """A file's nested sensors: block through the one builder (core.arm): a missing field is its default, an
    inactive model is left out, a scalar --set is every joint's value, every refusal names
    sensors.<sensor>.<field>."""
    from flexarm_ros.core.arm import build_arm

    def models(block, overrides=None):
        return build_arm({"sensors": block}, overrides).settings.sensors

    got = models({"joint_position": {"type": "gaussian", "stddev": [1e-3, 1e-3]},
                  "tip_acceleration": {"type": "gaussian", "stddev": 0.2}, "joint_velocity": {"type": "none"}})
    assert set(got) == {"joint_position", "tip_acceleration"}
    assert got["joint_position"].stddev == (1e-3, 1e-3) and got["joint_position"].mean == (0.0, 0.0)
    assert got["joint_position"].lowpass_zeta == (math.sqrt(0.5), math.sqrt(0.5))
    assert got["tip_acceleration"].stddev == (0.2,)              # one value: not per joint
    assert models({}) == {}
    assert models({}, {"sensors.joint_position.type": "gaussian",
                       "sensors.joint_position.stddev": 1e-3})["joint_position"].stddev == (1e-3, 1e-3)
    for block, message in (
            ({"joint_angle": {"type": "none"}}, "sensors.joint_angle.type: unknown sensor 'joint_angle'"),
            ({"joint_position": {"stdev": 1.0}}, "sensors.joint_position.stdev: unknown sensor field (known: type, mean, stddev"),
            ({"joint_position": {"type": "gaussian", "stddev": [1.0, 2.0, 3.0]}},
             "sensors.joint_position.stddev: need 2 values (one per joint), got 3"),
            ({"joint_position": {"type": "gaussian", "stddev": [-1.0, 0.0]}},
             "sensors.joint_position.stddev[0]: must be in"),
            ({"joint_position": {"type": "laplace"}}, "sensors.joint_position.type: must be one of")):
        with pytest.raises(ConfigError) as exc:
            models(block)
        assert str(exc.value).startswith(message), (str(exc.value), message)


def test_a_model_is_active_exactly_when_it_changes_a_reading():
    """`active` decides whether a sensor exists at all (SensorSuite leaves the inactive ones out): every field
    that changes a reading makes it active, and type none keeps the noise fields out."""
    assert not NoiseParams.make(2, type="none").active
    assert not NoiseParams.make(2, type="gaussian").active                       # all zero
    assert not NoiseParams.make(2, type="none", stddev=1.0, mean=1.0, bias_mean=1.0).active  # none: no noise
    assert not NoiseParams.make(2, type="gaussian", dynamic_bias_correlation_time=1.0, lowpass_zeta=0.3).active
    for field in ("mean", "stddev", "bias_mean", "bias_stddev", "dynamic_bias_stddev", "precision"):
        assert NoiseParams.make(2, type="gaussian", **{field: (0.0, 0.1)}).active, field
    for kw in ({"latency_steps": 1}, {"counts_per_revolution": (0.0, 10.0)}, {"lowpass_hz": (0.0, 3.0)},
               {"derivative_of_position": True}, {"scale_factor": (1.0, 1.3)}):
        assert NoiseParams.make(2, type="none", **kw).active, kw


def test_a_scale_factor_scales_the_true_value_before_the_noise_and_the_encoder_counts():
    """y = quantise(s·x + offset): a gauge whose calibration is off by s reads s × the true value; the bias
    and the counts act on that reading (the scaled value is what the instrument reports), per channel."""
    x = np.linspace(-1.0, 1.0, 41)
    np.testing.assert_array_equal(readings(sensor(type="none", scale_factor=1.3), x)[:, 0], 1.3 * x)
    y = readings(sensor(type="gaussian_quantized", scale_factor=2.0, bias_mean=0.1, precision=0.25), x)[:, 0]
    np.testing.assert_array_equal(y, np.round((2.0 * x + 0.1) / 0.25) * 0.25)
    two = Sensor("s", NoiseParams.make(2, type="none", scale_factor=(1.0, 0.5)), 2, np.arange(2), 0.001, 1,
                 np.random.Generator(np.random.PCG64(0)))
    np.testing.assert_array_equal(readings(two, [np.array([0.4, 0.4])] * 3), [[0.4, 0.2]] * 3)
    with pytest.raises(ConfigError, match=r"sensors.root_wrench.scale_factor\[1\]: must be > 0"):
        check_noise("root_wrench", NoiseParams.make(2, scale_factor=(1.0, 0.0)), 2)


def test_type_none_reads_the_exact_value_whatever_its_noise_fields_say():
    x = np.linspace(-1.0, 1.0, 50)
    s = sensor(type="none", mean=0.3, stddev=0.2, bias_mean=0.1, bias_stddev=0.1, dynamic_bias_stddev=0.5,
               dynamic_bias_correlation_time=1.0, precision=0.25)
    np.testing.assert_array_equal(readings(s, x)[:, 0], x)


def test_a_constant_bias_mean_is_added_as_said_and_mean_plus_bias_offset_every_reading():
    x = np.linspace(0.0, 1.0, 11)
    np.testing.assert_allclose(readings(sensor(bias_mean=-0.25, mean=0.05), x)[:, 0], x - 0.2, rtol=0, atol=1e-15)


def test_precision_and_encoder_counts_apply_in_turn_and_only_on_their_channels():
    """gaussian_quantized: rounded to precision, then (joint encoders) to whole counts; a channel whose value
    is 0 is left exact (quantum's mask)."""
    x = np.column_stack([np.linspace(-1.0, 1.0, 401), np.linspace(-2.0, 2.0, 401)])
    s = Sensor("s", NoiseParams.make(2, type="gaussian_quantized", precision=(0.01, 0.0),
                                     counts_per_revolution=(0.0, 1000.0)), 2, np.arange(2), 0.001, 1,
               np.random.Generator(np.random.PCG64(0)))
    y = readings(s, x)
    np.testing.assert_array_equal(y[:, 0], np.round(x[:, 0] / 0.01) * 0.01)
    step = 2 * math.pi / 1000.0
    np.testing.assert_array_equal(y[:, 1], np.round(x[:, 1] / step) * step)
    both = Sensor("s", NoiseParams.make(1, type="gaussian_quantized", precision=0.01, counts_per_revolution=100.0),
                  1, np.zeros(1, dtype=int), 0.001, 1, np.random.Generator(np.random.PCG64(0)))
    q = 2 * math.pi / 100.0
    np.testing.assert_array_equal(readings(both, x[:, 0])[:, 0], np.round(np.round(x[:, 0] / 0.01) * 0.01 / q) * q)


def test_the_drift_is_the_exact_gauss_markov_discretisation_step_by_step():
    """β_{k+1} = φβ_k + N(0, σ_b²τ/2 (1 − φ²)): the first reading has no drift (β_0 = 0), the second reads β_1,
    whose variance over many channels is σ_b²τ/2 (1 − e^{−2Δt/τ}); and β_2 / β_1 regresses on φ."""
    channels, dt, tau, sigma_b = 20000, 0.01, 0.2, 0.4
    s = sensor(n=channels, sample_dt=dt, dynamic_bias_stddev=sigma_b, dynamic_bias_correlation_time=tau)
    y = readings(s, np.zeros((3, channels)))
    assert np.all(y[0] == 0.0)
    var1 = sigma_b ** 2 * tau / 2 * -math.expm1(-2 * dt / tau)
    assert abs(y[1].var() / var1 - 1) < 4 * math.sqrt(2 / channels)
    phi = math.exp(-dt / tau)
    slope = float(y[1] @ y[2] / (y[1] @ y[1]))
    assert abs(slope - phi) < 4 * math.sqrt((1 - phi ** 2) / channels)


class _Out:
    """Outputs with distinct values per channel, to see each sensor's channel order."""
    tip_u, tip_v = np.array([1.0, 2.0]), np.array([3.0, 4.0])
    root_axial, root_shear, root_moment = np.array([5.0, 6.0]), np.array([7.0, 8.0]), np.array([9.0, 10.0])
    tip_acceleration, tip_position, tip_angle = [11.0, 12.0], np.array([13.0, 14.0]), 15.0


def test_each_sensor_reads_its_channels_in_the_documented_order():
    from flexarm_ros.core.sensors import exact_values

    Q, Qd = np.array([0.1, 0.2, 9.0]), np.array([0.3, 0.4, 9.0])
    expect = {"joint_position": [0.1, 0.2], "joint_velocity": [0.3, 0.4],
              "tip_deflection": [1.0, 3.0, 2.0, 4.0],               # per link: u, v
              "root_wrench": [5.0, 7.0, 9.0, 6.0, 8.0, 10.0],        # per link: axial, shear, moment
              "tip_acceleration": [11.0, 12.0], "end_effector_pose": [13.0, 14.0, 15.0]}
    for name, values in expect.items():
        np.testing.assert_array_equal(exact_values(name, Q, Qd, _Out, 2), values, err_msg=name)


def test_the_suite_samples_each_sensor_at_its_rate_with_its_shape_and_asks_for_outputs_only_when_needed():
    from flexarm_ros.core.sensors import SensorSuite

    calls = []

    def outputs():
        calls.append(1)
        return _Out

    models = {"joint_position": NoiseParams.make(2, type="none", latency_steps=1),
              "tip_deflection": NoiseParams.make(2, type="none", latency_steps=1),
              "root_wrench": NoiseParams.make(2, type="none", latency_steps=1),
              "joint_velocity": NoiseParams.make(2, type="none")}    # inactive: left out
    every = {"joint_position": 1, "joint_velocity": 1, "tip_deflection": 3, "root_wrench": 3}
    suite = SensorSuite(models, 2, 0.001, every, seed=0)
    assert set(suite.sensors) == {"joint_position", "tip_deflection", "root_wrench"} and suite.needs_outputs
    fresh = []
    for k in range(7):
        suite.after_step(k, np.array([k, -k, 0.0]), np.zeros(3), outputs)
        fresh.append(set(suite.readings.fresh))
    assert fresh[0] == fresh[3] == fresh[6] == {"joint_position", "tip_deflection", "root_wrench"}
    assert fresh[1] == fresh[2] == fresh[4] == {"joint_position"}
    r = suite.readings
    np.testing.assert_array_equal(r.joint_position, [5.0, -5.0])    # one step of latency
    assert r.tip_deflection.shape == (2, 2) and r.root_wrench.shape == (2, 3)
    np.testing.assert_array_equal(r.root_wrench, [[5.0, 7.0, 9.0], [6.0, 8.0, 10.0]])
    assert len(calls) == 3  # at step 0 and at the captures for steps 3 and 6 (steps 2 and 5): once each
    suite.reset()
    assert suite.readings.joint_position is None and suite.readings.fresh == set()
    enc = SensorSuite({"joint_position": NoiseParams.make(2, type="none", counts_per_revolution=100.0)}, 2, 0.001,
                      {"joint_position": 1}, seed=0)
    assert not enc.needs_outputs
    # a sensor `every` does not name samples every step: the derivative of position needs no entry for
    # joint_position (it samples at joint_velocity's rate, 1 here), and a rate of 2 against it is refused
    vel = SensorSuite({"joint_velocity": NoiseParams.make(2, type="none", lowpass_hz=5.0,
                                                          derivative_of_position=True)}, 2, 0.001,
                      {"joint_velocity": 1}, seed=0)
    assert vel.velocity_from_position and vel.sensors["joint_velocity"].every == 1
    with pytest.raises(ConfigError, match="must sample at the same rate"):
        SensorSuite({"joint_velocity": NoiseParams.make(2, type="none", lowpass_hz=5.0, derivative_of_position=True)},
                    2, 0.001, {"joint_velocity": 2}, seed=0)
    with pytest.raises(ConfigError, match="derivative_of_position: joint_position and joint_velocity must sample "
                                          "at the same rate"):
        SensorSuite({"joint_velocity": NoiseParams.make(2, type="none", lowpass_hz=5.0, derivative_of_position=True)},
                    2, 0.001, {"joint_position": 1, "joint_velocity": 2}, seed=0)


def test_more_configuration_errors_name_the_field():
    with pytest.raises(ConfigError, match=r"sensors.joint_position.mean\[1\]: must be finite, got nan"):
        check_noise("joint_position", NoiseParams.make(2, mean=(0.0, float("nan"))), 2)
    check_noise("joint_position", NoiseParams.make(2, mean=-1.0, bias_mean=-1.0), 2)  # offsets may be negative
    with pytest.raises(ConfigError, match=r"sensors.joint_position.bias_stddev\[0\]: must be >= 0, got -1.0"):
        check_noise("joint_position", NoiseParams.make(2, bias_stddev=-1.0), 2)
    with pytest.raises(ConfigError, match="sensors.joint_velocity.derivative_of_position: must be true or false, "
                                          "got 'yes'"):
        check_noise("joint_velocity", NoiseParams.make(2, lowpass_hz=5.0, derivative_of_position="yes"), 2)
    with pytest.raises(ConfigError, match="sensors.joint_position.latency_steps: must be an integer >= 0, got True"):
        check_noise("joint_position", NoiseParams.make(2, latency_steps=True), 2)
    with pytest.raises(ConfigError, match="sensors.joint_position.latency_steps: must be an integer >= 0, got 1.5"):
        check_noise("joint_position", NoiseParams.make(2, latency_steps=1.5), 2)
    with pytest.raises(ConfigError, match=r"sensors.tip_acceleration.mean: need 1 value, got 2"):
        check_noise("tip_acceleration", NoiseParams.make(2), 2)
    ok = NoiseParams.make(2, lowpass_hz=(5.0, 5.0), derivative_of_position=True)
    assert check_noise("joint_velocity", ok, 2) is ok


def test_every_channel_draws_its_own_noise_and_bias():
    assert NoiseParams.make(stddev=0.1).stddev == (0.1,)       # one value per field unless told
    y = readings(sensor(n=2, stddev=1.0), np.zeros((50, 2)))  # white noise alone
    assert np.all(y[:, 0] != y[:, 1])
    s = sensor(n=2, bias_stddev=1.0)                              # the bias alone
    y = readings(s, np.zeros((5, 2)))
    assert s.bias[0] != s.bias[1] and np.all(y[:, 0] == s.bias[0]) and np.all(y[:, 1] == s.bias[1])


def test_a_drift_on_one_channel_adds_to_the_value_and_leaves_the_other_exact():
    x = np.column_stack([np.linspace(1.0, 2.0, 200), np.linspace(-1.0, 1.0, 200)])
    s = Sensor("s", NoiseParams.make(2, dynamic_bias_stddev=(0.5, 0.0), dynamic_bias_correlation_time=(0.1, 0.0)),
               2, np.arange(2), 0.001, 1, np.random.Generator(np.random.PCG64(3)))
    y = readings(s, x)
    np.testing.assert_array_equal(y[:, 1], x[:, 1])
    beta = y[:, 0] - x[:, 0]
    assert beta[0] == 0.0 and np.all(beta[1:] != 0.0)        # β_0 = 0, then the walk
    assert np.abs(beta).max() < 0.5 * math.sqrt(0.1 / 2) * 5  # within 5σ of its stationary spread


@pytest.mark.parametrize("f_c", [0.5, 20.0])
def test_a_lowpass_starts_at_rest_at_its_first_reading_whatever_its_cut_off(f_c):
    """A constant reading through the filter is that constant from the first sample on (no start-up
    transient), and a cut-off below 1 Hz is a filter too (against core.filters.filtered)."""
    from flexarm_ros.core.filters import filtered

    dt = 0.01
    s = sensor(type="none", sample_dt=dt, lowpass_hz=f_c, lowpass_zeta=0.8)
    np.testing.assert_allclose(readings(s, np.full(20, 0.7))[:, 0], 0.7, rtol=0, atol=1e-15)
    x = np.sin(np.arange(300) * 0.05) + 0.3
    s = sensor(type="none", sample_dt=dt, lowpass_hz=f_c, lowpass_zeta=0.8)
    np.testing.assert_allclose(readings(s, x)[:, 0], filtered(x, f_c, 0.8, dt)[0], rtol=0, atol=1e-12)


def test_what_check_noise_accepts_and_what_it_names():
    from flexarm_ros.core.sensors import encoder_step

    check_noise("joint_position", NoiseParams.make(2, counts_per_revolution=4096.0), 2)   # the encoders count
    check_noise("joint_position", NoiseParams.make(2, lowpass_zeta=0.0), 2)   # ζ is unread without a cut-off
    check_noise("joint_velocity", NoiseParams.make(2, lowpass_hz=0.5, derivative_of_position=True), 2)
    with pytest.raises(ConfigError, match=r"sensors.joint_position.lowpass_zeta\[1\]: must be > 0 where lowpass_hz"):
        check_noise("joint_position", NoiseParams.make(2, lowpass_hz=0.5, lowpass_zeta=(0.7, 0.0)), 2)
    with pytest.raises(ConfigError, match="type: must be one of none, gaussian, gaussian_quantized, got 'x'"):
        check_noise("joint_position", NoiseParams.make(2, type="x"), 2)
    np.testing.assert_allclose(encoder_step([1.0, 0.0, 4.0]), [2 * math.pi, 0.0, math.pi / 2], rtol=1e-15)


def test_a_derivative_of_position_differentiates_the_exact_angle_without_an_encoder_model_and_touches_no_other():
    from flexarm_ros.core.filters import filtered
    from flexarm_ros.core.sensors import SensorSuite

    dt = 0.001
    vel = NoiseParams.make(2, type="none", lowpass_hz=30.0, derivative_of_position=True)
    assert not SensorSuite({"joint_velocity": vel}, 2, dt, {"joint_position": 1, "joint_velocity": 1},
                           seed=0).needs_outputs
    suite = SensorSuite({"joint_velocity": vel, "tip_deflection": NoiseParams.make(2, type="none", latency_steps=1)},
                        2, dt, {"joint_position": 1, "joint_velocity": 1, "tip_deflection": 1}, seed=0)
    theta = np.column_stack([np.sin(np.arange(400) * 0.01), 0.5 * np.arange(400) * dt])
    got = []
    for k, th in enumerate(theta):
        suite.after_step(k, np.concatenate([th, [0.0]]), np.zeros(3), lambda: _Out)
        got.append(suite.readings.joint_velocity.copy())
    np.testing.assert_allclose(np.array(got), filtered(theta, 30.0, 0.7071067811865476, dt)[1], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(suite.readings.tip_deflection, [[1.0, 3.0], [2.0, 4.0]])
