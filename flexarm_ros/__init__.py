"""flexarm_ros: a real-time simulator of a planar flexible-link manipulator for ROS 2.

flexarm_ros.core is the physics (no ROS); flexarm_ros.ros the rclpy layer; sim, pd_controller,
offline and figures are the executables.
"""
