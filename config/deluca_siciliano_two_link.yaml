# De Luca & Siciliano's two-link flexible arm, a standard test arm of the flexible-manipulator
# literature (A. De Luca, B. Siciliano, "Closed-form dynamic model of planar multilink lightweight
# robots", IEEE Trans. SMC 21(4), 1991; the same data in their later trajectory-control papers):
#   ρ = 0.2 kg/m, l1 = l2 = 0.5 m, EI = 1 N m² on both links; hub mass at joint 2 mh2 = 1 kg,
#   hub inertias Jh1 = Jh2 = 0.1 kg m²; payload mp = 0.1 kg, Jp = 5e-4 kg m².
# The paper gives ρ (per length) and EI only; here they are an aluminium strip with the same
# products: density 2700 kg/m³ × area 7.4074e-5 m² = 0.2 kg/m, E 70 GPa × I 1.4286e-11 m⁴ = 1 N m²
# (48.7 mm × 1.52 mm). Axial and shear stiffness follow from that section (the paper's model has
# neither); they sit far above the bending modes. Start it with
#   ros2 run flexarm_ros sim --ros-args --params-file config/deluca_siciliano_two_link.yaml
# Works as `--params-file` for `sim` and as `--config` for `offline`. SI units throughout.
/**:
  ros__parameters:
    # --- the arm (read-only while the node runs) ---
    stiffening: true             # stretch/foreshortening model (u = s − h); false = conventional u = s
    gravity: 0.0                 # m/s² along −Y of the world frame; 0 = horizontal plane (the paper)
    payload_mass: 0.1            # kg, mp
    payload_inertia: 0.0005      # kg m², Jp
    links: [link1, link2]          # link names, base to tip; each has a block below
    link1:
      length: 0.5                  # l, m
      density: 2700.0              # kg/m³; × area = ρ = 0.2 kg/m
      area: 7.4074074e-05          # m² (48.7 mm × 1.52 mm strip)
      inertia: 1.4285714e-11       # m⁴; × E = EI = 1 N m²
      youngs_modulus: 70.0e+9      # E, Pa (aluminium)
      poisson_ratio: 0.33          # ν; shear modulus G = E / (2 (1 + ν)) (the paper does not give ν)
      shear_factor: 0.8333333333333334  # μ, Timoshenko shear coefficient (5/6, rectangular section)
      theory: euler_bernoulli     # euler_bernoulli | timoshenko
      modes: 2                     # n, Galerkin shapes per field, 1..12: 2 + the 2 static shapes is converged
                                   # (test_accuracy.py; the paper's discretisation: config/paper_*.yaml)
      basis: eigen+static          # eigenfunctions + tip-force/moment static shapes | eigen (the paper's)
      rotary_inertia: complete     # Timoshenko: complete ρI(ω+ψ̇)² | paper (ρIψ̇² as printed)
      damping_ratio: 0.0           # modal damping ratio of each clamped-link mode, - (paper: 0)
      hub_mass: 0.0                # kg (on the base: no effect)
      hub_inertia: 0.1             # kg m², Jh1
      tip_inertia: 0.0             # kg m², rotary inertia at the link tip, turns with its tip section (next motor's stator)
      joint_friction: 0.0          # N m s/rad, viscous joint friction
    link2:
      length: 0.5                  # l, m
      density: 2700.0              # kg/m³; × area = ρ = 0.2 kg/m
      area: 7.4074074e-05          # m² (48.7 mm × 1.52 mm strip)
      inertia: 1.4285714e-11       # m⁴; × E = EI = 1 N m²
      youngs_modulus: 70.0e+9      # E, Pa (aluminium)
      poisson_ratio: 0.33          # ν; shear modulus G = E / (2 (1 + ν)) (the paper does not give ν)
      shear_factor: 0.8333333333333334  # μ, Timoshenko shear coefficient (5/6, rectangular section)
      theory: euler_bernoulli     # euler_bernoulli | timoshenko
      modes: 2                     # n, Galerkin shapes per field, 1..12: 2 + the 2 static shapes is converged
                                   # (test_accuracy.py; the paper's discretisation: config/paper_*.yaml)
      basis: eigen+static          # eigenfunctions + tip-force/moment static shapes | eigen (the paper's)
      rotary_inertia: complete     # Timoshenko: complete ρI(ω+ψ̇)² | paper (ρIψ̇² as printed)
      damping_ratio: 0.0           # modal damping ratio of each clamped-link mode, - (paper: 0)
      hub_mass: 1.0                # kg, mh2 (the motor of joint 2)
      hub_inertia: 0.1             # kg m², Jh2
      tip_inertia: 0.0             # kg m², rotary inertia at the link tip, turns with its tip section (next motor's stator)
      joint_friction: 0.0          # N m s/rad, viscous joint friction
    # --- simulator (not the arm) ---
    joint_names: [joint1, joint2]     # one per link, base to tip
    initial_positions: [0.0, 0.0] # rad, at start and after ~/reset (write 0.0, not 0)
    dt: 0.001                    # s, integration step (generalised-α)
    rho_inf: 0.8                 # generalised-α high-frequency spectral radius, 0..1 (1 = trapezoidal)
    max_iterations: 4            # Newton iterations per step, bounds the cost of a step
    publish_rate: 1000.0         # Hz (simulation time) of joint_states and /clock; 1/rate = k·dt
    sensor_rate: 1000.0          # Hz (simulation time) of tip_deflection, root_wrench, end_effector_pose,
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
    servo_kp: [20.0, 10.0]       # N m/rad per joint
    servo_kd: [4.0, 1.0]         # N m s/rad per joint
    servo_feedforward: true      # add rigid-body inverse-dynamics torques to the servo
    effort_limit: [10.0, 5.0]    # N m per joint, |τ| clamp of torque commands and the servo (0 = none); the arm is
                                 # soft: 1 N m at joint 1 bends link 1 by ~75 mm at rest (docs/linear.md)
    frame_id: world              # frame of pose, acceleration and markers; root link of the URDF
    description_segments: 10     # rigid segments per link in the URDF (`describe`) and deflection_joint_states
    divergence_limit: 0.5        # tip deflection / link length beyond which the state is a fault
