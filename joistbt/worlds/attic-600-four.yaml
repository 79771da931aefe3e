# An attic floor framed at 24 in (0.6 m) on centre: four 4 cm joists, 8-12 cm high, 2.0-2.4 m
# long, all across the path (too long to walk around: each is climbed). Between two joists
# the gap is 0.56 m, room for the robot's 0.44 m of feet, fore to aft, and little more.
# Near face of the first 1.0 m ahead (base_footprint along the heading); centres 1.02, 1.62,
# 2.22 and 2.82 m. The goal line is 0.6 m past the last far face.
name: attic-600-four
description: "Attic at 0.6 m on centre: four 4 cm joists (10, 8, 12, 9 cm high) from 1.0 m, climb each in turn"
robot: {x: 0.0, y: 0.0, yaw_deg: 0.0}
joists:
  - {x: 1.02, y: 0.0, yaw_deg: 0, height: 0.10, width: 0.04, length: 2.40}
  - {x: 1.62, y: 0.1, yaw_deg: 0, height: 0.08, width: 0.04, length: 2.00}
  - {x: 2.22, y: -0.1, yaw_deg: 0, height: 0.12, width: 0.04, length: 2.40}
  - {x: 2.82, y: 0.05, yaw_deg: 0, height: 0.09, width: 0.04, length: 2.20}
clutter:
  - {shape: box, x: 1.92, y: 0.8, yaw_deg: 0, size: [0.15, 0.10, 0.06]}
goal: {x: 3.44}
camera: {forward: 0.25, above_body: 0.20, pitch_deg: 75, resolution: [320, 240], rate_hz: 3}
noise: {depth_std_at_1m: 0.0025, dropout: 0.005, reflections: 0.2, bias: 0.0, flying_pixels: 0.3}
latency_s: 0.35
# The L515's IMU (Bosch BMI085) at 200 Hz: datasheet noise densities, a per-run gyro offset
# left after calibration and the datasheet's typical accelerometer zero-g offset.
imu: {rate_hz: 200, gyro_noise_density_dps: 0.014, gyro_bias_dps: 0.1,
      accel_noise_density_ug: 160, accel_bias_mg: 20}
