# An attic traverse: a climbable 10 cm joist, then an 18 cm one set off-centre to the left,
# so going around it to the right is the shorter way. The goal line lies past both.
# Near faces (base_footprint along the heading): 1.0 m and 2.6 m.
name: attic-low-high
description: "Attic: 10 cm joist at 1.0 m (climb), 18 cm joist at 2.6 m off-centre left (go around right)"
robot: {x: 0.0, y: 0.0, yaw_deg: 0.0}
joists:
  - {x: 1.02, y: 0.0, yaw_deg: 0, height: 0.10, width: 0.04, length: 1.60}
  - {x: 2.62, y: 0.15, yaw_deg: 0, height: 0.18, width: 0.04, length: 0.83}
clutter:
  - {shape: cylinder, x: 1.9, y: 0.95, radius: 0.05, height: 0.08}
goal: {x: 3.3}
camera: {forward: 0.25, above_body: 0.20, pitch_deg: 75, resolution: [320, 240], rate_hz: 3}
noise: {depth_std_at_1m: 0.0025, dropout: 0.005, reflections: 0.2, bias: 0.0, flying_pixels: 0.3}
latency_s: 0.35
# The L515's IMU (Bosch BMI085) at 200 Hz: datasheet noise densities, a per-run gyro offset
# left after calibration and the datasheet's typical accelerometer zero-g offset.
imu: {rate_hz: 200, gyro_noise_density_dps: 0.014, gyro_bias_dps: 0.1,
      accel_noise_density_ug: 160, accel_bias_mg: 20}
