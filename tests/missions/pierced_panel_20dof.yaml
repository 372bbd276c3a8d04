# clutter-002-blocked-node of benchmarks/clutter.py (seed 20261217), kept as a test: node 1, every modal arm pierces the panel.
# A 20-DOF arm (10 links of 0.1569 m, radius 0.025 m) and 4 nodes, each the forward kinematics of a known joint
# solution clear by the margin + 12 mm; the straight joint motions between them clear by the margin + 5 mm
# (the known solutions: the .known.json beside this file).
# Obstacles (least clearance to the known node solutions):
#   truss (beside the arm): environment.truss: 37.6 mm
#   panel (blocking): panel 1: 22.0 mm
#   sphere (near): sphere 2: 28.6 mm
# node 1: 100% of 75 modal arms (the plain solve on a fixed family of backbones and arm angles) blocked by the blocking obstacles
# Stowed start (the arm coiled behind its base), and back to it at the end.
name: clutter-002-blocked-node
description: Clutter benchmark mission 2 (blocked-node), 20 DOF, 4 nodes
seed: 0
manipulator: {dof: 20, link_length_m: 0.1569, link_radius_m: 0.025, joint_limit_deg: 90.0, max_joint_velocity_deg_s: 10.0,
  max_joint_acceleration_deg_s2: 20.0}
environment:
  truss:
    bay_size_m: 0.431523643579966
    bays: [1, 1, 1]
    strut_radius_m: 0.01
    diagonals: true
    origin_m: [1.3634792882382167, 0.4322710037875742, 0.3629069690368054]
    rpy_deg: [76.86616559881926, 43.03821121748157, -167.32622440448029]
  primitives:
  - kind: box
    name: panel 1
    size_m: [0.8291, 0.779, 0.02]
    origin_m: [0.5958624635436742, -0.17433655685575616, -0.035365621652759416]
    rpy_deg: [-66.7155933391188, 42.378471351909056, -78.94072097559032]
  - kind: sphere
    name: sphere 2
    radius_m: 0.1215
    origin_m: [0.40210821527106533, 0.04894955250065566, 0.11418957753519429]
    rpy_deg: [142.62781704491263, 10.191630901956374, 88.94718711031837]
  clearance_margin_m: 0.01
optimize:
  clearance: true
  variables: [psi, rho]
  method: differential_evolution
  seed: 0
  max_evaluations: 2000
trajectory:
  kind: waypoints
  start:
    joints_deg: [20.0, 75.0, 33.33, 0.0, 0.0, 33.33, 33.33, 0.0, 0.0, 33.33, 33.33, 0.0, 0.0, 33.33, 33.33, 0.0, 0.0, 33.33,
      33.33, 0.0]
  end: start
  nodes:
  - t_s: 0.0
    position_m: [0.9731653763795686, -0.47014018319504847, 0.42831321721286664]
    direction: [0.3427044624657052, -0.846602791126986, -0.4072067846464364]
  - t_s: 5.0
    position_m: [1.0704270390099437, -0.36032110318929284, -0.043896046358652574]
    direction: [0.17099929872746672, -0.6965236303478168, -0.6968601525426836]
  - t_s: 10.0
    position_m: [1.254318939542042, -0.1989692148487738, 0.2242326813294805]
    direction: [0.6286876489240427, -0.5891592992457115, -0.5075856185932202]
  - t_s: 15.0
    position_m: [1.1147584741649803, -0.36377284157802714, 0.23447361679201129]
    direction: [0.3578390657419154, -0.8415229487001761, -0.4047101800547077]
timing: {mode: toppra, sample_hz: 20}
