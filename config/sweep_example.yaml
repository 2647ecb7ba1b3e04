# A sweep (python -m flexarm_ros.sweep config/sweep_example.yaml): the README's PD recipe on the thick
# arm, over the payload, the links' damping and a loop delay — is it robust to what I am unsure of?
# 3 × 3 grid × 4 draws = 36 in-process cases; 10.9 s on two cores, Ray's start included
# (bench/results/sweep_example.md); the command exits 1: 24 cases fail by design. Every key:
config: thick_arm.yaml          # the arm: a parameter file (a path, or a shipped config/ file's name)
scenario:                       # evaluate's scenario keys (s of simulation time, rad, N m)
  target: [0.6, -0.8]           # joint targets
  duration: 6.0                 # s
  initial_positions: [1.5707963267948966, 0.0]
  disturbances:                 # torque pulses at the joints: [{start, end, torque: one per joint}]
    - {start: 3.0, end: 3.05, torque: [2.0, 0.2]}
controller:                     # in_process: pd | quanser_lqr | lqg (control.registry; runs.closed_loop, no processes), or
  in_process: pd                # command: "python -m my_pkg.my_node ... {target}" (lockstep over DDS, evaluate)
  kp: [5.0, 0.5]                # pd: N m/rad per joint
  kd: [0.2, 0.02]               # pd: N m s/rad per joint
axes:                           # any sim parameter by its name (what -p NAME:=VALUE sets), or disturbance_scale
  payload_mass: {grid: [0.0, 0.1, 0.2]}           # kg; grid: every value, crossed with the other grid axes
  command_delay_steps: {values: [0, 2, 5]}        # steps of loop delay; values: the same as grid
  link1.damping_ratio: {uniform: [0.002, 0.02]}   # uniform / log_uniform: [low, high], drawn `samples` times
  link2.damping_ratio: {log_uniform: [0.002, 0.02]}
samples: 4                      # draws of the range axes (each crossed with the grid)
sampling: lhs                   # lhs (Latin hypercube: one draw per stratum of each axis) or random
seed: 1                         # the draws and each case's sensor seed (unless seed is an axis)
maxima:                         # fail above (evaluate's --max): any metric of `evaluate --help`
  settling_time: 5.0            # s
  residual_tip_rms: 1.0e-3      # m
  faults: 0
minima: {}                      # fail below (evaluate's --min)
timeout: 300                    # s of wall time per case before it is an error (then retried once)
cases_per_task: 6               # in-process cases per Ray task
search:                         # the gain search (--search): these controller values, log-uniform in [low, high]
  parameters:                   # name: the controller key, [index] for one joint's
    kp[0]: [1.0, 50.0]          # N m/rad
    kp[1]: [0.1, 5.0]
    kd[0]: [0.02, 2.0]          # N m s/rad
    kd[1]: [0.002, 0.2]
  objective: settling_time      # minimise its worst value over the cases (every case must pass)
  trials: 30                    # Optuna TPE trials (seeded by seed), each running every case
