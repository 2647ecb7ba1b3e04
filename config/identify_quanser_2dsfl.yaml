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
controller: quanser_lqr:rig   # the rig's LQR with its filters, in process (flexarm_ros.control.quanser_lqr),
                              # and its amplifiers' measured current offsets (RIG_CURRENT_OFFSET)
filter:                       # the rig's logger: α through 2 Hz ζ 0.9 (its rate the same filter times s),
  gauge_angle: "2:0.9:euler"  # the hub rate a derivative through the same filter at 40 Hz; forward Euler, as
  theta_dot: "40:0.9:euler"   # the rig runs them (Simulink ode1 at 2 ms: the logged states are that recursion)
compare: theta,gauge_angle    # the channels fitted (their rates follow from them)
dt: 0.0005                    # s, the replay's step, four per controller period: at 2 ms and at 1 ms the replay of
                              # this loop (its 40 Hz rate filter) leaves the stage-1 hub in a 31–38 Hz limit cycle
                              # of 0.10–0.15° RMS that the rig does not have; gone at 0.5 ms (and at 0.25 ms)
set:                          # starting values: the previous calibration's (fitted from this data sheet with the
                              # clamps and modal damping free too — the clamps ran to rigid, the damping ratios and
                              # stage 2's viscous friction were not identifiable — under a 2 ms replay with zoh
                              # filters and no amplifier offset); J12, J22 read as inertias about the stage axes
  link1.tip_inertia: 0.05342  #   (0.1704 − 1.578 × 0.202² = 0.106 as read)
  payload_inertia: 0.00004    #   0.00644 − 0.157 × 0.20185²
  payload_mass: 0.3356
  link1.damping_ratio: 0.00074
  link2.damping_ratio: 0.0
  link1.joint_friction: 4.036
  link2.joint_friction: 0.000101
  link2.hub_inertia: 0.006461
  actuator.coulomb_friction[0]: 0.01755
  actuator.coulomb_friction[1]: 0.1567
free:
  link1.tip_inertia: "0.02:0.2"
  link1.joint_friction: "0.1:20"
  link2.hub_inertia: "0.0003:0.03"
  payload_mass: "0.02:0.5"
  actuator.coulomb_friction[0]: "0:2"
  actuator.coulomb_friction[1]: "0:0.5"
segment: ["0:51"]
check: ["51:102.17"]
max_evaluations: 60
