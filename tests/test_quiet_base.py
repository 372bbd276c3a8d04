"""A quiet base: the free-floating truss mission planned with the base's attitude in the search's objective
(``optimize.base_attitude``), checked against the clearance-only plan and pinocchio.  (A file of its own: the
slowest plan of the suite, so that ``pytest -n`` runs it beside the other free-floating tests.)"""

import numpy as np
import pytest
import yaml

from hyperik.mission import load_mission_dict
from hyperik.planning.plan import plan_mission

pytest.importorskip("pinocchio", reason="pinocchio (pin, a test dependency) is the independent check")
from test_free_floating_plan import FREE, attitude_gap_rad, pinocchio_base_motion


def test_the_base_attitude_in_the_objective_quiets_the_base_and_keeps_the_margin():
    data = yaml.safe_load(FREE.read_text())
    mission = load_mission_dict(data, str(FREE))
    clearance_only = plan_mission(mission)  # (0.15 s of CPU)
    data["optimize"]["base_attitude"] = True
    quiet_mission = load_mission_dict(data, str(FREE))
    quiet = plan_mission(quiet_mission)
    assert quiet.success, quiet.reason
    before, after = clearance_only.base.max_attitude_rad, quiet.base.max_attitude_rad
    assert after <= 0.7 * before  # at least 30 % less
    assert quiet.min_clearance_dense_m >= mission.environment.clearance_margin_m
    # the sweeps keep the path to each moved node's neighbours clear: the path check inserts nothing (when the
    # first version searched the attitude in the first pass and at inserted nodes, it inserted 12 to 36)
    assert not any(n.inserted for n in quiet.nodes)
    assert quiet.base.max_target_error_m < 1e-6 and quiet.base.max_target_error_rad < 1e-6
    # the attitude the search measures is the one the plan integrates (pinocchio agrees with it too)
    _, quat_ref = pinocchio_base_motion(quiet_mission, quiet.trajectory)(quiet.trajectory.t_s)
    assert np.max(attitude_gap_rad(quiet.base.poses[:, 3:], quat_ref)) < 1e-6
