# A node every modal backbone is blocked at: a 24-DOF arm (L = 0.12 m) reaches behind a solar panel that stands
# across its way (1.2 m wide, 0.83 m tall, its top edge 0.335 m above the base), past a tank in front of the
# panel and an antenna (a ball on a post) on its top edge.  Built from a known clear arm: the joints
#   [-43, 74.3, 40.3, 10.5, -28.5, -47.3, -21.2, 59.3, -42.5, -13.5, -44.5, 42.9,
#    -39.9, -16.7, -57.4, 12.5, -9.7, 31.6, -61.6, -11, 7.2, 35.8, 85, 19.4] deg
# arch over the panel and reach node 0 clear of everything by 35.7 mm (node 1: the same arm with its first
# joint turned 4 deg further, 36.2 mm); the tank and the antenna were placed where the modal arms that clear
# the panel go, keeping that arm clear by more than the margin + 12 mm.  The default arm runs through the
# panel (-84 mm), the clearance search ends inside it (-35 mm), and the wider backbones' best modal arm
# touches the antenna: only the joint-space refinement clears the node.
name: blocked-node-24dof
description: A node blocked for every modal backbone (panel, tank, antenna)
seed: 0
manipulator:
  dof: 24
  link_length_m: 0.12
  link_radius_m: 0.02
  joint_limit_deg: 90
  max_joint_velocity_deg_s: 20
  max_joint_acceleration_deg_s2: 40
ik:
  rho_default: 1.7
  psi_default_deg: 0
environment:
  clearance_margin_m: 0.01
  primitives:
    - {kind: box, name: panel, size_m: [0.03, 1.2, 0.83], origin_m: [0.25, 0.0, -0.085]}
    - {kind: cylinder, name: tank, radius_m: 0.08, length_m: 0.3, origin_m: [0.141, -0.016, 0.215],
       rpy_deg: [0, 96.5, -104.35]}
    - {kind: sphere, name: antenna, radius_m: 0.08, origin_m: [0.274, -0.004, 0.236]}
    - {kind: cylinder, name: antenna post, radius_m: 0.008, length_m: 0.2, origin_m: [0.274, -0.004, 0.136]}
optimize:
  clearance: true
  seed: 0
  max_evaluations: 2000
trajectory:
  kind: waypoints
  nodes:
    - {t_s: 0, position_m: [0.609148623, -0.000840003, -0.002508185], direction: [0.98781108, -0.000785991, 0.155655555]}
    - {t_s: 5, position_m: [0.607723363, 0.041654103, -0.002508185], direction: [0.98545965, 0.068122141, 0.155655555]}
timing:
  mode: toppra
  sample_hz: 20
