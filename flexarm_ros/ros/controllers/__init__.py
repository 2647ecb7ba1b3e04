"""flexarm_ros.ros.controllers."""
