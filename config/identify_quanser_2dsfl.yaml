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
gauge_start: [1.0, 0.2]       # s: the rig switches its gauges in late (their bias removal): the logged gauge
                              # angles are exactly 0 until 1.004 s (stage 1) and 0.204 s (stage 2), two samples
                              # of the logger's filter after 1.0 and 0.2 s, then rise from 0; the LQR saw the same
                              # 0 (replayed without it, the first 3 s score 0.89° / 0.79° on the hubs, 0.20° with)
compare:                      # the channels fitted (their rates follow from them), each error weighed against its
  theta: [568.0, 93.0]        # goal: a hub at 0.25° RMS costs what a deflection at 25 % of its signal does, so
  gauge_angle: 1.0            # w = (0.25 · spread / 0.25°)², the hubs' spreads (RMS about the mean) 23.8° / 9.65°
                              # (weighed alike, the hubs' 0.27° were 1/40–1/270 of the cost: the fit ignored them)
dt: 0.0005                    # s, the replay's step, four per controller period: at 2 ms and at 1 ms the replay of
                              # this loop (its 40 Hz rate filter) leaves the stage-1 hub in a 31–38 Hz limit cycle
                              # of 0.10–0.15° RMS that the rig does not have; gone at 0.5 ms (and at 0.25 ms)
jacobian_step: 0.02            # of each parameter's bounds: the stage-1 hub sticks or slips from one replay to the
                              # next (a breakaway friction), so a local slope says nothing (docs/calibration.md)
set:                          # starting values the data sheet does not give (everything else is the data sheet's)
  actuator.coulomb_friction[0]: 0.3    # N m, a guess: the drives' friction is not quoted
  actuator.coulomb_friction[1]: 0.05
  actuator.static_friction[0]: 0.6     # N m, the breakaway's lower bound
scan:                         # before each fit, each value replayed and the cheapest kept (on that fit's segments)
  link2.joint_friction: [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.5, 1.0, 1.5]  # N m s/rad, held: the fit cannot see it
free:
  link1.tip_inertia: "0.02:0.2"
  link1.hub_inertia: "0.03:0.2"
  link1.joint_friction: "0.1:20"
  link2.hub_inertia: "0.0003:0.03"
  payload_mass: "0.02:0.5"
  link1.damping_ratio: "0:0.1"
  link2.damping_ratio: "0:0.1"
  actuator.coulomb_friction[0]: "0:2"
  actuator.coulomb_friction[1]: "0:0.5"
  actuator.static_friction[0]: "0.6:3"
  actuator.stribeck_velocity[0]: "0.02:0.5"
  sensors.root_wrench.scale_factor[0]: "0.7:2.5"
  sensors.root_wrench.scale_factor[1]: "0.7:2.5"
# held, not fitted: stage 1's amplifier resistance, the data sheet preset's 11 Ω. The run never reaches the
# speed ceiling it sets (R·i + Km·Kg·θ̇ = 28 V): scanned over 11 … 26 Ω its cost is the same to 4 digits at 11
# and 14 Ω and rises from 17 Ω, and a fit left it at 6.2 Ω, undetermined. The rig's own currents agree: at its
# top rates it still delivers its commands (0.69 A at 1.41 rad/s), which needs R ≤ 16.4 Ω (docs/lab_arms.md)
segment: ["0:51", "51:102.17"]   # the two halves: cross-validated (each fitted on the other), then fitted together
cross_validate: true
passes: 2                     # two rounds of scans and fit, the second from the first's values (from the data sheet
                              # one round of 150 replays ends short of the minimum, and its scans judge a poor model)
max_evaluations: 250          # replays per round: the fit meets its tolerance (ftol) in the second one
