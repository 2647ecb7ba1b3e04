"""Processes and ROS domains for whatever runs the simulator from outside: evaluate, the tests, the
benchmarks (and sweeps). No rclpy: a child process brings its own."""
