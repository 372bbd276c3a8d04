"""Batch parameter sweeps: one mission, some of its keys varied, every combination planned.

- :mod:`hyperik.sweep.keys`: dotted key paths into a mission (``trajectory.nodes[2].position_m``);
- :mod:`hyperik.sweep.spec`: the sweep (mission, keys, values), its cases and their validation;
- :mod:`hyperik.sweep.record`: the sweep folder and the per-case records that make it resumable;
- :mod:`hyperik.sweep.run`: running the cases on a local process pool or a Dask cluster;
- :mod:`hyperik.sweep.table`, :mod:`hyperik.sweep.plots`, :mod:`hyperik.sweep.page`: ``sweep.csv``, the
  plots of each metric against each key, and the self-contained ``sweep.html``.
"""

from hyperik.sweep.run import Counts, SweepRun, run_sweep
from hyperik.sweep.spec import Axis, Case, Sweep, load_sweep, parse_set

__all__ = ["Axis", "Case", "Counts", "Sweep", "SweepRun", "load_sweep", "parse_set", "run_sweep"]
