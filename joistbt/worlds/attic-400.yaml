# An attic floor framed at 16 in (0.4 m) on centre: five 4 cm joists, 9 cm high (a 2x4 on
# edge), 2.0 m long. The gap between two joists is 0.36 m, shorter than the robot's 0.44 m
# of feet fore to aft: it cannot stand between two joists, only straddle them (feet on both
# sides or on the tops), or refuse before its first climb.
# Near face of the first 1.0 m ahead; centres 1.02 to 2.62 m. Goal 0.6 m past the last.
name: attic-400
description: "Attic at 0.4 m on centre: five 9 cm joists, 0.36 m gaps (shorter than the feet span): straddle or refuse"
robot: {x: 0.0, y: 0.0, yaw_deg: 0.0}
joists:
  - {x: 1.02, y: 0.0, yaw_deg: 0, height: 0.09, width: 0.04, length: 2.00}
  - {x: 1.42, y: 0.0, yaw_deg: 0, height: 0.09, width: 0.04, length: 2.00}
  - {x: 1.82, y: 0.0, yaw_deg: 0, height: 0.09, width: 0.04, length: 2.00}
  - {x: 2.22, y: 0.0, yaw_deg: 0, height: 0.09, width: 0.04, length: 2.00}
  - {x: 2.62, y: 0.0, yaw_deg: 0, height: 0.09, width: 0.04, length: 2.00}
goal: {x: 3.24}
camera: {forward: 0.25, above_body: 0.20, pitch_deg: 75, resolution: [320, 240], rate_hz: 3}
noise: {depth_std_at_1m: 0.0025, dropout: 0.005, reflections: 0.2, bias: 0.0, flying_pixels: 0.3}
latency_s: 0.35
# The L515's IMU (Bosch BMI085) at 200 Hz: datasheet noise densities, a per-run gyro offset
# left after calibration and the datasheet's typical accelerometer zero-g offset.
imu: {rate_hz: 200, gyro_noise_density_dps: 0.014, gyro_bias_dps: 0.1,
      accel_noise_density_ug: 160, accel_bias_mg: 20}
