# Truss inspection, the paper's section 5.2: a 20-DOF arm (L = 0.15 m, 1.5 m long, 45 mm envelope) reaches
# into a truss bay through the four nodes of eqs. 36-39.  The paper does not give the truss: this one has two
# 0.5 m bays with 10 mm struts and diagonals; the four nodes lie inside the first bay, the base outside, and the
# arm enters through the y = -0.1 m face.  With the default psi and rho the arm runs through the bay's corner
# post at every node; the clearance search keeps it more than 10 mm off.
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
  # Two 0.5 m bays along x, one across, 10 mm struts, a diagonal on every outer face.  The four nodes lie in
  # the first bay, x 0.35..0.85, y -0.1..0.4, z -0.15..0.35; the base stays outside, 0.35 m before its near
  # face.  The arm crosses into the bay through its y = -0.1 face, below that face's diagonal and past the
  # corner post at x = 0.35: the default arm (psi 0, rho 1.7) runs through that post at every node (3 to 28 mm
  # deep), the clearance search keeps about 29 mm or more at every node and between them
  # (benchmarks/search_speed.py).
  truss:
    bay_size_m: 0.5
    bays: [2, 1, 1]
    strut_radius_m: 0.01
    diagonals: true
    origin_m: [0.35, -0.1, -0.15]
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
  # Stowed: the arm coiled into a loop in the x-z plane behind its base, the way it rides on the servicer
  # between tasks: the first U-joint turns it 75 deg up, every other one bends it a further 33.3 deg, so it
  # curls up and back over the base (x -0.48..0.04 m, z up to 0.39 m) and its tool ends below the base,
  # pointing forward.  Every link stays more than 0.3 m short of the truss' near face (x = 0.35 m) and the
  # coil's closest links are 76 mm apart.  The arm uncoils, crosses into the bay, inspects, and coils back.
  start:
    joints_deg: [0, 75, 33.33, 0, 0, 33.33, 33.33, 0, 0, 33.33, 33.33, 0, 0, 33.33, 33.33, 0, 0, 33.33, 33.33, 0]
  end: start
  nodes:
    - {t_s: 0, position_m: [0.75, 0.20, 0.10], direction: [0, 0.7071067811865476, 0.7071067811865476]}
    - {t_s: 5, position_m: [0.70, 0.15, 0.10], direction: [0, 1, 0]}
    - {t_s: 10, position_m: [0.65, 0.25, 0.10], direction: [0, 1, 0]}
    - {t_s: 20, position_m: [0.65, 0.35, 0.10], direction: [0, 1, 0]}
timing:
  mode: toppra
  sample_hz: 20
