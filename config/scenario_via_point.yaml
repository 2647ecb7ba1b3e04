# An evaluate scenario (not a sim parameter file): the thick arm tracks a 2 s move through a via point,
# from its configured initial state [pi/2, 0]. rise_time and overshoot still describe the move from the
# initial state to the target, whatever the path (here the via point lies beyond the target on joint 1).
#   python -m flexarm_ros.evaluate --config config/thick_arm.yaml --scenario config/scenario_via_point.yaml \
#       --controller "python -m flexarm_ros.pd_controller --ros-args -p reference_topic:={reference_topic} -p kp:='[5.0, 0.5]' -p kd:='[0.2, 0.02]'" \
#       --out eval_via --max tracking_peak=0.1
# Every key of flexarm_ros.evaluate.Scenario; times are simulation time (s), angles rad, torques N m.
duration: 4.0              # s of simulation time; the sim pauses there (end_time)
tolerance: 5.0e-3          # rad, the settling band around the target
# target: [0.6, -0.8]      # rad; default here: the trajectory's last point
# initial_positions: [0.0, 0.0]   # rad; default: the configuration's
# disturbances:            # torque pulses added to the controller's: [{start: s, end: s, torque: [N m, ...]}]
#   - {start: 3.0, end: 3.2, torque: [1.0, 0.0]}
# payload_mass: 0.5        # kg at the tip of the last link; payload_inertia: kg m^2 about it
trajectory:                # what the controller is to track, as trajectory_msgs/JointTrajectory points: the
                           # initial state is the first point and time counts from t = 0 (JTC's rule);
                           # positions only: linear, + velocities: cubic between points
  - {time_from_start: 1.0, positions: [0.3, -0.4], velocities: [0.45, -0.6]}
  - {time_from_start: 2.0, positions: [0.6, -0.8], velocities: [0.0, 0.0]}
# joint_names: [joint1, joint2]   # of the reference message; default joint1 ... jointN
reference_topic: /flexarm_eval/reference_trajectory   # published reliable, transient local, header stamp 0;
                                                      # {reference_topic} in the controller's command line
sim_params:                # extra sim parameters for this scenario
  link1.damping_ratio: 0.01
  link2.damping_ratio: 0.01
