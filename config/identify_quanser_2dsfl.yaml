# identify job: the Quanser 2-DOF Serial Flexible Link's measured closed-loop run (a real rig, MIT, see
# test/data/quanser_2dsfl/README.md) against the data-sheet preset, fitted on 0–51 s, checked on 51–102 s.
#   python -m flexarm_ros.identify --job config/identify_quanser_2dsfl.yaml --out-dir calib/
# Paths are relative to this file. Every key is an `identify` option (python -m flexarm_ros.identify --help).
recording: ../test/data/quanser_2dsfl/lqr_full_f32.npz
config: quanser_2dof_serial_flexible_link_datasheet.yaml
map:                          # channel: one source per stage (X1, X2 rows: [θ, α, θ̇, α̇], filtered by the rig)
  theta: X1[:,0],X2[:,0]
  gauge_angle: X1[:,1],X2[:,1]
  theta_dot: X1[:,2],X2[:,2]
  gauge_rate: X1[:,3],X2[:,3]
  setpoint: r1,r2
controller: quanser_lqr       # the rig's LQR with its filters, in process (flexarm_ros.control.quanser_lqr)
filter:                       # the rig's logger: α through 2 Hz ζ 0.9 (its rate the same filter times s),
  gauge_angle: "2:0.9"        # the hub rate a derivative through the same filter at 40 Hz
  theta_dot: "40:0.9"
compare: theta,gauge_angle    # the channels fitted (their rates follow from them)
dt: 0.002                     # s, the replay's step (the controller's period); at 1 ms the held-out RMS moves < 2 %
                              # (0.366° → 0.368°, 22.8 → 23.2 %, 0.293° → 0.298°, 21.2 → 21.0 %)
set:                          # starting values: J12, J22 read as inertias about the stage axes (see lab_arms.md)
  link1.tip_inertia: 0.106    # 0.1704 − 1.578 × 0.202²
  payload_inertia: 0.00004    # 0.00644 − 0.157 × 0.20185²
  link1.root_stiffness: 300.0 # compliant clamps, started stiff (3EI/L of the beams: 40 and 6.9 N m/rad)
  link2.root_stiffness: 30.0
free:
  link1.root_stiffness: "10:1e4"
  link2.root_stiffness: "0.1:1e3"
  link1.tip_inertia: "0.02:0.2"
  link1.joint_friction: "0.1:20"
  link2.joint_friction: "0.0001:5"
  link2.hub_inertia: "0.0003:0.03"
  payload_mass: "0.02:0.5"
  link1.damping_ratio: "0:0.3"
  link2.damping_ratio: "0:0.3"
  actuator.coulomb_friction[0]: "0:2"
  actuator.coulomb_friction[1]: "0:0.5"
segment: ["0:51"]
check: ["51:102.17"]
max_evaluations: 400
