# A mission as a new user writes it from the README: a 24-DOF arm (L = 0.1 m, 1.2 m long, 40 mm envelope)
# among a plate, a ball and a post given as primitives, stowed in a coil behind its base at the start and
# back there at the end.  Its guided retreat took 79-103 s before the motion check was compiled and certified
# (the box and the cylinder were measured in numpy, state by state, in OMPL's simplification).
name: user-clutter-24dof
description: A 24-DOF arm among a plate, a ball and a post, from a stowed coil and back
seed: 0
manipulator:
  dof: 24
  link_length_m: 0.1
  link_radius_m: 0.02
  joint_limit_deg: 90
  max_joint_velocity_deg_s: 10
  max_joint_acceleration_deg_s2: 20
environment:
  primitives:
    - {kind: box, name: plate, size_m: [0.6, 0.02, 0.5], origin_m: [0.75, 0.22, 0.2]}
    - {kind: sphere, name: ball, radius_m: 0.1, origin_m: [0.65, -0.2, 0.35]}
    - {kind: cylinder, name: post, radius_m: 0.03, length_m: 0.8, origin_m: [0.55, 0.0, 0.1]}
  clearance_margin_m: 0.01
optimize:
  clearance: true
trajectory:
  kind: waypoints
  start:
    joints_deg: [0, 75, 27.27, 0, 0, 27.27, 27.27, 0, 0, 27.27, 27.27, 0, 0, 27.27, 27.27, 0, 0, 27.27, 27.27, 0, 0, 27.27, 27.27, 0]
  end: start
  nodes:
    - {t_s: 0, position_m: [0.8, 0.05, 0.3], direction: [1, 0, 0]}
    - {t_s: 5, position_m: [0.8, 0.1, 0.15], direction: [1, 0, 0]}
timing:
  mode: toppra
  sample_hz: 20
