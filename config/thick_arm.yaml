# The paper's thick (small-slenderness) two-link arm: same sections as the thin arm, L = 0.25 m.
# Works as `--params-file` for `sim` and as `--config` for `offline`. SI units throughout.
/**:
  ros__parameters:
    # --- the arm (read-only while the node runs) ---
    stiffening: true             # stretch/foreshortening model (u = s − h); false = conventional u = s
    gravity: 0.0                 # m/s² along −Y of the world frame; 0 = horizontal plane (the paper)
    payload_mass: 0.0            # kg, point mass at the tip of the last link
    payload_inertia: 0.0         # kg m², rotary inertia of the payload
    links: [link1, link2]          # link names, base to tip; each has a block below
    link1:
      length: 0.25                 # L, m
      density: 2766.7              # ρ, kg/m³ (aluminium)
      area: 3.84e-4                # A, cross-section area, m²
      inertia: 1.5e-7              # I, second moment of area about the bending axis, m⁴
      youngs_modulus: 68.952e+9    # E, Pa
      poisson_ratio: 0.33          # ν; shear modulus G = E / (2 (1 + ν)) (the paper does not give ν)
      shear_factor: 0.8333333333333334  # μ, Timoshenko shear coefficient (5/6, rectangular section)
      theory: euler_bernoulli     # euler_bernoulli | timoshenko
      modes: 2                     # n, Galerkin shapes per field, 1..12: 2 + the 2 static shapes is converged
                                   # (test_accuracy.py; the paper's discretisation: config/paper_*.yaml)
      basis: eigen+static          # eigenfunctions + tip-force/moment static shapes | eigen (the paper's)
      rotary_inertia: complete     # Timoshenko: complete ρI(ω+ψ̇)² | paper (ρIψ̇² as printed)
      damping_ratio: 0.0           # modal damping ratio of each clamped-link mode, - (paper: 0)
      hub_mass: 0.0                # kg, motor mass at the link root
      hub_inertia: 0.0             # kg m², rotor inertia at the joint
      tip_inertia: 0.0             # kg m², rotary inertia at the link tip, turns with its tip section (next motor's stator)
      joint_friction: 0.0          # N m s/rad, viscous joint friction
    link2:
      length: 0.25                 # L, m
      density: 2766.7              # ρ, kg/m³ (aluminium)
      area: 7.3e-5                # A, cross-section area, m²
      inertia: 8.218e-9              # I, second moment of area about the bending axis, m⁴
      youngs_modulus: 68.952e+9    # E, Pa
      poisson_ratio: 0.33          # ν; shear modulus G = E / (2 (1 + ν)) (the paper does not give ν)
      shear_factor: 0.8333333333333334  # μ, Timoshenko shear coefficient (5/6, rectangular section)
      theory: euler_bernoulli     # euler_bernoulli | timoshenko
      modes: 2                     # n, Galerkin shapes per field, 1..12: 2 + the 2 static shapes is converged
                                   # (test_accuracy.py; the paper's discretisation: config/paper_*.yaml)
      basis: eigen+static          # eigenfunctions + tip-force/moment static shapes | eigen (the paper's)
      rotary_inertia: complete     # Timoshenko: complete ρI(ω+ψ̇)² | paper (ρIψ̇² as printed)
      damping_ratio: 0.0           # modal damping ratio of each clamped-link mode, - (paper: 0)
      hub_mass: 0.0                # kg, motor mass at the link root
      hub_inertia: 0.0             # kg m², rotor inertia at the joint
      tip_inertia: 0.0             # kg m², rotary inertia at the link tip, turns with its tip section (next motor's stator)
      joint_friction: 0.0          # N m s/rad, viscous joint friction
    # --- simulator (not the arm) ---
    joint_names: [joint1, joint2]     # one per link, base to tip
    initial_positions: [1.5707963267948966, 0.0]   # rad, at start and after ~/reset (write 0.0, not 0)
    dt: 0.001                    # s, integration step (generalised-α)
    rho_inf: 0.8                 # generalised-α high-frequency spectral radius, 0..1 (1 = trapezoidal)
    max_iterations: 4            # Newton iterations per step, bounds the cost of a step
    publish_rate: 1000.0         # Hz (simulation time) of joint_states and /clock; 1/rate = k·dt
    sensor_rate: 100.0           # Hz (simulation time) of tip_deflection, root_wrench, end_effector_pose,
                                 # tip_acceleration and deflection_joint_states (TF); 1/rate = k·dt; set it to
                                 # publish_rate for a controller that feeds back strain or tip motion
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
    command_timeout: 0.5          # s (simulation time) without a torque command before the watchdog acts; 0 = off
    timeout_action: zero         # zero (torque) | hold (servo to the position at the timeout)
    trajectory_mode: exact       # exact (prescribed motion, torques published) | servo (PD + feed-forward)
    servo_kp: [20.0, 2.0]     # N m/rad per joint
    servo_kd: [0.2, 0.02]       # N m s/rad per joint
    servo_feedforward: true      # add rigid-body inverse-dynamics torques to the servo
    effort_limit: [40.0, 1.0]          # N m per joint, |τ| clamp of torque commands and the servo (0 = none); 2.5× the
                                 # paper manoeuvre's τ1 peak (15.8 N m); τ2 room for controllers (its peak is 0.014 N m)
    frame_id: world              # frame of pose, acceleration and markers; root link of the URDF
    description_segments: 10     # rigid segments per link in the URDF (`describe`) and deflection_joint_states
    divergence_limit: 0.5        # tip deflection / link length beyond which the state is a fault
