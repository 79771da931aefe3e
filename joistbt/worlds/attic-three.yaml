# An attic traverse through three joists: 10 cm square to the path, 10 cm at -20 deg,
# then an 18 cm one to go around. Near faces about 1.0, 2.6 and 4.2 m ahead.
name: attic-three
description: "Attic: 10 cm joist at 1.0 m, 10 cm joist at -20 deg near 2.6 m (climb both), 18 cm joist at 4.2 m (go around)"
robot: {x: 0.0, y: 0.0, yaw_deg: 0.0}
joists:
  - {x: 1.02, y: 0.0, yaw_deg: 0, height: 0.10, width: 0.04, length: 1.60}
  - {x: 2.62, y: 0.0, yaw_deg: -20, height: 0.10, width: 0.04, length: 1.60}
  - {x: 4.22, y: 0.1, yaw_deg: 0, height: 0.18, width: 0.04, length: 0.83}
clutter:
  - {shape: cylinder, x: 3.3, y: -0.95, radius: 0.05, height: 0.08}
goal: {x: 4.9}
camera: {forward: 0.25, above_body: 0.20, pitch_deg: 75, resolution: [320, 240], rate_hz: 3}
noise: {depth_std_at_1m: 0.0025, dropout: 0.005, reflections: 0.2, bias: 0.0, flying_pixels: 0.3}
latency_s: 0.35
# The L515's IMU (Bosch BMI085) at 200 Hz: datasheet noise densities, a per-run gyro offset
# left after calibration and the datasheet's typical accelerometer zero-g offset.
imu: {rate_hz: 200, gyro_noise_density_dps: 0.014, gyro_bias_dps: 0.1,
      accel_noise_density_ug: 160, accel_bias_mg: 20}
