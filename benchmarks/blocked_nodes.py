"""Nodes every modal backbone is blocked at: hyperik's node solve (search, wider backbones, joint-space
refinement) against a plain joint-space optimization, node by node, in the same run.

Each case is built from a known clear arm, so that a clear solution exists by construction: a 24-DOF arm
(L = 0.12 m, link radius 20 mm, limits +/-90 deg) reaches behind a solar panel (a box 30 mm thick, 1.2 m wide)
that stands across its way; the known arm arches over the panel (fitted to a random arch by least squares), and
its tool pose is the node.  A tank (cylinder) and antennas (spheres) are then placed, one at a time, where the
best modal arm of hyperik's search and wider backbones goes, each keeping the known arm clear by the margin +
12 mm, until no modal arm is clear (cases that need more than three are left out and counted).

The peer is scipy's SLSQP in joint space, the plain formulation: maximize the arm's least clearance (the same
``CollisionScene.clearance``, environment and self; gradients by SLSQP's finite differences) subject to the
tool pose as an equality (the tip, 3, and the tool direction across itself, 2) and the joint limits as bounds,
from uniform random starts inside the limits (seeded), until a start ends on the pose (1e-9 m, 1e-9 rad) and
clear by the margin, at most ``--starts`` starts.  Its time is the process time of all the starts it took.

    python benchmarks/blocked_nodes.py --cases 12 --starts 5 --out blocked.json

Times are process CPU seconds (``time.process_time``: the machine is shared); the figures printed are the
median and the mean per node.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from scipy.optimize import least_squares, minimize

from hyperik.clearance import blocked
from hyperik.clearance import node as node_module
from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.environment import EnvironmentSpec, Pose, PrimitiveSpec
from hyperik.clearance.settings import SearchSettings
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.parameters import IKParameters, Target
from hyperik.kinematics.result import pose_errors

CHAIN = Chain(24, 0.12)
R_LINK, MARGIN, KEEP = 0.02, 0.01, 0.022
SETTINGS = SearchSettings(margin_m=MARGIN, clearance_cap_m=3 * MARGIN)


def _along(ctrl: np.ndarray, count: int) -> np.ndarray:
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(ctrl, axis=0), axis=1))])
    t = np.linspace(0.0, s[-1], count)
    return np.column_stack([np.interp(t, s, ctrl[:, k]) for k in range(3)])


def _clear_arm(rng: np.random.Generator) -> tuple[np.ndarray, dict]:
    """A random arch over the panel and the arm fitted to it; the panel's placement."""
    panel_x, top = rng.uniform(0.22, 0.28), rng.uniform(0.26, 0.34)
    height, far, side = rng.uniform(0.42, 0.5), rng.uniform(0.55, 0.62), rng.uniform(-0.08, 0.08)
    ctrl = np.array([[0, 0, 0], [0.02, 0, height - 0.15], [0.15, side / 2, height], [0.35, side, height],
                     [0.48, side, height - 0.2], [0.48, side, 0.0], [far, side, 0.0]])
    want = _along(ctrl, CHAIN.n_ujoints + 1)
    lim = np.radians(85.0)

    def residual(q):
        return np.concatenate([(forward_kinematics(CHAIN, q).p_base_points - want).ravel(), 0.01 * q])

    q = least_squares(residual, np.full(CHAIN.dof, 0.05), bounds=(-lim, lim)).x
    return q, {"x": panel_x, "top": top}


def _rpy_z_to(axis: np.ndarray) -> tuple[float, float, float]:
    axis = axis / np.linalg.norm(axis)
    return (0.0, float(np.arccos(np.clip(axis[2], -1, 1))), float(np.arctan2(axis[1], axis[0])))


def _env_clearance(prim: PrimitiveSpec, points: np.ndarray) -> float:
    return float(CollisionScene(EnvironmentSpec(primitives=(prim,)), R_LINK).link_clearances(points).min())


