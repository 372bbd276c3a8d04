# A sweep of the truss inspection (truss_20dof.yaml): how the clearance the plan keeps depends on the
# thickness of the arm and on the size of the bay it reaches into.  Run it with
#   hyperik sweep missions/sweep_truss.yaml
# and see results/sweeps/sweep_truss/sweep.html (a sweep file's folder is named after the file; an `out:` key
# would choose another, relative to the folder the command runs in).  Values: a list, or a text in the --set
# syntax (lo:hi:count for evenly spaced numbers).  --set, --out, --workers on the command line add to this file.
mission: truss_20dof.yaml          # relative to this file
sweep:
  manipulator.link_radius_m: [0.0175, 0.02, 0.0225, 0.025]
  environment.truss.bay_size_m: 0.5:0.6:3
