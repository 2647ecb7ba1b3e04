"""Physics core, importable without ROS.

modes (shape functions) → link (one link's constant matrices) → chain (ChainModel: equations of
motion M(Q)Q̈ + h = Bτ and sensor outputs) → integrators (fixed-step generalised-α, Radau
reference) → simulator (one update step with command arbitration); trajectories and config
(ChainParams/LinkParams, ConfigError) beside them.
"""
