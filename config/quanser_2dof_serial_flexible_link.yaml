# Quanser 2-DOF Serial Flexible Link, CALIBRATED on a real rig's closed-loop run (Quanser's LQR, 102 s at
# 500 Hz, test/data/quanser_2dsfl/, MIT): the data-sheet preset (quanser_2dof_serial_flexible_link_datasheet.yaml,
# its sources there) with the values `identify` fitted on the whole run, from the data sheet's values, in two
# rounds of scans and fit (config/identify_quanser_2dsfl.yaml; ~25 min on a 2-core VM):
#   python -m flexarm_ros.identify --job config/identify_quanser_2dsfl.yaml --out-dir calib
# Replayed whole in closed loop through the rig's LQR, its amplifiers' current offsets, its gauges' late start
# and its forward-Euler filters at a 0.5 ms step, RMS error per half, data sheet → this file (test_calibration.py
# checks these):
#   0–51 s:      stage 1 hub 0.312° → 0.197°, deflection 32.5 % → 19.1 %; stage 2 hub 1.438° → 0.236°, deflection 59.5 % → 18.6 %
#   51–102.17 s: stage 1 hub 0.293° → 0.191°, deflection 26.6 % → 18.5 %; stage 2 hub 1.480° → 0.235°, deflection 59.1 % → 18.3 %
# Cross-checked (the job's two folds: each half fitted on the other alone, scans included), on the half left out:
#   0–51 s (fitted on 51–102 s): hubs 0.197° / 0.237°, deflections 19.1 % / 18.8 %
#   51–102 s (fitted on 0–51 s): hubs 0.192° / 0.235°, deflections 18.7 % / 18.3 %
# The calibration issue's goals, each half fitted on the other: hubs ≤ 0.25° and deflections ≤ 25 %, met both ways.
# The job weighs each channel's error against its goal (a hub at 0.25° like a deflection at 25 %); weighed alike,
# the hubs were 1/40–1/270 of the cost, and the previous preset missed them by 0.01–0.04° (docs/lab_arms.md).
# What the fit says (the values below are effective ones: they make this rig's run, not a CAD model):
#   - stage 1's hub is damped by 3.6 N m s/rad of viscous friction (the data sheet's B11 is 4.0) on top of a
#     Coulomb level of 0.92 N m with a breakaway of 0.97 N m: it sticks between moves, as the rig's does;
#   - the amplifiers (the data sheet's constants, V_MAX 28 V) never reach their speed ceiling in this run, so
#     the fit cannot see their resistance: stage 1's is held at the data-sheet preset's 11 Ω. The rig's own
#     currents agree: at its top rates it still delivers its commands (0.69 A at 1.41 rad/s), which needs
#     R ≤ 16.4 Ω (the previous fit's 20.6 Ω, which traded viscous friction for a ceiling, did not);
#   - the root strain gauges read 1.302 / 1.249 × the nominal beam's root moment (their sensitivity,
#     sensors.root_wrench.scale_factor; stage 2's correlates with the end-effector's mass at −0.99);
#   - the clamps are rigid (an earlier fit ran root_stiffness to its upper bounds: not identifiable);
#   - stage 2 moves with 0.2 N m s/rad of viscous friction (the quoted B21 = 1.5 would take more than the
#     amplifier's 1.04 N m at the rig's rates: the job's scan of 0 … 1.5 keeps 0.2 on every fold) and a Coulomb
#     level of 0.063 N m;
#   - the end-effector 0.277 kg (quoted 0.157), stage 1 carries stage 2's body with 0.0454 kg m² about its centre;
#   - some values sit at their bounds and are effective only: stage 1's hub inertia at 0.2 kg m² (quoted 0.0635),
#     stage 2's at 0.0003, stage 1's Stribeck velocity at 0.5 rad/s; the links' structural damping is not pinned
#     by this run (stage 1's ratio 3.6e-10 ± 0.006, written 0).
# Start it with
#   ros2 run flexarm_ros sim --ros-args --params-file config/quanser_2dof_serial_flexible_link.yaml
# Works as `--params-file` for `sim` and as `--config` for `offline`, `linearize`, `frequencies`. SI units.
/**:
  ros__parameters:
    # --- the arm (read-only while the node runs) ---
    stiffening: true             # stretch/foreshortening model (u = s − h); false = conventional u = s
    gravity: 0.0                 # m/s² along −Y of the world frame; 0 = horizontal plane (as the lab arm)
    payload_mass: 0.27704        # kg, the end-effector (fitted; quoted 0.157)
    payload_inertia: 0.00004        # kg m², about its centre: J22 0.00644 − 0.157 × 0.20185²
    links: [link1, link2]        # stage 1, stage 2
    link1:
      length: 0.202                 # m, root gauge to tip load
      density: 7850.0              # kg/m³, steel (assumed)
      area: 9.6774e-05              # m², 76.2 mm × 1.27 mm
      inertia: 1.300723e-11         # m⁴, b h³ / 12
      youngs_modulus: 2.068e+11    # E, Pa
      poisson_ratio: 0.3           # ν (steel); shear modulus G = E / (2 (1 + ν))
      shear_factor: 0.8333333333333334  # μ, Timoshenko shear coefficient (5/6, rectangular section)
      theory: euler_bernoulli      # euler_bernoulli | timoshenko (L/h > 150: identical)
      modes: 2                     # n, Galerkin shapes per field, 1..12: 2 + the 2 static shapes is converged
      basis: eigen+static          # eigenfunctions + tip-force/moment static shapes | eigen (the paper's)
      rotary_inertia: complete     # Timoshenko: complete ρI(ω+ψ̇)² | paper (ρIψ̇² as printed)
      damping_ratio: 0.0           # modal damping ratio (fitted: 3.6e-10 ± 0.006, none)
      hub_mass: 0.0                 # kg, on the base: no effect
      hub_inertia: 0.19956         # kg m², hub: Kg²·Jm + fixture (fitted, at its bound; quoted 0.0635)
      tip_inertia: 0.045445        # kg m², stage 2's body about its centre (fitted; J12 − m L²: 0.106)
      joint_friction: 3.6284       # N m s/rad, hub viscous damping (fitted; quoted 4.0)
    link2:
      length: 0.20185               # m, stage 2's beam
      density: 7850.0              # kg/m³, steel (assumed)
      area: 3.38709e-05             # m², 38.1 mm × 0.889 mm
      inertia: 2.2307403e-12        # m⁴, b h³ / 12
      youngs_modulus: 2.068e+11    # E, Pa
      poisson_ratio: 0.3           # ν (steel); shear modulus G = E / (2 (1 + ν))
      shear_factor: 0.8333333333333334  # μ, Timoshenko shear coefficient (5/6, rectangular section)
      theory: euler_bernoulli      # euler_bernoulli | timoshenko (L/h > 150: identical)
      modes: 2                     # n, Galerkin shapes per field, 1..12: 2 + the 2 static shapes is converged
      basis: eigen+static          # eigenfunctions + tip-force/moment static shapes | eigen (the paper's)
      rotary_inertia: complete     # Timoshenko: complete ρI(ω+ψ̇)² | paper (ρIψ̇² as printed)
      damping_ratio: 0.011788       # modal damping ratio (fitted)
      hub_mass: 1.578               # kg, stage 2's body at stage 1's tip (motor, harmonic drive, fixture)
      hub_inertia: 0.0003          # kg m², hub (fitted, at its bound; quoted Kg²·Jm + fixture 0.00302)
      tip_inertia: 0.0              # kg m², the end-effector: payload_inertia
      joint_friction: 0.2          # N m s/rad, held (quoted 1.5): the job's scan of 0 … 1.5 chose 0.2 (docs/lab_arms.md)
    # --- actuator: the current-mode amplifiers (the data sheet's constants, V_MAX 28 V; the resistance held)
    #     and the harmonic drives' friction (fitted) ---
    actuator:
      torque_constant: [0.119, 0.0232]     # N m/A, Kt of the motors (data sheet)
      back_emf_constant: [0.119, 0.0232]   # V s/rad, Km (data sheet)
      gear_ratio: [100.0, 50.0]            # harmonic drives (data sheet)
      motor_efficiency: [0.75, 0.75]       # the data sheet's torque per amp 0.75·Kt·Kg: 8.925, 0.87 N m/A
      voltage_limit: [28.0, 28.0]          # V, the amplifiers' output V_MAX: the drive's speed ceiling
      resistance: [11.0, 11.0]             # Ω, the data-sheet preset's, held: the run never reaches the ceiling
                                           # R·i + Km·Kg·θ̇ = V_MAX that they set (the rig's currents: R ≤ 16.4 Ω)
      coulomb_friction: [0.92348, 0.063044]   # N m at the joint, stage 1 and 2 (fitted): stage 1's holds its hub
      coulomb_velocity: [0.01, 0.01]       # rad/s, the Coulomb law's linear zone (solved in the implicit step)
      static_friction: [0.9711, 0.0]       # N m, stage 1's breakaway at rest (fitted; stage 2: none)
      stribeck_velocity: [0.5, 0.1]        # rad/s, where a breakaway falls to the Coulomb level
    # --- sensors: the motors' encoders through the gears, the gauges' sensitivity (docs/lab_arms.md) ---
    sensors:
      joint_position:
        type: none                 # none | gaussian | gaussian_quantized (SDF <noise>)
        counts_per_revolution: [409600.0, 204800.0]  # 4096 × 100, 4096 × 50: 1.534e-5, 3.07e-5 rad per count
      root_wrench:                 # the root strain gauges: they read 1.3024 / 1.2487 × the nominal beam's
        scale_factor: [1.3024, 1.2487]   # moment (fitted: their sensitivity, docs/lab_arms.md)
        # To read what the rig's logger stores (the gauge angle α = M(0)·L/(3EI) through a 2 Hz, ζ 0.9
        # filter; Quanser's controller filters its own inputs, so leave these off for a controller under test):
        # lowpass_hz: [2.0, 2.0]
        # lowpass_zeta: [0.9, 0.9]
      # and the hub rates as the logger differentiates its encoders:
      # joint_velocity:
      #   derivative_of_position: true
      #   lowpass_hz: [40.0, 40.0]
      #   lowpass_zeta: [0.9, 0.9]
    seed: 0                        # seed of the sensor models' random streams
    publish_ground_truth: true     # exact values on ~/ground_truth/ while a sensor model is on
    # --- simulator (not the arm) ---
    joint_names: [joint1, joint2]  # stage 1 (shoulder), stage 2 (elbow)
    initial_positions: [0.0, 0.0]  # rad, at start and after ~/reset (write 0.0, not 0)
    dt: 0.001                    # s, integration step (generalised-α)
    rho_inf: 0.8                 # generalised-α high-frequency spectral radius, 0..1 (1 = trapezoidal)
    max_iterations: 4            # Newton iterations per step, bounds the cost of a step
    publish_rate: 1000.0         # Hz (simulation time) of joint_states and /clock; 1/rate = k·dt
    sensor_rate: 1000.0          # Hz (simulation time) of tip_deflection (the strain gauges' reading), root_wrench,
                                 # end_effector_pose, tip_acceleration and deflection_joint_states
    marker_rate: 30.0            # Hz (simulation time) of ~/markers for RViz, 0 = off
    diagnostics_rate: 1.0        # Hz (wall time) of /diagnostics
    real_time_factor: 1.0        # simulated s per wall s; 0 = as fast as possible (use with /clock)
    lockstep: false              # wait for the controller instead of the wall clock (docs/lockstep.md)
    lockstep_period: 0.0         # s of simulation time between lockstep wait points, a multiple of 1/publish_rate; 0 = every joint_states sample
    lockstep_timeout: 1.0        # s of wall time to wait for the controller's answer, then lockstep_timeout_action
    lockstep_timeout_action: hold  # hold the last command | zero torque | pause
    command_delay_steps: 0       # lockstep: each answer applied this many steps after its state (loop delay = steps · dt)
    end_time: 0.0                # s of simulation time at which the run pauses; 0 = run on
    thread_priority: 0           # SCHED_FIFO priority 1–99 of the stepping thread in real time (needs
                                 # CAP_SYS_NICE / an rtprio limit, else a warning); 0 = normal scheduling
    publish_clock: true          # publish /clock with the simulation time
    start_paused: false          # start paused; ~/step advances one dt, ~/pause false resumes
    command_timeout: 0.5         # s (simulation time) without a torque or voltage command before the watchdog acts; 0 = off
    timeout_action: zero         # zero (torque, or zero volts) | hold (servo to the position at the timeout)
    trajectory_mode: exact       # exact (prescribed motion, torques published) | servo (PD + feed-forward)
    servo_kp: [50.0, 5.0]        # N m/rad, the built-in servo (position commands, servo trajectories)
    servo_kd: [5.0, 0.5]         # N m s/rad
    servo_feedforward: true      # add rigid-body inverse-dynamics torques to the servo
    effort_limit: [0.0, 0.0]     # N m, |τ| clamp of torque commands and the servo (0 = none; the amplifiers'
                                 # current limits are not given: set them here, torque = 8.925 / 0.87 N m per A)
    frame_id: world              # frame of pose, acceleration and markers; root link of the URDF
    description_segments: 10     # rigid segments per link in the URDF (`describe`) and deflection_joint_states
    divergence_limit: 0.0875     # tip deflection / link length beyond which the state is a fault: tan 5°, the
                                 # safety limit of stage 1 (stage 2's is 7.5°; one limit serves both links here)