def _samples(points: np.ndarray, per: int = 20) -> np.ndarray:
    t = np.linspace(0, 1, per, endpoint=False)[:, None]
    return np.concatenate([points[j] + t * (points[j + 1] - points[j]) for j in range(len(points) - 1)])


def _best_modal(prims: list, target: Target):
    scene = CollisionScene(EnvironmentSpec(primitives=tuple(prims), clearance_margin_m=MARGIN), R_LINK)
    node = node_module.NodeProblem(CHAIN, target, scene, IKParameters(), SETTINGS, None, None, None)
    searched, answer = node_module._search(node, 0.0)
    wide = blocked._explore(node, searched, answer.result.q_rad)
    arms = blocked._modal_arms(node, searched + wide, answer.result, answer.clearance_m, answer.result.q_rad)
    return arms[0]


def build_case(seed: int) -> dict | None:
    """A blocked node from ``seed``: the obstacles, the target and the known clear arm; None where three
    blockers do not block every modal arm or the known arm is not clear."""
    rng = np.random.default_rng(seed)
    q, panel = _clear_arm(rng)
    pose = forward_kinematics(CHAIN, q)
    target = Target(pose.p_base_tip, pose.k_base_tip)
    known = _samples(pose.p_base_points)
    prims = [PrimitiveSpec("box", size_m=(0.03, 1.2, panel["top"] + 0.5),
                           pose=Pose((panel["x"], 0.0, (panel["top"] - 0.5) / 2)), name="panel")]
    if _env_clearance(prims[0], pose.p_base_points) < KEEP:
        return None
    for kind in ("tank", "antenna", "antenna 2", None):
        arm = _best_modal(prims, target)
        if arm.clearance_m < MARGIN:
            break
        if kind is None:
            return None
        s = _samples(arm.result.p_base_points)
        d = np.array([np.min(np.linalg.norm(known - x, axis=1)) for x in s])
        i = int(np.argmax(d))
        u = (s[i] - known[np.argmin(np.linalg.norm(known - s[i], axis=1))]) / d[i]
        for radius in np.linspace(0.08, 0.01, 36):
            centre = tuple(s[i] + u * radius * 0.6)
            if kind == "tank":
                axis = np.cross(u, s[min(i + 1, len(s) - 1)] - s[max(i - 1, 0)])
                prim = PrimitiveSpec("cylinder", radius_m=float(radius), length_m=0.3,
                                     pose=Pose(centre, _rpy_z_to(axis)), name=kind)
            else:
                prim = PrimitiveSpec("sphere", radius_m=float(radius), pose=Pose(centre), name=kind)
            if _env_clearance(prim, pose.p_base_points) >= KEEP:
                break
        prims.append(prim)
    scene = CollisionScene(EnvironmentSpec(primitives=tuple(prims), clearance_margin_m=MARGIN), R_LINK)
    if scene.clearance(pose.p_base_points) < KEEP:
        return None
    return {"seed": seed, "prims": prims, "target": target, "q_known": q, "scene": scene}


