# ros2_control controllers for the simulated arm (launch/ros2_control.launch.xml; docs/ros2_control.md).
# The hardware is joint_state_topic_hardware_interface/JointStateTopicSystem over the sim's topics
# (the <ros2_control> block `describe --ros2-control position|effort` writes); joints joint1, joint2 as
# in every shipped parameter file. Units SI: rad, rad/s, N m; rates Hz of the controller_manager's clock
# (/clock: use_sim_time).
controller_manager:
  ros__parameters:
    update_rate: 200            # Hz: read the sim's state and write a command this often
    use_sim_time: true          # the sim's /clock
    joint_state_broadcaster:    # /joint_states (and /dynamic_joint_states) from the state interfaces
      type: joint_state_broadcaster/JointStateBroadcaster
    joint_trajectory_controller:        # position command interfaces: the sim's servo tracks the reference
      type: joint_trajectory_controller/JointTrajectoryController
    effort_trajectory_controller:       # effort command interfaces: JTC's PID closes the loop on torques
      type: joint_trajectory_controller/JointTrajectoryController
    effort_controller:                  # effort command interfaces: torques as given (std_msgs/Float64MultiArray)
      type: effort_controllers/JointGroupEffortController

joint_trajectory_controller:
  ros__parameters:
    joints: [joint1, joint2]
    command_interfaces: [position]
    state_interfaces: [position, velocity]
    allow_nonzero_velocity_at_trajectory_end: false

effort_trajectory_controller:
  ros__parameters:
    joints: [joint1, joint2]
    command_interfaces: [effort]
    state_interfaces: [position, velocity]
    gains:                      # N m/rad and N m s/rad: the sim's own servo defaults (servo_kp, servo_kd)
      joint1: {p: 2000.0, d: 400.0, i: 0.0}
      joint2: {p: 2000.0, d: 400.0, i: 0.0}

effort_controller:
  ros__parameters:
    joints: [joint1, joint2]
