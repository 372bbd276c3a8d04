# The truss inspection of truss_20dof.yaml on a free-floating servicer with its attitude control off while the
# arm works, as while capturing or inspecting: every joint motion turns and shifts the base, since linear and
# angular momentum are conserved.  The servicer is a 400 kg bus, about 1.4 m across, its centre of mass 0.7 m
# behind the arm's mount U1; the arm has 3 kg links (aluminium tubes with their joint drives) and carries a
# 2 kg inspection camera at T.  The truss stays fixed in the inertial frame (the base frame at t = 0), and
# the four nodes are points in space: the planner re-targets them in the drifted base frame until the tool
# meets them, and keeps the clearance margin against the truss where it really is.
name: truss-inspection-20dof-free
description: Paper section 5.2, truss inspection, 20 DOF, on a free-floating 400 kg servicer
seed: 0
manipulator:
  dof: 20
  link_length_m: 0.15
  link_radius_m: 0.0225
  joint_limit_deg: 90
  max_joint_velocity_deg_s: 10
  max_joint_acceleration_deg_s2: 20
  link_mass_kg: 3.0
  payload_kg: 2.0
base:
  free_floating: true
  mass_kg: 400
  # a 1.4 x 1.2 x 1.2 m box of 400 kg: m (b^2 + c^2) / 12 about each axis
  inertia_kgm2: [96, 113.3, 113.3]
  com_m: [-0.7, 0.0, 0.0]
ik:
  rho_default: 1.7
  psi_default_deg: 0
environment:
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
  targets_frame: inertial
  nodes:
    - {t_s: 0, position_m: [0.75, 0.20, 0.10], direction: [0, 0.7071067811865476, 0.7071067811865476]}
    - {t_s: 5, position_m: [0.70, 0.15, 0.10], direction: [0, 1, 0]}
    - {t_s: 10, position_m: [0.65, 0.25, 0.10], direction: [0, 1, 0]}
    - {t_s: 20, position_m: [0.65, 0.35, 0.10], direction: [0, 1, 0]}
timing:
  mode: toppra
  sample_hz: 20
