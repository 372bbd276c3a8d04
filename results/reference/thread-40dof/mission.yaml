# Threading a 40-DOF arm (L = 0.075 m, 1.5 m long, 30 mm envelope) into a three-bay truss and inspecting the
# inside of its third bay.  The truss is a 0.4 m square tube of 10 mm struts, x 0.3..1.5 m, with a diagonal on
# every outer face; its only struts inside are the square frames at x = 0.7 and 1.1 m.  The base sits on the
# tube's axis line 0.3 m before its end face and 0.12 m below its centre, so the arm enters through the lower
# triangle of the end face (clear of that face's diagonal), runs along the inside of bays 1 and 2, through the
# frames at 0.7 and 1.1 m, and the tool works in bay 3 (x 1.15..1.22 m): it advances, turns 45 deg towards
# the y = +0.2 face, back along the tube and 45 deg towards the y = -0.2 face.  The free cross-section for a
# 10 mm margin is |y| < 0.165 m, z -0.045..0.285 m, so the whole 1.5 m arm has to stay within the tube while
# its tool is only 1.15..1.22 m from the base: the default backbone length (about 1.3 m) bows out sideways
# through the side faces, and the default arm (psi 0, rho 1.7) is within 2 mm of the truss or through it at
# every node (up to 21 mm deep); the clearance search keeps a nearly straight backbone along the tube (its
# slack backbones) and the margin on the whole path.
# The targets sit at 1.15..1.22 m on purpose: the modal arm cannot fold shorter than about 1.1 m along a
# straight backbone (nine equivalent links of at least sqrt 2 L), so nearer targets in the tube leave it no
# straight way in.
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
  seed: 5
  max_evaluations: 3000
trajectory:
  kind: waypoints
  # Stowed: the arm coiled into a loop in the x-z plane behind its base, as in the truss mission: the first
  # U-joint turns it 75 deg up, every other one bends it a further 15.8 deg, so it curls up and back over the
  # base (x -0.52..0.02 m, z up to 0.38 m) with its tool below the base, pointing forward, 0.28 m short of the
  # tube's end face.  To reach the first node the arm must uncoil and feed 0.85 m of itself into the tube
  # through the lower triangle of the end face; it comes back out the same way and coils up again.
  start:
    joints_deg: [0, 75, 15.79, 0, 0, 15.79, 15.79, 0, 0, 15.79, 15.79, 0, 0, 15.79, 15.79, 0, 0, 15.79, 15.79, 0, 0, 15.79, 15.79, 0, 0, 15.79, 15.79, 0, 0, 15.79, 15.79, 0, 0, 15.79, 15.79, 0, 0, 15.79, 15.79, 0]
  end: start
  nodes:
    - {t_s: 0, position_m: [1.15, 0.00, 0.08], direction: [1, 0, 0]}
    - {t_s: 6, position_m: [1.22, 0.02, 0.10], direction: [1, 0, 0]}
    - {t_s: 12, position_m: [1.20, 0.05, 0.12], direction: [1, 1, 0]}
    - {t_s: 18, position_m: [1.18, -0.03, 0.13], direction: [1, 0, 0]}
    - {t_s: 24, position_m: [1.16, -0.06, 0.10], direction: [1, -1, 0]}
timing:
  mode: toppra
  sample_hz: 10
