"""flexarm_ros: a real-time simulator of a planar flexible-link manipulator for ROS 2.

Layers (docs/architecture.md): core (the physics, no ROS), runs (scenarios, metrics, run data,
offline runs, plots; no ROS), ros (the rclpy layer: ros.sim the node, ros.controllers the examples),
harness (processes and ROS domains for evaluate, the tests and the benchmarks), cli (the executables'
shared argument handling). The executables, one thin module each: sim, pd_controller, lqr_controller,
evaluate, record, plot, offline, figures, describe, linearize, frequencies.
"""
