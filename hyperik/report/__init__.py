"""Plots, the animation and the HTML report of a plan folder, from its files alone.  The names below are
imported when first used, so that :mod:`hyperik.report.plan_files` can be read without matplotlib."""

from __future__ import annotations

from hyperik.lazy import lazy_names

_MODULES = {
    "build": "REPORT_HTML build_report rebuild_report time_plots",  # (its snapshots: a module's name too)
    "plan_files": "read_plan",
    "animation": "write_animation",
}
__getattr__, __all__ = lazy_names(__name__, _MODULES)
