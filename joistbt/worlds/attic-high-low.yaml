# An attic traverse: an 18 cm joist off-centre to the right first (go around it to the left),
# then a long 10 cm joist at 15 deg across the whole way (climb it). Goal past both.
# Near faces (base_footprint along the heading): 1.0 m and about 2.4 m.
name: attic-high-low
description: "Attic: 18 cm joist at 1.0 m off-centre right (go around left), long 10 cm joist at 15 deg (climb)"
robot: {x: 0.0, y: 0.0, yaw_deg: 0.0}
joists:
  - {x: 1.02, y: -0.2, yaw_deg: 0, height: 0.18, width: 0.04, length: 0.83}
  - {x: 2.45, y: 0.3, yaw_deg: 15, height: 0.10, width: 0.04, length: 2.40}
clutter:
  - {shape: box, x: 1.6, y: -1.0, yaw_deg: 30, size: [0.2, 0.1, 0.05]}
goal: {x: 3.4}
camera: {forward: 0.25, above_body: 0.20, pitch_deg: 75, resolution: [320, 240], rate_hz: 3}
noise: {depth_std_at_1m: 0.0025, dropout: 0.005, reflections: 0.2, bias: 0.0, flying_pixels: 0.3}
latency_s: 0.35
# The L515's IMU (Bosch BMI085) at 200 Hz: datasheet noise densities, a per-run gyro offset
# left after calibration and the datasheet's typical accelerometer zero-g offset.
imu: {rate_hz: 200, gyro_noise_density_dps: 0.014, gyro_bias_dps: 0.1,
      accel_noise_density_ug: 160, accel_bias_mg: 20}
