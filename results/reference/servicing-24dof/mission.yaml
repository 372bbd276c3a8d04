# Servicing: a 24-DOF arm (L = 0.125 m, 1.5 m long, 40 mm envelope) rides on the servicer and inspects a
# propellant tank through the top face of the client's truss, with the client's antenna and a solar panel close
# around it.  The base frame: x ahead of the servicer, z up.
#
# What is where:
# - the truss: one 0.5 m bay with 10 mm struts and a diagonal on every face, x 0.70..1.20, y -0.89..-0.39,
#   z -1.22..-0.72, ahead, to the right of and below the base; the arm works just above its top face
#   (z = -0.72), 22 mm from its struts at the last node;
# - the tank: lying across the bay along y, inside it (radius 0.15 m, 0.4 m long, its top at z = -0.76, 40 mm
#   under the top face);
# - the antenna: a 16 mm mast standing 0.5 m on the top face's front edge (x 0.72, y -0.49), its 0.2 m dish on
#   top (z -0.22) facing the servicer, 35 mm from the arm where the arm passes it;
# - the solar panel: the servicer's wing, folded down under the arm's first half, 0.8 m x 0.5 m, 20 mm thick,
#   in the plane y = -0.07 (x -0.10..0.70, z -0.65..-0.15), 22 mm below the arm's middle links.
#
# The four nodes look down through the top face at the tank from above its near half, the tool 13-220 mm over
# the top face.  The arm starts coiled behind its base (turned 40 deg to the right), reaches over the panel and
# past the dish to the first node, and coils back at the end.
#
# A clear plan exists: each node has a joint solution clear by 22 mm or more (85, 64, 35 and 22 mm: the
# margin + 12 mm), and the straight joint motions between consecutive ones, from the coil to the first and from
# the last back to the coil, are clear by 22 mm or more (tests/test_mission.py holds those solutions).  The
# default arm (psi 0, rho 1.7) comes within 5 mm of the dish at the third node.
name: servicing-24dof
description: A 24-DOF arm inspecting a tank inside a truss bay, past an antenna and over a solar panel
seed: 0
manipulator:
  dof: 24
  link_length_m: 0.125
  link_radius_m: 0.02
  joint_limit_deg: 90
  max_joint_velocity_deg_s: 10
  max_joint_acceleration_deg_s2: 20
ik:
  rho_default: 1.7
  psi_default_deg: 0
environment:
  truss:
    bay_size_m: 0.5
    bays: [1, 1, 1]
    strut_radius_m: 0.01
    diagonals: true
    origin_m: [0.70, -0.89, -1.22]
    rpy_deg: [0, 0, 0]
  primitives:
    - {kind: cylinder, name: tank, radius_m: 0.15, length_m: 0.4, origin_m: [0.95, -0.64, -0.91],
       rpy_deg: [90, 0, 0]}
    - {kind: cylinder, name: antenna mast, radius_m: 0.008, length_m: 0.5, origin_m: [0.72, -0.49, -0.47]}
    - {kind: cylinder, name: antenna dish, radius_m: 0.1, length_m: 0.012, origin_m: [0.706, -0.49, -0.22],
       rpy_deg: [0, 90, 0]}
    - {kind: box, name: solar panel, size_m: [0.8, 0.02, 0.5], origin_m: [0.30, -0.07, -0.40]}
  clearance_margin_m: 0.01
optimize:
  clearance: true
  variables: [psi, rho]
  method: differential_evolution
  seed: 0
  max_evaluations: 2000
trajectory:
  kind: waypoints
  # Stowed: coiled behind the base as in the truss mission (75 deg up, then 27.27 deg at every other U-joint),
  # the coil's plane turned 40 deg to the right (joint 1).
  start:
    joints_deg: [-40, 75, 27.27, 0, 0, 27.27, 27.27, 0, 0, 27.27, 27.27, 0, 0, 27.27, 27.27, 0,
                 0, 27.27, 27.27, 0, 0, 27.27, 27.27, 0]
  end: start
  nodes:
    - {t_s: 0, position_m: [1.196, -0.463, -0.499], direction: [0.41, -0.5, -1.0]}
    - {t_s: 8, position_m: [1.034, -0.540, -0.627], direction: [0.11, -0.36, -1.0]}
    - {t_s: 16, position_m: [0.914, -0.639, -0.631], direction: [-0.07, -0.37, -1.0]}
    - {t_s: 24, position_m: [0.922, -0.442, -0.707], direction: [-0.32, -0.48, -1.0]}
timing:
  mode: toppra
  sample_hz: 20
