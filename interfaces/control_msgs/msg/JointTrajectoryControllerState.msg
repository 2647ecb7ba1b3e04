# What joint_trajectory_controller publishes on ~/controller_state while it runs.

std_msgs/Header header
string[] joint_names
trajectory_msgs/JointTrajectoryPoint reference   # the trajectory's sample now
trajectory_msgs/JointTrajectoryPoint feedback    # the joints' state
trajectory_msgs/JointTrajectoryPoint error       # reference − feedback
trajectory_msgs/JointTrajectoryPoint output      # the command sent to the joints
string[] multi_dof_joint_names
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_reference
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_feedback
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_error
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_output
float64 speed_scaling_factor
