# The report's Experiment 4, Test 3 (Table 2.5): joist 1.0 m ahead, 0 deg, 18 cm high.
# "1.0 m away" is read as base_footprint to the joist's near face along the robot's heading,
# so x is that distance plus half the width measured along the heading.
name: paper-test-3
description: "Table 2.5 Test 3: 18 cm joist at 1.0 m, 0 deg; too high to climb (>= 0.14 m): sidestep"
robot: {x: 0.0, y: 0.0, yaw_deg: 0.0}
joists:
  - {x: 1.0200, y: 0.0, yaw_deg: 0, height: 0.18, width: 0.04, length: 0.83}
goal: {x: 1.72}
# The L515 as mounted in the report: 0.25 m ahead of and 0.20 m above base_link, pitch 75 deg.
camera: {forward: 0.25, above_body: 0.20, pitch_deg: 75, resolution: [320, 240], rate_hz: 3}
# L515 precision (about 2.5 mm at 1 m), a few dropouts, some floor reflections in front of
# the joist (the report's Figure 2.7), and flying pixels at depth edges (an estimate: a third
# of the pixels within 2 px of an edge return a range between its two sides).
noise: {depth_std_at_1m: 0.0025, dropout: 0.005, reflections: 0.2, bias: 0.0, flying_pixels: 0.3}
# Depth-to-cloud (0.2 s) and line detection (0.15 s) delays; set 1.85 for the report's grid map.
latency_s: 0.35
# The L515's IMU (Bosch BMI085) at 200 Hz: datasheet noise densities, a per-run gyro offset
# left after calibration and the datasheet's typical accelerometer zero-g offset.
imu: {rate_hz: 200, gyro_noise_density_dps: 0.014, gyro_bias_dps: 0.1,
      accel_noise_density_ug: 160, accel_bias_mg: 20}
