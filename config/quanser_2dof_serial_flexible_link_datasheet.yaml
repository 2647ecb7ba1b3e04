# Quanser 2-DOF Serial Flexible Link: two flexible steel stages in series, each turned by a DC motor
# through a harmonic drive, in a horizontal plane. Parameter sources (Quanser's 2-DOF Serial Flexible
# Link user manual and lab workbook, as collected in this project's issue #14):
#   stage 1 beam 76.2 mm × 1.27 mm, 0.202 m from the root strain gauge to the tip load;
#   stage 2 beam 38.1 mm × 0.889 mm, 0.20185 m; E = 2.068e11 Pa; gear ratios 100 and 50;
#   hub inertias (Kg²·Jm + fixture) 0.0635 and 0.00302 kg m²; stage 1 carries stage 2 as a 1.578 kg
#   tip body of 0.1704 kg m² link-side inertia (CAD); stage 2 an end-effector of 0.157 kg, 0.0064 kg m²;
#   hub viscous damping 4.0 and 1.5 N m s/rad; torque per amp 8.925 and 0.87 N m/A (0.75·Kt·Kg);
#   encoders 1024 lines ×4 on the motor (1.534e-5 and 3.07e-5 rad per count at the output);
#   safety limits ±5° and ±7.5° of link deflection.
# Choices (docs/lab_arms.md says what the model keeps and drops):
#   - steel density 7850 kg/m³ (not given); the beams' own masses, 0.153 and 0.054 kg, come from it;
#   - stage 2's body: 1.578 kg as link2's hub mass (at stage 1's tip); J12 = 0.1704 kg m² is an inertia about
#     stage 1's axis (Quanser's lumped model turns a rigid link about the hub), so link1's tip inertia, about
#     the body's own centre, is 0.1704 − 1.578 × 0.202² = 0.106; likewise the end-effector's J22 = 0.00644 is
#     0.157 × 0.20185² (0.0064) about stage 2's axis, leaving 4e-5 about its centre. The calibrated preset
#     (quanser_2dof_serial_flexible_link.yaml) is this file fitted to a real rig's run;
#   - the drives are current-controlled amplifiers (torque commands) with the data sheet's motor constants
#     (config_2dslf.m: V_MAX 28 V, Kt = Km, Kg): a command's current is delivered until the supply voltage
#     runs out; hub damping as joint_friction;
#   - encoders: 409600 and 204800 counts per output revolution (4096 × gear ratio), no noise.
# Start it with
#   ros2 run flexarm_ros sim --ros-args --params-file config/quanser_2dof_serial_flexible_link_datasheet.yaml
# Works as `--params-file` for `sim` and as `--config` for `offline`, `linearize`, `frequencies`. SI units.
/**:
  ros__parameters:
    # --- the arm (read-only while the node runs) ---
    stiffening: true             # stretch/foreshortening model (u = s − h); false = conventional u = s
    gravity: 0.0                 # m/s² along −Y of the world frame; 0 = horizontal plane (as the lab arm)
    payload_mass: 0.157          # kg, the end-effector
    payload_inertia: 0.00004     # kg m², about its centre (J22 0.00644 − 0.157 × 0.20185²)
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
      damping_ratio: 0.01          # modal damping ratio of each clamped-link mode (not given; a steel strip's order)
      hub_mass: 0.0                 # kg, on the base: no effect
      hub_inertia: 0.0635           # kg m², hub: Kg²·Jm + fixture
      tip_inertia: 0.106            # kg m², stage 2's body about its centre (J12 0.1704 − 1.578 × 0.202²)
      joint_friction: 4.0           # N m s/rad, hub viscous damping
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
      damping_ratio: 0.01          # modal damping ratio of each clamped-link mode (not given; a steel strip's order)
      hub_mass: 1.578               # kg, stage 2's body at stage 1's tip (motor, harmonic drive, fixture)
      hub_inertia: 0.00302          # kg m², hub: Kg²·Jm + fixture
      tip_inertia: 0.0              # kg m², the end-effector: payload_inertia
      joint_friction: 1.5           # N m s/rad, hub viscous damping
    # --- actuator: the amplifiers, current-mode (a current command, tracked until the 28 V supply runs out
    #     against R·i + the back-EMF Km·Kg·θ̇: the drive's speed ceiling); the data sheet's constants ---
    actuator:
      torque_constant: [0.119, 0.0232]     # N m/A, Kt of the motors (Kt1, Kt2)
      back_emf_constant: [0.119, 0.0232]   # V s/rad, Km (Km1, Km2)
      gear_ratio: [100.0, 50.0]            # harmonic drives (Kg1, Kg2)
      motor_efficiency: [0.75, 0.75]       # the data sheet's torque per amp 0.75·Kt·Kg: 8.925, 0.87 N m/A
      voltage_limit: [28.0, 28.0]          # V, the amplifiers' output V_MAX (speed ceiling 2.35 rad/s at no load)
      resistance: [11.0, 11.0]             # Ω, armature and amplifier (not given): stage 1's from the rig's speed
                                           # ceiling, (V_MAX − Km·Kg·1.48 rad/s) / 0.94 A; stage 2 never reaches
                                           # its ceiling in the rig's runs below 22 Ω (1.2 A at 1.1 rad/s)
    # --- sensors: the motors' encoders through the gears (other sensors exact; docs/lab_arms.md) ---
    sensors:
      joint_position:
        type: none                 # none | gaussian | gaussian_quantized (SDF <noise>)
        counts_per_revolution: [409600.0, 204800.0]  # 4096 × 100, 4096 × 50: 1.534e-5, 3.07e-5 rad per count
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