def pose_rows(target: Target) -> tuple[np.ndarray, np.ndarray]:
    k = target.k_base_tip
    helper = np.array([1.0, 0.0, 0.0]) if abs(k[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u0 = np.cross(helper, k)
    u0 /= np.linalg.norm(u0)
    return u0, np.cross(k, u0)


def peer(case: dict, starts: int, seed: int) -> dict:
    """scipy SLSQP in joint space from random starts (see the module)."""
    scene, target = case["scene"], case["target"]
    u0, u1 = pose_rows(target)
    lim = CHAIN.joint_limit_rad

    def clearance(q):
        return scene.clearance(forward_kinematics(CHAIN, q).p_base_points)

    def pose(q):
        f = forward_kinematics(CHAIN, q)
        return np.concatenate([f.p_base_tip - target.p_base_tip, [u0 @ f.k_base_tip, u1 @ f.k_base_tip]])

    rng = np.random.default_rng(seed)
    t0 = time.process_time()
    best = -np.inf
    for k in range(starts):
        res = minimize(lambda q: -min(clearance(q), SETTINGS.clearance_cap_m), rng.uniform(-lim, lim, CHAIN.dof),
                       method="SLSQP", bounds=[(-lim, lim)] * CHAIN.dof,
                       constraints=[{"type": "eq", "fun": pose},
                                    {"type": "ineq", "fun": lambda q: forward_kinematics(CHAIN, q).k_base_tip
                                     @ target.k_base_tip}],
                       options={"maxiter": 300, "ftol": 1e-10})
        errors = pose_errors(CHAIN, target, np.clip(res.x, -lim, lim))
        c = clearance(res.x)
        if max(errors) <= 1e-9 and np.max(np.abs(res.x)) <= lim:
            best = max(best, c)
            if c >= MARGIN:
                return {"success": True, "clearance_m": c, "starts": k + 1, "cpu_s": time.process_time() - t0}
    return {"success": False, "clearance_m": best, "starts": starts, "cpu_s": time.process_time() - t0}


def hyperik(case: dict) -> dict:
    t0 = time.process_time()
    sol = node_module.solve_node(CHAIN, case["target"], case["scene"], IKParameters(), SETTINGS)
    cpu = time.process_time() - t0
    r = sol.result
    ok = r.success and sol.clearance_m >= MARGIN and max(pose_errors(CHAIN, case["target"], r.q_rad)) <= 1e-9
    return {"success": bool(ok), "clearance_m": sol.clearance_m, "search_clearance_m": sol.search_clearance_m,
            "default_clearance_m": sol.default_clearance_m, "method": r.parameters.method if r.success else None,
            "refine_steps": sol.refine_steps, "evaluations": sol.evaluations, "cpu_s": cpu}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=12)
    ap.add_argument("--starts", type=int, default=5)
    ap.add_argument("--seed", type=int, default=19)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    # the compiled kernels loaded (or compiled) once, on a node of no interest
    node_module.solve_node(CHAIN, Target(np.array([0.8, 0.3, 0.2]), np.array([1.0, 0, 0])),
                           CollisionScene(EnvironmentSpec(primitives=(PrimitiveSpec("sphere", radius_m=0.05,
                                                                                    pose=Pose((0.3, 0.3, 0.3))),)),
                                          R_LINK), IKParameters(), SETTINGS)
    rows, skipped, seed = [], 0, args.seed
    while len(rows) < args.cases:
        case = build_case(seed)
        seed += 1
        if case is None:
            skipped += 1
            continue
        ours, theirs = hyperik(case), peer(case, args.starts, case["seed"])
        rows.append({"seed": case["seed"], "hyperik": ours, "slsqp": theirs})
        print(f"case {case['seed']}: hyperik {ours['method']} {ours['clearance_m'] * 1e3:.1f} mm (search "
              f"{ours['search_clearance_m'] * 1e3:.1f}, default {ours['default_clearance_m'] * 1e3:.1f}) "
              f"{ours['cpu_s']:.3f} s; SLSQP {'clear' if theirs['success'] else 'not clear'} "
              f"{theirs['clearance_m'] * 1e3:.1f} mm after {theirs['starts']} starts, {theirs['cpu_s']:.2f} s",
              flush=True)
    for who in ("hyperik", "slsqp"):
        cpu = np.array([r[who]["cpu_s"] for r in rows])
        ok = sum(r[who]["success"] for r in rows)
        print(f"{who}: {ok}/{len(rows)} clear; CPU per node median {np.median(cpu):.3f} s, mean {cpu.mean():.3f} s, "
              f"max {cpu.max():.3f} s")
    print(f"cases left out (not blocked by three obstacles, or the known arm not clear): {skipped}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"rows": rows, "skipped": skipped, "args": vars(args)}, f, indent=1, default=float)


if __name__ == "__main__":
    main()
