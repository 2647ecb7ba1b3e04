"""flexarm_ros.runs."""
