# How far a joint may be from its reference (FollowJointTrajectory's path and goal tolerances).
# 0: the server's default; -1: no tolerance (erased); > 0: the tolerance. Units of the joint.

string name
float64 position      # rad (revolute) or m (prismatic)
float64 velocity      # rad/s or m/s
float64 acceleration  # rad/s² or m/s²
