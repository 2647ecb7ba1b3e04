"""ROS 2 layer: the only part of flexarm_ros that imports rclpy."""
