"""Every IK failure says why, and then what the user can change (``...; try: ...``), in plans and in ``solve``."""

import json

import numpy as np
import pytest

from hyperik.cli.main import main
from hyperik.kinematics.attempt import SHORT_CURVE_DETAIL
from hyperik.kinematics.chain import Chain
from hyperik.kinematics.odd_joints import ADJUSTED
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.parameters import Target
from hyperik.kinematics.reasons import reason_of
from hyperik.kinematics.solver import solve

CHAIN = Chain(20, 0.15)


@pytest.mark.parametrize(
    ("position", "direction", "limit_deg", "said", "hint"),
    [
        # (found by a scan of random targets of this arm: one of each failure the search reports)
        ((2, 0, 0), (1, 0, 0), 90, "out of reach: the target is 2 m from the base", "move the target within 1.5 m"),
        ((1.45, 0, 0), (-1, 0, 0), 90, "out of reach: the last U-joint would sit 1.6 m",
         "turn the tool direction to point more away from the base"),
        ((-0.8719, 0.3504, -0.2009), (0.3249, -0.3396, -0.0597), 90,
         "backbone: the first start reaches no backbone coefficients", "move the target a little or turn its"),
        ((-0.8844, -0.5326, -0.8963), (-0.3388, -2.4185, -0.0762), 90,
         "backbone: curve length 1.32 m is shorter than the distance", "give larger rho values"),
        ((0.6013, -0.8789, 0.499), (-1.1007, 1.4892, 0.2543), 90,
         "rho: no rho adjustment brings rho_1 into [sqrt 2, 2] L (nearest: 3.2206 L)",
         "move the target nearer the base or turn its direction"),
        ((0.75, 0.2, 0.1), (0, 1, 1), 20, "joint limit: joint 2 (U1) needs 29.02 deg, beyond the 20 deg limit",
         "allow a larger joint limit (at least 30 deg)"),
    ],
)
def test_each_failure_of_a_solve_says_what_to_try(position, direction, limit_deg, said, hint):
    chain = Chain(20, 0.15, np.radians(limit_deg))
    result = solve(chain, Target(np.array(position, float), np.array(direction, float)))
    assert not result.success
    reason, _, advice = result.reason.partition("; try: ")
    assert reason.startswith(said), result.reason  # the reason as before, then the advice
    assert advice.startswith(hint), result.reason


@pytest.mark.parametrize(
    ("outcome", "detail", "value", "said", "hint"),
    [
        (Outcome.FIT, 7, 0.0, "fitting failed at U7",
         "move the target a little or turn its direction, or give other rho values"),
        (Outcome.FIT, 0, 0.93, "|U1 U2| = 0.930000 L, not one link", "move the target a little"),
        (Outcome.RHO, ADJUSTED, 1.2, "no rho adjustment brings rho_1 into [sqrt 2, 2] L (nearest: 1.2000 L)",
         "move the target farther from the base"),
        (Outcome.RHO, 0, 2.3, "rho_1 = 2.3000 L lies outside [sqrt 2, 2] L", "switch the rho adjustment on"),
        (Outcome.BACKBONE, SHORT_CURVE_DETAIL, 1.1, "curve length 1.1 m is shorter", "give larger rho values"),
        (Outcome.VERIFY, 0, 0.0, "position error 1.000e-06 m > 1e-09 m", "nothing in the input: this is a bug"),
    ],
)
def test_the_failures_no_scan_met_say_what_to_try_too(outcome, detail, value, said, hint):
    reason = reason_of(CHAIN, outcome, detail, value, np.array([1e-6, 0.0, 0.1]))
    text, _, advice = reason.partition("; try: ")
    assert text.startswith(said) and advice.startswith(hint), reason


def test_solve_on_the_command_line_prints_the_hint(capsys):
    code = main(["solve", "--dof", "20", "--link-length", "0.15", "--position", "0.75,0.2,0.1", "--direction",
                 "0,1,1", "--joint-limit-deg", "20", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 1 and "; try: allow a larger joint limit (at least 30 deg)" in data["reason"]


def test_a_plan_that_fails_at_a_node_says_what_to_try(tmp_path, capsys):
    from test_plan import MISSIONS

    bad = tmp_path / "tight.yaml"
    # valid (every node within reach), but 20 deg joints cannot reach the first node
    bad.write_text((MISSIONS / "circle_12dof.yaml").read_text().replace("joint_limit_deg: 90", "joint_limit_deg: 20"))
    assert main(["plan", str(bad), "--out", str(tmp_path / "out"), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "hyperik: plan failed: mission node 0: joint limit: " in err and "; try: allow a larger joint limit" in err
