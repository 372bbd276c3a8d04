"""A quiet base: the free-floating truss mission planned with the base's attitude in the search's objective
(``optimize.base_attitude``), checked against the clearance-only plan and pinocchio, and the trade-off against
joint motion (``optimize.joint_motion_weight_m_per_deg``).  (A file of its own: the slowest plans of the suite,
so that ``pytest -n`` runs them beside the other free-floating tests.)"""

import numpy as np
import pytest
import yaml

from hyperik.mission import load_mission_dict
from hyperik.planning.plan import plan_mission

pytest.importorskip("pinocchio", reason="pinocchio (pin, a test dependency) is the independent check")
from test_free_floating_plan import FREE, attitude_gap_rad, pinocchio_base_motion


def light_without_transfers() -> dict:
    """The free truss mission on a 400 kg servicer without its approach and retreat (the mission the quiet base
    was first measured on: its drift is three times the 1200 kg servicer's)."""
    data = yaml.safe_load(FREE.read_text())
    data["base"].update(mass_kg=400, inertia_kgm2=[96, 113.3, 113.3])
    for key in ("start", "end"):
        data["trajectory"].pop(key)
    return data


@pytest.fixture(scope="module")
def light_plans():
    """The light mission planned plainly, with the quiet base at weight 0 on joint motion, and at 1 m/deg."""
    out = {}
    for name, weight in (("plain", None), ("quiet", 0.0), ("joint", 1.0)):
        data = light_without_transfers()
        if weight is not None:
            data["optimize"].update(base_attitude=True, joint_motion_weight_m_per_deg=weight)
        mission = load_mission_dict(data, str(FREE))
        out[name] = (mission, plan_mission(mission))
    return out


def test_the_base_attitude_in_the_objective_quiets_the_base_and_keeps_the_margin(light_plans):
    mission, clearance_only = light_plans["plain"]
    quiet_mission, quiet = light_plans["quiet"]
    assert clearance_only.success and quiet.success, quiet.reason
    before, after = clearance_only.base.max_attitude_rad, quiet.base.max_attitude_rad
    assert after <= 0.7 * before  # at least 30 % less (37.7 % measured, benchmarks/README.md)
    assert quiet.min_clearance_dense_m >= mission.environment.clearance_margin_m
    # the sweeps keep the path to each moved node's neighbours clear: the path check inserts nothing (when the
    # first version searched the attitude in the first pass and at inserted nodes, it inserted 12 to 36)
    assert not any(n.inserted for n in quiet.nodes)
    assert quiet.base.max_target_error_m < 1e-6 and quiet.base.max_target_error_rad < 1e-6
    # the attitude the search measures is the one the plan integrates (pinocchio agrees with it too)
    _, quat_ref = pinocchio_base_motion(quiet_mission, quiet.trajectory, quiet.trajectory.t_s)
    assert np.max(attitude_gap_rad(quiet.base.poses[:, 3:], quat_ref)) < 1e-9


def test_a_large_weight_on_joint_motion_keeps_the_joint_motion_of_the_plain_plan(light_plans):
    """The trade-off's two ends: at weight 0 the quiet base buys its drift with far more joint motion; at 1 m per
    degree of joint motion no node moves, and the plan is the plain one."""
    from hyperik.planning.quiet_base import joint_motion_rad

    _, plain = light_plans["plain"]
    _, quiet = light_plans["quiet"]
    _, joint = light_plans["joint"]
    motion = {name: joint_motion_rad([n.result.q_rad for n in plan.nodes])
              for name, plan in (("plain", plain), ("quiet", quiet), ("joint", joint))}
    assert motion["quiet"] > 2 * motion["plain"]
    assert motion["joint"] <= motion["plain"] + 1e-12
    assert joint.base.max_attitude_rad <= plain.base.max_attitude_rad + 1e-12
    np.testing.assert_array_equal(np.array([n.result.q_rad for n in joint.nodes]),
                                  np.array([n.result.q_rad for n in plain.nodes]))
