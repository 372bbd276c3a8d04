# Threading a 40-DOF arm (L = 0.075 m, 1.5 m long, 30 mm envelope) into a three-bay truss: the arm enters
# the truss's end face 0.12 m below its centre, clear of the face's diagonal, and its tool inspects the
# inside of the second and third bays, turning once towards a side face.  The arm must stay inside the
# 0.4 m square tube over the last 0.7 to 0.9 m of its length.
name: thread-40dof
description: A 40-DOF arm threading along the inside of a three-bay truss
seed: 0
manipulator:
  dof: 40
  link_length_m: 0.075
  link_radius_m: 0.015
  joint_limit_deg: 90
  max_joint_velocity_deg_s: 10
  max_joint_acceleration_deg_s2: 20
ik:
  rho_default: 1.7
  psi_default_deg: 0
environment:
  truss:
    bay_size_m: 0.4
    bays: [3, 1, 1]
    strut_radius_m: 0.01
    diagonals: true
    origin_m: [0.3, -0.2, -0.08]    # spans x 0.3..1.5, y -0.2..0.2, z -0.08..0.32
    rpy_deg: [0, 0, 0]
  clearance_margin_m: 0.01
optimize:
  clearance: true
  variables: [psi, rho]
  method: differential_evolution
  max_evaluations: 3000
trajectory:
  kind: waypoints
  nodes:
    - {t_s: 0, position_m: [1.22, 0.00, 0.05], direction: [1, 0, 0]}
    - {t_s: 6, position_m: [1.15, 0.08, 0.08], direction: [1, 0, 0]}
    - {t_s: 12, position_m: [1.08, 0.10, 0.10], direction: [0, 1, 0]}
    - {t_s: 18, position_m: [1.00, -0.05, 0.12], direction: [1, 1, 0]}
    - {t_s: 24, position_m: [1.12, -0.08, 0.06], direction: [1, 0, 0]}
timing:
  mode: toppra
  sample_hz: 20
