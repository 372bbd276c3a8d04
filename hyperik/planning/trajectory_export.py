"""``trajectory.json``: the timed motion as a ROS ``trajectory_msgs/JointTrajectory`` message, its floats
written with every digit (they read back as the doubles of trajectory.csv).
"""

from __future__ import annotations

import json

import numpy as np

from hyperik.errors import InvalidInputError
from hyperik.kinematics.urdf import BASE_LINK, joint_names

TRAJECTORY_JSON = "trajectory.json"
NS_PER_S = 1_000_000_000


def duration_msg(t_s: float) -> dict[str, int]:
    """``{"sec", "nanosec"}`` of a time ``t_s`` >= 0 (s), rounded to the nanosecond; 0 <= nanosec < 1e9."""
    ns = round(float(t_s) * NS_PER_S)
    return {"sec": ns // NS_PER_S, "nanosec": ns % NS_PER_S}


def joint_trajectory(t_s, q_rad, dq_rad_s, ddq_rad_s2, frame_id: str = BASE_LINK) -> dict:
    """The JointTrajectory message of ``t_s`` (S,) s, not decreasing, and joints (S, n) as a dict."""
    t = np.asarray(t_s, dtype=float)
    q, dq, ddq = (np.asarray(x, dtype=float) for x in (q_rad, dq_rad_s, ddq_rad_s2))
    if t.ndim != 1:
        raise InvalidInputError(f"t_s: expected a 1-D array of times, got shape {t.shape}")
    for name, arr in (("q_rad", q), ("dq_rad_s", dq), ("ddq_rad_s2", ddq)):
        if arr.ndim != 2 or arr.shape[0] != t.size or arr.shape != q.shape:
            raise InvalidInputError(f"{name}: expected shape ({t.size}, n) like q_rad, got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise InvalidInputError(f"{name}: every value must be finite")
    if not np.all(np.isfinite(t)) or np.any(t < 0) or np.any(np.diff(t) < 0):
        raise InvalidInputError("t_s: times must be finite, >= 0 and not decreasing")
    points = [
        {"positions": q[i].tolist(), "velocities": dq[i].tolist(), "accelerations": ddq[i].tolist(),
         "effort": [], "time_from_start": duration_msg(t[i])}
        for i in range(t.size)
    ]
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id},
        "joint_names": list(joint_names(q.shape[1])),
        "points": points,
    }


def trajectory_json(t_s, q_rad, dq_rad_s, ddq_rad_s2, frame_id: str = BASE_LINK) -> str:
    """:func:`joint_trajectory` as JSON text, one point per line."""
    msg = joint_trajectory(t_s, q_rad, dq_rad_s, ddq_rad_s2, frame_id)
    points = ",\n".join("    " + json.dumps(p, separators=(",", ":")) for p in msg["points"])
    head = json.dumps({k: msg[k] for k in ("header", "joint_names")}, separators=(", ", ": "))
    return head[:-1] + ', "points": [\n' + points + "\n]}\n"


