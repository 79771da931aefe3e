# A mixed attic: two joists 0.6 m on centre (10 and 12 cm: climb), a junction box between
# them off the path; a wide bay (a trimmed opening) holding a short 18 cm beam, 0.6 m long,
# across the path and off-centre right (too high: go around it, to the left); then a run of
# two joists at -15 deg, 0.6 m on centre across them (8 and 11 cm: square up, climb), with a
# vent pipe between them off the path. The climb threshold is 0.14 m (max_climb_height).
# Near faces along the heading: 1.0, 1.6, 2.705 (beam), 3.579 and 4.2 m. The second yawed
# joist is centred 0.6 / cos 15 deg = 0.6212 m beyond the first along the path.
name: attic-mixed
description: "Mixed attic: 10 and 12 cm joists 0.6 m apart (climb), 18 cm beam off-centre right (go around), two joists at -15 deg 0.6 m apart (climb), clutter between"
robot: {x: 0.0, y: 0.0, yaw_deg: 0.0}
joists:
  - {x: 1.02, y: 0.0, yaw_deg: 0, height: 0.10, width: 0.04, length: 2.00}
  - {x: 1.62, y: 0.05, yaw_deg: 0, height: 0.12, width: 0.04, length: 2.20}
  - {x: 2.75, y: -0.15, yaw_deg: 0, height: 0.18, width: 0.09, length: 0.60}
  - {x: 3.6, y: 0.0, yaw_deg: -15, height: 0.08, width: 0.04, length: 2.00}
  - {x: 4.2212, y: 0.0, yaw_deg: -15, height: 0.11, width: 0.04, length: 2.00}
clutter:
  - {shape: box, x: 1.32, y: 0.75, yaw_deg: 0, size: [0.15, 0.10, 0.06]}
  - {shape: cylinder, x: 3.70, y: -0.8, radius: 0.05, height: 0.10}
goal: {x: 4.85}
camera: {forward: 0.25, above_body: 0.20, pitch_deg: 75, resolution: [320, 240], rate_hz: 3}
noise: {depth_std_at_1m: 0.0025, dropout: 0.005, reflections: 0.2, bias: 0.0, flying_pixels: 0.3}
latency_s: 0.35
# The L515's IMU (Bosch BMI085) at 200 Hz: datasheet noise densities, a per-run gyro offset
# left after calibration and the datasheet's typical accelerometer zero-g offset.
imu: {rate_hz: 200, gyro_noise_density_dps: 0.014, gyro_bias_dps: 0.1,
      accel_noise_density_ug: 160, accel_bias_mg: 20}
