"""flexarm_ros.cli."""
