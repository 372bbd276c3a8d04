"""Plots, the animation and the HTML report of a plan folder, rebuilt from the folder's files alone
(:mod:`hyperik.report.build`).  The names below are imported from their modules when first used, so that a
module of the package (the plan files' columns, :mod:`hyperik.report.plan_files`) can be read without
matplotlib."""

from __future__ import annotations

from hyperik.lazy import lazy_names

_MODULES = {
    "build": "REPORT_HTML build_report rebuild_report time_plots",  # (its snapshots: a module's name too)
    "plan_files": "read_plan",
    "animation": "write_animation",
}
__getattr__, __all__ = lazy_names(__name__, _MODULES)
