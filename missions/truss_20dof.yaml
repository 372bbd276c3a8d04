# Truss inspection, the paper's section 5.2: a 20-DOF arm (L = 0.15 m, 1.5 m long, 45 mm envelope) reaches
# into a truss bay through the four nodes of eqs. 36-39.  The paper does not give the truss; the block below
# is a plain starting geometry, edit it freely.
name: truss-inspection-20dof
description: Paper section 5.2, truss inspection, 20 DOF
seed: 0
manipulator:
  dof: 20
  link_length_m: 0.15
  link_radius_m: 0.0225
  joint_limit_deg: 90
  max_joint_velocity_deg_s: 10
  max_joint_acceleration_deg_s2: 20
ik:
  rho_default: 1.7
  psi_default_deg: 0
environment:
  truss:
    bay_size_m: 0.5
    bays: [2, 1, 1]
    strut_radius_m: 0.01
    diagonals: true
    origin_m: [0.45, -0.05, -0.2]
    rpy_deg: [0, 0, 0]
  clearance_margin_m: 0.01
optimize:
  clearance: true
  variables: [psi, rho]
  method: differential_evolution
  seed: 0
  max_evaluations: 2000
trajectory:
  kind: waypoints
  nodes:
    - {t_s: 0, position_m: [0.75, 0.20, 0.10], direction: [0, 0.7071067811865476, 0.7071067811865476]}
    - {t_s: 5, position_m: [0.70, 0.15, 0.10], direction: [0, 1, 0]}
    - {t_s: 10, position_m: [0.65, 0.25, 0.10], direction: [0, 1, 0]}
    - {t_s: 20, position_m: [0.65, 0.35, 0.10], direction: [0, 1, 0]}
timing:
  mode: toppra
  sample_hz: 50
