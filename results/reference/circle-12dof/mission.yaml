# The circle of the paper's section 5.1: a 12-DOF arm (L = 1/6 m, 1 m long) moves its tool a quarter circle
# of radius 0.15 m about (0.3, 0.3, 0.5) m in five segments.  The nodes follow the cubic spacing that the
# paper's Table 2 used; the tool direction is the one Table 2 reached at its first row.
name: circle-12dof
description: Paper section 5.1, quarter circle, 12 DOF
seed: 0
manipulator:
  dof: 12
  link_length_m: 0.16666666666666666
  link_radius_m: 0.025
  joint_limit_deg: 90
  max_joint_velocity_deg_s: 10
  max_joint_acceleration_deg_s2: 20
ik:
  rho_default: 1.7
  psi_default_deg: 0
trajectory:
  kind: circle
  center_m: [0.3, 0.3, 0.5]
  radius_m: 0.15
  start_angle_deg: 0
  sweep_deg: 90
  segments: 5
  duration_s: 10
  spacing: cubic
  direction: [0.483, -0.085, 0.872]   # normalized on load
timing:
  mode: schedule
  sample_hz: 20
