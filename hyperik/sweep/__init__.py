"""Batch parameter sweeps: one mission, some of its keys varied, every combination planned, on a local
process pool or a Dask cluster, into a resumable folder with ``sweep.csv``, plots and ``sweep.html``."""

from hyperik.sweep.run import Counts, SweepRun, run_sweep
from hyperik.sweep.spec import Axis, Case, Sweep, load_sweep, parse_set

__all__ = ["Axis", "Case", "Counts", "Sweep", "SweepRun", "load_sweep", "parse_set", "run_sweep"]
