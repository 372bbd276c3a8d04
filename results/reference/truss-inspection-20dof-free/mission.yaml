# The truss inspection of truss_20dof.yaml on a free-floating servicer with its attitude control off while the
# arm works, as while capturing or inspecting: every joint motion turns and shifts the base, since linear and
# angular momentum are conserved.  The servicer is a 1200 kg bus, about 1.4 m across, its centre of mass 0.7 m
# behind the arm's mount U1; the arm has 3 kg links (aluminium tubes with their joint drives) and carries a
# 2 kg inspection camera at T.  The truss stays fixed in the inertial frame (the base frame at t = 0, the arm
# stowed), and the four nodes are points in space: the planner re-targets them in the drifted base frame until
# the tool meets them, and keeps the clearance margin against the truss where it really is, in the approach and
# the retreat too.  (On a 400 kg bus unfolding the arm turns the base by 11 deg before it reaches the truss,
# and no approach the planners find keeps the margin there: the plan fails, saying so.)
name: truss-inspection-20dof-free
description: Paper section 5.2, truss inspection, 20 DOF, on a free-floating 1200 kg servicer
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
  mass_kg: 1200
  # a 1.4 x 1.2 x 1.2 m box of 1200 kg: m (b^2 + c^2) / 12 about each axis
  inertia_kgm2: [288, 340, 340]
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
  # Stowed as in truss_20dof.yaml: the arm coiled over its base.  Unfolding it turns the servicer by about
  # 7 deg before the arm reaches the truss, so the approach is checked where the base really is and the
  # nodes are re-targeted from where the approach leaves it; the retreat coils the arm back.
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
