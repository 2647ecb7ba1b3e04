# Quanser Rotary Flexible Link: the SRV02 rotary servo turning the FLEXGAGE module's stainless-steel
# strip in a horizontal plane, one flexible link. Parameter sources (Quanser's SRV02 and Rotary
# Flexible Link user manuals and lab workbooks, as collected in this project's issue #14):
#   strip: free length 0.419 m (another Quanser source: 0.381 m), width 20.83 mm, thickness 0.8128 mm,
#     E = 200 GPa, I = 9.32e-13 m⁴, link mass 0.065 kg;
#   servo: load-side inertia Jeq = 0.00208 kg m² (gear, rotor reflected) + FLEXGAGE module 2e-4 kg m²,
#     viscous Beq = 0.015 N m s/rad (another source: 0.004); motor Rm = 2.6 Ω, kt = km = 7.68e-3,
#     ηm = 0.69, gear Kg = 70, ηg = 0.90; encoder 4096 counts/rev;
#   first mode: 3 Hz "experimentally" (Quanser course material); 2.94 Hz, ζ = 0.034 with the hub held
#     (a student test).
# Choices (docs/lab_arms.md says what the model keeps and drops):
#   - density 9163 kg/m³: the quoted 0.065 kg spread over the free length (A·L = 7.09e-6 m³). A bare
#     stainless strip (7750 kg/m³) would weigh 0.055 kg; the quoted mass is the one Quanser's own model
#     uses (J_link = m L²/3);
#   - the clamp calibrated: a strip clamped perfectly at a rigid root has its first mode, hub held, at
#     3.494 Hz against the measured 2.94 Hz (+19 %); the compliance of the clamp and the FLEXGAGE module is
#     root_stiffness = 4.355 N m/rad, fitted to 2.94 Hz with the hub held (python -m flexarm_ros.identify
#     --config <this file> --hold-joints --frequencies 2.94 --free link1.root_stiffness=0.1:1000); with the
#     hub free (Jeq only) the first mode is then 4.72 Hz (5.55 Hz with the rigid clamp), the frequency a
#     controller meets; the second, 19.2 Hz held (21.9 rigid);
#   - Beq = 0.015 (the servo manual's value) as joint_friction; the motor's back-EMF damping (0.069 N m s/rad
#     at the output) comes from the motor model, as on the real servo;
#   - the motor model is on (voltage commands on ~/voltage_commands; torque commands through a current-
#     mode drive), rotor inertia 0: it is inside Jeq; voltage limit 10 V (the data-acquisition board's
#     ±10 V analog output, assumed; the motor's nominal voltage is lower);
#   - the encoder's 4096 counts/rev quantise joint_states' position (no noise: the encoder counts exactly).
# Start it with
#   ros2 run flexarm_ros sim --ros-args --params-file config/quanser_rotary_flexible_link.yaml
# Works as `--params-file` for `sim` and as `--config` for `offline`, `linearize`, `frequencies`. SI units.
/**:
  ros__parameters:
    # --- the arm (read-only while the node runs) ---
    stiffening: true             # stretch/foreshortening model (u = s − h); false = conventional u = s
    gravity: 0.0                 # m/s² along −Y of the world frame; 0 = horizontal plane (as the lab arm)
    payload_mass: 0.0            # kg, none at the strip's tip
    payload_inertia: 0.0         # kg m²
    links: [link1]               # one link
    link1:
      length: 0.419                # free length, m
      density: 9163.0              # kg/m³: 0.065 kg quoted / (A · L) (see above)
      area: 1.6930624e-05          # m², 20.83 mm × 0.8128 mm
      inertia: 9.32e-13            # m⁴, b h³ / 12
      youngs_modulus: 200.0e+9     # E, Pa (stainless steel)
      poisson_ratio: 0.3           # ν (steel); shear modulus G = E / (2 (1 + ν))
      shear_factor: 0.8333333333333334  # μ, Timoshenko shear coefficient (5/6, rectangular section)
      theory: euler_bernoulli      # euler_bernoulli | timoshenko (L/h = 515: identical)
      modes: 2                     # n, Galerkin shapes per field, 1..12: 2 + the 2 static shapes is converged
      basis: eigen+static          # eigenfunctions + tip-force/moment static shapes | eigen (the paper's)
      rotary_inertia: complete     # Timoshenko: complete ρI(ω+ψ̇)² | paper (ρIψ̇² as printed)
      damping_ratio: 0.034         # modal damping ratio of each clamped-link mode (the measured 0.034, hub held)
      root_stiffness: 4.355        # N m/rad, the clamp's compliance: the measured 2.94 Hz, hub held (see above)
      root_damping: 0.0            # N m s/rad (the measured ζ is in damping_ratio)
      hub_mass: 0.0                # kg (on the base: no effect)
      hub_inertia: 0.00228         # kg m², Jeq 0.00208 + FLEXGAGE module 2e-4
      tip_inertia: 0.0             # kg m², nothing at the tip
      joint_friction: 0.015        # N m s/rad, Beq
    # --- actuator: the SRV02's motor and gearbox (one value per joint) ---
    actuator:
      torque_bandwidth: [0.0]      # Hz, lag of the delivered torque; 0 = none (the armature's L/R ≈ 0.07 ms: negligible)
      resistance: [2.6]            # Ω, Rm
      torque_constant: [7.68e-3]   # N m/A, kt (> 0: the motor model is on)
      back_emf_constant: [7.68e-3] # V s/rad, km
      gear_ratio: [70.0]           # Kg (14 × 5: internal and external gears, high-gear configuration)
      motor_efficiency: [0.69]     # ηm
      gear_efficiency: [0.9]       # ηg
      rotor_inertia: [0.0]         # kg m², motor side; 0: already inside Jeq (hub_inertia)
      voltage_limit: [10.0]        # V, amplifier command range (assumed ±10 V)
      coulomb_friction: [0.0]      # N m at the joint (not given by Quanser)
      coulomb_velocity: [0.01]     # rad/s, linear zone of the Coulomb law
    # --- sensors: the SRV02's encoder (other sensors exact; see docs/lab_arms.md for noisy settings) ---
    sensors:
      joint_position:
        type: none                 # none | gaussian | gaussian_quantized (SDF <noise>)
        counts_per_revolution: [4096.0]  # encoder counts per output revolution (quadrature)
    seed: 0                        # seed of the sensor models' random streams
    publish_ground_truth: true     # exact values on ~/ground_truth/ while a sensor model is on
    # --- simulator (not the arm) ---
    joint_names: [joint1]          # the SRV02's θ
    initial_positions: [0.0]       # rad, at start and after ~/reset (write 0.0, not 0)
    dt: 0.001                    # s, integration step (generalised-α)
    rho_inf: 0.8                 # generalised-α high-frequency spectral radius, 0..1 (1 = trapezoidal)
    max_iterations: 4            # Newton iterations per step, bounds the cost of a step
    publish_rate: 1000.0         # Hz (simulation time) of joint_states and /clock; 1/rate = k·dt
    sensor_rate: 1000.0          # Hz (simulation time) of tip_deflection (the FLEXGAGE reading), root_wrench,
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
    servo_kp: [2.0]              # N m/rad, the built-in servo (position commands, servo trajectories)
    servo_kd: [0.1]              # N m s/rad
    servo_feedforward: true      # add rigid-body inverse-dynamics torques to the servo
    effort_limit: [0.0]          # N m, |τ| clamp of torque commands and the servo (0 = none: the motor's
                                 # voltage limit bounds the torque, 0.92 N m at stall)
    frame_id: world              # frame of pose, acceleration and markers; root link of the URDF
    description_segments: 10     # rigid segments per link in the URDF (`describe`) and deflection_joint_states
    divergence_limit: 0.5        # tip deflection / link length beyond which the state is a fault
