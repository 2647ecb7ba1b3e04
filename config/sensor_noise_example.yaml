# Sensor and actuator models for a two-joint arm, as an overlay: give it after the arm's file,
#   ros2 run flexarm_ros sim --ros-args --params-file config/thin_arm.yaml \
#       --params-file config/sensor_noise_example.yaml
# Every sensor has the fields of SDF's <noise> element (type, mean, stddev, bias_mean, bias_stddev,
# dynamic_bias_stddev, dynamic_bias_correlation_time, precision), latency_steps and a second-order
# low-pass (lowpass_hz, 0: none; lowpass_zeta; shown on joint_velocity, off elsewhere); the joint
# encoders also counts_per_revolution, joint_velocity also derivative_of_position. Per-joint sensors (joint_position, joint_velocity, tip_deflection,
# root_wrench) take one value per joint (link); tip_acceleration and end_effector_pose one value.
# The formulas are in flexarm_ros/core/sensors.py and docs/sensors_actuators.md. While any model is
# on, the exact values are published under ~/ground_truth/ (publish_ground_truth). The values below
# are an industrial arm's order of magnitude, not a datasheet. SI units.
/**:
  ros__parameters:
    seed: 1                        # seed of every sensor's random stream: the same seed, the same readings
    publish_ground_truth: true     # exact joint_states and sensor topics on ~/ground_truth/
    sensors:
      joint_position:              # the joint encoders, rad
        type: gaussian             # none | gaussian | gaussian_quantized
        mean: [0.0, 0.0]           # rad, mean of the white noise
        stddev: [0.0, 0.0]         # rad, white noise (an encoder has none: it counts)
        bias_mean: [0.0, 0.0]      # rad, mean of the per-run bias (a zero offset)
        bias_stddev: [1.0e-4, 1.0e-4]  # rad, spread of the per-run zero offset (homing error)
        dynamic_bias_stddev: [0.0, 0.0]  # rad/√s, drift intensity
        dynamic_bias_correlation_time: [0.0, 0.0]  # s, drift correlation time (0: no drift)
        precision: [0.0, 0.0]      # rad, quantisation (type gaussian_quantized only)
        counts_per_revolution: [16384.0, 16384.0]  # 14-bit encoders: 0.38 mrad per count
        latency_steps: 1           # the reading is 1 step (1 ms at dt = 1e-3) old
      joint_velocity:              # rad/s (a drive's filtered velocity estimate)
        type: gaussian
        mean: [0.0, 0.0]
        stddev: [2.0e-3, 2.0e-3]   # rad/s
        bias_mean: [0.0, 0.0]
        bias_stddev: [0.0, 0.0]
        dynamic_bias_stddev: [0.0, 0.0]
        dynamic_bias_correlation_time: [0.0, 0.0]
        precision: [0.0, 0.0]
        latency_steps: 2           # filtering delay
        lowpass_hz: [0.0, 0.0]     # Hz, a second-order low-pass on the reading (0: none)
        lowpass_zeta: [0.7071, 0.7071]  # its damping ratio (Butterworth)
        derivative_of_position: false  # true: the filter's derivative of the encoder reading instead
      tip_deflection:              # m, u(L) and v(L) of each link (an optical or strain-based tip sensor)
        type: gaussian_quantized
        mean: [0.0, 0.0]
        stddev: [1.0e-4, 1.0e-4]   # m
        bias_mean: [0.0, 0.0]
        bias_stddev: [2.0e-4, 2.0e-4]  # m, calibration offset per run
        dynamic_bias_stddev: [0.0, 0.0]
        dynamic_bias_correlation_time: [0.0, 0.0]
        precision: [1.0e-5, 1.0e-5]  # m, the converter's step
        latency_steps: 0
      root_wrench:                 # the root strain gauges: axial N, shear N, moment N m, each link
        type: gaussian
        mean: [0.0, 0.0]
        stddev: [0.05, 0.05]       # N or N m
        bias_mean: [0.0, 0.0]
        bias_stddev: [0.1, 0.1]    # a gauge bridge's offset
        dynamic_bias_stddev: [0.01, 0.01]  # per √s: thermal drift of the bridge
        dynamic_bias_correlation_time: [60.0, 60.0]  # s
        precision: [0.0, 0.0]
        latency_steps: 0
      tip_acceleration:            # m/s², world frame x, y (a MEMS accelerometer at the tip)
        type: gaussian
        mean: 0.0
        stddev: 0.02               # m/s²
        bias_mean: 0.0
        bias_stddev: 0.05          # m/s², turn-on bias
        dynamic_bias_stddev: 0.002 # m/s²/√s, bias instability
        dynamic_bias_correlation_time: 300.0  # s
        precision: 0.0
        latency_steps: 1
      end_effector_pose:           # x m, y m, angle rad, world frame (an external tracker)
        type: gaussian
        mean: 0.0
        stddev: 5.0e-4             # m (and rad)
        bias_mean: 0.0
        bias_stddev: 0.0
        dynamic_bias_stddev: 0.0
        dynamic_bias_correlation_time: 0.0
        precision: 0.0
        latency_steps: 10          # 10 ms: a camera's processing delay
    actuator:
      torque_bandwidth: [200.0, 200.0]  # Hz, the current loop's bandwidth (delivered torque lags)
      coulomb_friction: [0.0, 0.0]      # N m at the joint (the thin arm is frictionless in the paper)
      coulomb_velocity: [0.01, 0.01]    # rad/s
