# A clutter mission for benchmarks/plan_time.py (issue 20): a 24-DOF arm (L = 0.1 m, 1.2 m long) holds its
# tool at two points among five primitives, a plate above, a ball, a post, a block and a second ball; two nodes,
# no approach or retreat, timed by toppra.  Run it with --no-report.
name: clutter-24dof
description: Two nodes among five primitives, 24 DOF (benchmark)
seed: 0
manipulator:
  dof: 24
  link_length_m: 0.1
  link_radius_m: 0.015
  joint_limit_deg: 90
  max_joint_velocity_deg_s: 10
  max_joint_acceleration_deg_s2: 20
ik:
  rho_default: 1.7
  psi_default_deg: 0
environment:
  primitives:
    - {kind: box, name: plate, size_m: [0.6, 0.6, 0.02], origin_m: [0.55, 0.0, 0.5]}
    - {kind: sphere, name: ball, radius_m: 0.08, origin_m: [0.4, 0.05, 0.15]}
    - {kind: cylinder, name: post, radius_m: 0.03, length_m: 0.8, origin_m: [0.62, 0.32, 0.05]}
    - {kind: box, name: block, size_m: [0.2, 0.2, 0.2], origin_m: [0.3, 0.35, -0.15]}
    - {kind: sphere, name: ball 2, radius_m: 0.07, origin_m: [0.55, -0.3, 0.12]}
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
    - {t_s: 0, position_m: [0.8, 0.15, 0.25], direction: [1, 0, 0]}
    - {t_s: 10, position_m: [0.8, -0.15, 0.25], direction: [1, 0, 0]}
timing:
  mode: toppra
  sample_hz: 20
