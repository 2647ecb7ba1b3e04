"""flexarm_ros.ros.sim."""
