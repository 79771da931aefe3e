# The report's robot: a Trossen/Interbotix PhantomX (WidowX-class) hexapod on 18 AX-18A servos.
# Lengths in metres, angles in degrees (fields ending in _deg), masses in kg.
# Sources: Interbotix PhantomX MK-III dimensions (coxa 52, femur 82, tibia 142 mm);
# ROBOTIS AX-18A e-manual (servo facts); Interbotix hexapod ID map (servo wiring).
name: phantomx-ax18
segments: {coxa: 0.052, femur: 0.082, tibia: 0.142}
# Highest body the climb may use. The stock robot walks with the body up to about 0.15 m; the
# legs reach 0.18 m (femur ~20 deg below horizontal, feet 0.10-0.13 m out) and this carries
# the 0.04 m body 0.015 m over joists up to 0.145 m (the report climbs below 0.14 m).
max_body_height: 0.180
# Coxa joints on the body, from the body centre: x ahead, y left, yaw of the leg's outward axis.
legs:
  left_front:   {x:  0.120, y:  0.060, yaw_deg:   45}
  left_middle:  {x:  0.000, y:  0.100, yaw_deg:   90}
  left_back:    {x: -0.120, y:  0.060, yaw_deg:  135}
  right_front:  {x:  0.120, y: -0.060, yaw_deg:  -45}
  right_middle: {x:  0.000, y: -0.100, yaw_deg:  -90}
  right_back:   {x: -0.120, y: -0.060, yaw_deg: -135}
# Joint limits of the kinematic model (deg), at the joint, after direction and offset.
limits_deg:
  coxa:  [-75, 75]
  femur: [-100, 100]
  tibia: [-150, 150]
servo:
  model: AX-18A
  model_number: 18
  counts: 1024          # 0..1023 over range_deg
  range_deg: 300
  center: 512
  no_load_speed_rpm: 97
  stall_torque_nm: 1.8
  continuous_torque_nm: 0.36
  speed_unit_rpm: 0.111 # Moving Speed unit; 0 means "no limit", never "stop"
  mass_kg: 0.0545
  # compliance registers, factory values (AX-18A e-manual, control table 26-29 and 48):
  # torque rises from punch to the limit over compliance_slope counts beyond the margin
  compliance_margin: 1
  compliance_slope: 32
  punch: 32
# Servo wiring: which Dynamixel ID drives which joint, the sign of the joint
# against the servo's counts, and the servo angle (deg) at the joint's zero.
servos:
  right_front_coxa:   {id: 1,  direction: 1, offset_deg: 0}
  left_front_coxa:    {id: 2,  direction: 1, offset_deg: 0}
  right_front_femur:  {id: 3,  direction: 1, offset_deg: 0}
  left_front_femur:   {id: 4,  direction: -1, offset_deg: 0}
  right_front_tibia:  {id: 5,  direction: 1, offset_deg: 0}
  left_front_tibia:   {id: 6,  direction: -1, offset_deg: 0}
  right_back_coxa:    {id: 7,  direction: 1, offset_deg: 0}
  left_back_coxa:     {id: 8,  direction: 1, offset_deg: 0}
  right_back_femur:   {id: 9,  direction: 1, offset_deg: 0}
  left_back_femur:    {id: 10, direction: -1, offset_deg: 0}
  right_back_tibia:   {id: 11, direction: 1, offset_deg: 0}
  left_back_tibia:    {id: 12, direction: -1, offset_deg: 0}
  right_middle_coxa:  {id: 13, direction: 1, offset_deg: 0}
  left_middle_coxa:   {id: 14, direction: 1, offset_deg: 0}
  right_middle_femur: {id: 15, direction: 1, offset_deg: 0}
  left_middle_femur:  {id: 16, direction: -1, offset_deg: 0}
  right_middle_tibia: {id: 17, direction: 1, offset_deg: 0}
  left_middle_tibia:  {id: 18, direction: -1, offset_deg: 0}
# Torso box (m) and masses (kg): about 2.2 kg in all, as the report's robot with battery and L515.
# mass_kg is the torso with battery, electronics, camera and the six coxa servos; each leg adds
# its femur servo + bracket (coxa link), tibia servo + bracket (femur link) and the tibia.
body: {length: 0.26, width: 0.14, thickness: 0.04, mass_kg: 1.20,
       coxa_link_mass_kg: 0.065, femur_link_mass_kg: 0.065, tibia_link_mass_kg: 0.04}
# Nominal stand: base_link 0.15 m above the floor puts the camera (0.20 m above base_link) at the
# report's 0.35 m; each foot 0.13 m out from its coxa joint along the mount yaw. Sitting: the
# body 0.035 m up (its bottom 0.015 m off the floor), feet 0.19 m out (femurs raised ~55 deg).
stance: {height: 0.15, foot_radius: 0.13, sit_height: 0.035, sit_radius: 0.19}
# Collision sizes (m) for the simulator's URDF and the climb planner's clearances: the foot a
# sphere whose bottom is the IK foot point, the tibia a cylinder, the femur a bar (0.030 m high,
# 0.024 m wide: 0.017 m covers its side view at any leg yaw), from each centre line.
collision: {foot_radius: 0.010, tibia_radius: 0.010, femur_radius: 0.017}
