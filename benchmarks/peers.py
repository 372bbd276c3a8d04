"""hyperik's inverse kinematics side by side with general-purpose IK solvers, on the same chains and targets.

Solvers, each given what it can use of a target (end frame from forward kinematics, :mod:`targets`):

- ``hyperik``: :func:`hyperik.kinematics.solve` on the end point and end direction (5-D: position + tool axis); a
  success is verified inside the library to 1e-9 m and 1e-9 rad.
- ``rtb-ik_LM``: Robotics Toolbox for Python, ``ETS.ik_LM`` (C++ Levenberg-Marquardt, Chan's damping) on the
  full 6-D end pose, joint limits on, 30 iterations x 100 searches, starting from a seeded random joint vector
  inside the limits (its restarts are its own).  Its stopping test is ``E = 1/2 |e|^2 < tol`` on the 6-D pose
  error e, so it runs twice: ``|e| < 1e-6`` and ``|e| < 1e-9``.
- ``ikpy``: ``Chain.inverse_kinematics`` with ``orientation_mode="X"`` (position + end x-axis, 5-D), its
  defaults otherwise (SciPy least squares with bounds, start at all joints zero).

A solve counts as a success when the returned joints are inside the limits and put the end point within
1e-6 m of the target; the table also gives how many reach 1e-9 m and how many also meet the end direction
within 1e-6 rad.  Before anything is timed, each peer model's forward kinematics is checked against
:func:`hyperik.kinematics.forward_kinematics` to 1e-9 m on random joint vectors.  Per size, the solvers take the
targets in turn (target 1 with every solver, then target 2, ...), so a drift of the machine hits all alike; the
solver that goes first turns with every target, so each solver follows every other one (and finds the caches as
it left them) equally often.
Every solver runs on one thread (BLAS and OpenMP threads set to 1 unless the environment already sets them);
the table gives wall-clock and process CPU time per solve, the header the 1-min load average at the start.

Run from the repository root with the benchmark environment (requirements-bench.txt):

    .venv-bench/bin/python benchmarks/peers.py                         # n = 12, 20, 40, 80
    .venv-bench/bin/python benchmarks/peers.py --sizes 12,20 --count 20 --json out.json
    .venv-bench/bin/python benchmarks/peers.py --scaling               # hyperik alone, 12..200 DOF
"""

from __future__ import annotations

import os

# Every solver runs on one thread: BLAS worker threads that spin between calls would otherwise charge their
# CPU to the next solver in turn.  Set before numpy loads; an explicit setting in the environment wins.
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
for _var in THREAD_VARIABLES:
    os.environ.setdefault(_var, "1")

import argparse
import datetime
import json
import platform
import subprocess
import sys
import time
from dataclasses import dataclass, field
from importlib import metadata
from importlib.util import find_spec
from pathlib import Path

import numpy as np

from hyperik.kinematics import Chain, Target, forward_kinematics, solve, solve_batch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from targets import DEFAULT_SEED, TargetSet, bench_chain, random_targets

SUCCESS_TOL_M = 1e-6
FINE_TOL_M = 1e-9
DIRECTION_TOL_RAD = 1e-6
FK_CHECK_TOL_M = 1e-9
LIMIT_SLACK_RAD = 1e-12
DEFAULT_SIZES = (12, 20, 40, 80)
SCALING_SIZES = (12, 16, 20, 24, 32, 40, 48, 64, 80, 96, 128, 160, 200)
ALL_SOLVERS = ("hyperik", "rtb-ik_LM", "ikpy")
PEER_MODULES = {"rtb-ik_LM": "roboticstoolbox", "ikpy": "ikpy"}


def default_count(dof: int) -> int:
    """Targets per size when ``--count`` is not given: 100 up to 40 DOF, 50 beyond."""
    return 100 if dof <= 40 else 50


# --------------------------------------------------------------------------------------------- peer models


def rtb_model(chain: Chain):
    """The chain as a Robotics Toolbox ``ETS``: per DH row Rz(q) tx(a) Rx(alpha), limits +/- joint limit."""
    from roboticstoolbox import ET, ETS

    lim = chain.joint_limit_rad
    ets = ETS()
    for alpha, a in zip(chain.dh_alpha_rad, chain.dh_a_m):
        ets = ets * ET.Rz(qlim=[-lim, lim])
        if a != 0.0:
            ets = ets * ET.tx(float(a))
        if alpha != 0.0:
            ets = ets * ET.Rx(float(alpha))
    return ets


def ikpy_model(chain: Chain):
    """The chain as an ikpy ``Chain``: a fixed origin, one revolute z link per DH row, a fixed tip link.

    ``Rz(q_1) C_1 Rz(q_2) C_2 ... Rz(q_n) C_n`` with ``C_i = Tx(a_i) Rx(alpha_i)``: link i carries C_{i-1} as
    its origin (translation ``(a, 0, 0)``, roll ``alpha``) and turns about its z axis; the tip carries C_n.
    """
    from ikpy.chain import Chain as IkpyChain
    from ikpy.link import OriginLink, URDFLink

    lim = chain.joint_limit_rad
    links = [OriginLink()]
    prev_a, prev_alpha = 0.0, 0.0
    for i, (alpha, a) in enumerate(zip(chain.dh_alpha_rad, chain.dh_a_m)):
        links.append(
            URDFLink(
                name=f"joint{i + 1}",
                origin_translation=[prev_a, 0.0, 0.0],
                origin_orientation=[prev_alpha, 0.0, 0.0],
                rotation=[0.0, 0.0, 1.0],
                bounds=(-lim, lim),
            )
        )
        prev_a, prev_alpha = float(a), float(alpha)
    links.append(
        URDFLink(
            name="tip",
            origin_translation=[prev_a, 0.0, 0.0],
            origin_orientation=[prev_alpha, 0.0, 0.0],
            joint_type="fixed",
        )
    )
    return IkpyChain(links, active_links_mask=[False] + [True] * chain.dof + [False])


# --------------------------------------------------------------------------------------------- solvers


def timed(fn, *args, **kwargs):
    """``(fn(*args, **kwargs), wall-clock seconds, process CPU seconds)`` of one call."""
    c0, t0 = time.process_time(), time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0, time.process_time() - c0


@dataclass
class HyperikSolver:
    chain: Chain
    name: str = "hyperik"
    constrains: str = "5-D (p + k)"
    settings: str = "hyperik.kinematics.solver.solve per target, hyperik.kinematics.batch.solve_batch for the batch; default IKParameters, search on"

    def solve(self, T_base_tip: np.ndarray) -> tuple[np.ndarray | None, float, dict]:
        res, elapsed, cpu = timed(solve, self.chain, Target(T_base_tip[:3, 3], T_base_tip[:3, 0]))
        q = res.q_rad if res.success else None
        return (
            q,
            elapsed,
            {"cpu_s": cpu, "reported_success": bool(res.success), "attempts": int(res.attempts)},
        )

    def solve_all(self, T_base_tip: np.ndarray) -> int:
        """Every target in one :func:`hyperik.kinematics.batch.solve_batch` call; returns the number solved."""
        return int(solve_batch(self.chain, T_base_tip[:, :3, 3], T_base_tip[:, :3, 0]).success.sum())


@dataclass
class RtbLMSolver:
    chain: Chain
    error_norm: float
    seed: int
    ilimit: int = 30
    slimit: int = 100
    name: str = field(init=False)
    constrains: str = "6-D (full pose)"
    settings: str = field(init=False)

    def __post_init__(self) -> None:
        self.model = rtb_model(self.chain)
        self.tol = 0.5 * self.error_norm**2
        self.rng = np.random.default_rng([self.seed, self.chain.dof, 1])
        self.name = f"rtb ik_LM, e<{self.error_norm:.0e}".replace("e-0", "e-")
        self.settings = (
            f"ETS.ik_LM method=chan k=1 ilimit={self.ilimit} slimit={self.slimit} tol={self.tol:.1e} "
            "joint_limits=True, q0 seeded uniform in the limits"
        )

    def solve(self, T_base_tip: np.ndarray) -> tuple[np.ndarray | None, float, dict]:
        lim = self.chain.joint_limit_rad
        q0 = self.rng.uniform(-lim, lim, self.chain.dof)
        sol, elapsed, cpu = timed(
            self.model.ik_LM,
            T_base_tip,
            q0=q0,
            ilimit=self.ilimit,
            slimit=self.slimit,
            tol=self.tol,
            joint_limits=True,
        )
        extra = {"cpu_s": cpu, "reported_success": bool(sol.success), "searches": int(sol.searches)}
        return np.asarray(sol.q, dtype=float), elapsed, extra


@dataclass
class IkpySolver:
    chain: Chain
    name: str = "ikpy"
    constrains: str = "5-D (p + x-axis)"
    settings: str = 'Chain.inverse_kinematics orientation_mode="X", defaults (least_squares, q0 = 0)'

    def __post_init__(self) -> None:
        self.model = ikpy_model(self.chain)

    def solve(self, T_base_tip: np.ndarray) -> tuple[np.ndarray | None, float, dict]:
        q_full, elapsed, cpu = timed(
            self.model.inverse_kinematics, T_base_tip[:3, 3], T_base_tip[:3, 0], orientation_mode="X"
        )
        return np.asarray(q_full[1:-1], dtype=float), elapsed, {"cpu_s": cpu}


def solve_all_in_turn(solver, T_base_tip: np.ndarray) -> None:
    """A peer's batch: its solve on every target in turn (no peer has a call for many targets)."""
    for T in T_base_tip:
        solver.solve(T)


def make_solvers(chain: Chain, names: tuple[str, ...], seed: int) -> list:
    solvers = []
    for name in names:
        if name == "hyperik":
            solvers.append(HyperikSolver(chain))
        elif name == "rtb-ik_LM":
            solvers.append(RtbLMSolver(chain, SUCCESS_TOL_M, seed))
            solvers.append(RtbLMSolver(chain, FINE_TOL_M, seed))
        elif name == "ikpy":
            solvers.append(IkpySolver(chain))
        else:
            raise SystemExit(f"solvers: unknown solver {name!r}; choose from {', '.join(ALL_SOLVERS)}")
    return solvers


# --------------------------------------------------------------------------------------------- checks


def check_peer_models(
    chain: Chain, names: tuple[str, ...], samples: int = 20, seed: int = DEFAULT_SEED
) -> float:
    """Assert every peer model's end frame equals hyperik's to ``FK_CHECK_TOL_M`` on random joint vectors.

    Joint vectors are uniform inside the limits.  Returns the largest difference of any end-frame entry.
    """
    rng = np.random.default_rng([seed, chain.dof, 2])
    lim = chain.joint_limit_rad
    q = rng.uniform(-lim, lim, size=(samples, chain.dof))
    T_ref = forward_kinematics(chain, q).T_base_frame[:, -1]
    worst = 0.0
    models = []
    if "rtb-ik_LM" in names:
        ets = rtb_model(chain)
        models.append(("rtb", lambda qi: np.asarray(ets.eval(qi))))
    if "ikpy" in names:
        ik_chain = ikpy_model(chain)
        models.append(("ikpy", lambda qi: np.asarray(ik_chain.forward_kinematics(np.r_[0.0, qi, 0.0]))))
    for label, fk in models:
        for qi, Ti in zip(q, T_ref):
            diff = float(np.max(np.abs(fk(qi) - Ti)))
            assert diff <= FK_CHECK_TOL_M, (
                f"{label} model differs from hyperik's chain by {diff:.3g} at n={chain.dof}"
            )
            worst = max(worst, diff)
    return worst


def solution_errors(chain: Chain, q: np.ndarray | None, T_base_tip: np.ndarray) -> tuple[float, float, bool]:
    """(position error m, end-direction error rad, joints inside the limits) of a returned joint vector."""
    if q is None:
        return np.inf, np.inf, False
    pose = forward_kinematics(chain, q)
    pos_err = float(np.linalg.norm(pose.p_base_tip - T_base_tip[:3, 3]))
    k = T_base_tip[:3, 0]
    dir_err = float(np.arctan2(np.linalg.norm(np.cross(pose.k_base_tip, k)), pose.k_base_tip @ k))
    inside = bool(np.all(np.abs(q) <= chain.joint_limit_rad + LIMIT_SLACK_RAD))
    return pos_err, dir_err, inside


# --------------------------------------------------------------------------------------------- runs


def summarize(name: str, constrains: str, settings: str, n: int, records: list[dict]) -> dict:
    times = np.array([r["time_s"] for r in records])
    pos = np.array([r["pos_err_m"] for r in records])
    dirs = np.array([r["dir_err_rad"] for r in records])
    inside = np.array([r["inside_limits"] for r in records])
    ok = inside & (pos <= SUCCESS_TOL_M)
    row = {
        "solver": name,
        "constrains": constrains,
        "settings": settings,
        "dof": n,
        "targets": len(records),
        "median_time_s": float(np.median(times)),
        "median_cpu_s": float(np.median([r["extra"]["cpu_s"] for r in records])),
        "mean_time_s": float(np.mean(times)),
        "p90_time_s": float(np.percentile(times, 90)),
        "max_time_s": float(np.max(times)),
        "successes": int(ok.sum()),
        "success_rate": float(ok.mean()),
        "within_1e-9_m": int((inside & (pos <= FINE_TOL_M)).sum()),
        "success_and_direction_1e-6_rad": int((ok & (dirs <= DIRECTION_TOL_RAD)).sum()),
        "median_pos_err_success_m": float(np.median(pos[ok])) if ok.any() else None,
        "median_time_success_s": float(np.median(times[ok])) if ok.any() else None,
    }
    extras = [r["extra"] for r in records]
    if extras and "reported_success" in extras[0]:
        reported = np.array([e["reported_success"] for e in extras])
        row["reported_successes"] = int(reported.sum())
        row["reported_but_not_within_1e-6_m"] = int((reported & ~ok).sum())
    if extras and "attempts" in extras[0]:
        row["median_attempts"] = float(np.median([e["attempts"] for e in extras]))
    if extras and "searches" in extras[0]:
        row["median_searches"] = float(np.median([e["searches"] for e in extras]))
    return row


def run_size(n: int, count: int, names: tuple[str, ...], seed: int, progress: bool = True) -> dict:
    """Every solver on the same ``count`` targets of the n-DOF benchmark chain, interleaved per target."""
    chain = bench_chain(n)
    fk_worst = check_peer_models(chain, names, seed=seed)
    targets: TargetSet = random_targets(chain, count, seed=seed)
    solvers = make_solvers(chain, names, seed)
    for s in solvers:  # warm-up, untimed: first-call costs (imports, caches) stay out of the figures
        s.solve(targets.T_base_tip[0])
        if hasattr(s, "solve_all"):
            s.solve_all(targets.T_base_tip[:2])
    records: dict[str, list[dict]] = {s.name: [] for s in solvers}
    t_start = time.perf_counter()
    for i in range(len(targets)):
        T = targets.T_base_tip[i]
        first = i % len(solvers)
        for s in solvers[first:] + solvers[:first]:
            q, elapsed, extra = s.solve(T)
            pos_err, dir_err, inside = solution_errors(chain, q, T)
            records[s.name].append(
                {
                    "time_s": elapsed,
                    "pos_err_m": pos_err,
                    "dir_err_rad": dir_err,
                    "inside_limits": inside,
                    "extra": extra,
                }
            )
        if progress and (i + 1) % max(1, len(targets) // 5) == 0:
            print(
                f"  n={n}: {i + 1}/{len(targets)} targets, {time.perf_counter() - t_start:.0f} s",
                file=sys.stderr,
            )
    rows = [summarize(s.name, s.constrains, s.settings, n, records[s.name]) for s in solvers]
    # Batch: all the targets in one call per solver (after the per-target runs, solver after solver).
    for s, row in zip(solvers, rows):
        t0 = time.perf_counter()
        s.solve_all(targets.T_base_tip) if hasattr(s, "solve_all") else solve_all_in_turn(s, targets.T_base_tip)
        row["batch_time_per_target_s"] = (time.perf_counter() - t0) / len(targets)
    return {
        "dof": n,
        "link_length_m": chain.link_length_m,
        "targets": count,
        "fk_check_max_diff": fk_worst,
        "wall_time_s": time.perf_counter() - t_start,
        "rows": rows,
    }


def fit_exponent(n: np.ndarray, t: np.ndarray) -> float:
    """Slope of log t against log n (least squares): t ~ n^slope."""
    return float(np.polyfit(np.log(n), np.log(t), 1)[0])


def run_scaling(sizes: tuple[int, ...], count: int, seed: int) -> dict:
    """hyperik alone over ``sizes``: median time per target and per attempt, with fitted exponents."""
    rows = []
    for n in sizes:
        chain = bench_chain(n)
        targets = random_targets(chain, count, seed=seed)
        solver = HyperikSolver(chain)
        solver.solve(targets.T_base_tip[0])
        times, cpus, attempts, ok, fine = [], [], [], 0, 0
        for T in targets.T_base_tip:
            q, elapsed, extra = solver.solve(T)
            pos_err, _, inside = solution_errors(chain, q, T)
            times.append(elapsed)
            cpus.append(extra["cpu_s"])
            attempts.append(extra["attempts"])
            ok += bool(inside and pos_err <= SUCCESS_TOL_M)
            fine += bool(inside and pos_err <= FINE_TOL_M)
        times_a = np.array(times)
        per_attempt = times_a / np.array(attempts)
        rows.append(
            {
                "dof": n,
                "targets": count,
                "median_time_s": float(np.median(times_a)),
                "mean_time_s": float(np.mean(times_a)),
                "median_cpu_s": float(np.median(cpus)),
                "median_attempts": float(np.median(attempts)),
                "median_time_per_attempt_s": float(np.median(per_attempt)),
                "successes": ok,
                "within_1e-9_m": fine,
            }
        )
        print(f"  n={n}: median {rows[-1]['median_time_s'] * 1e3:.1f} ms, {ok}/{count}", file=sys.stderr)
    dofs = np.array([r["dof"] for r in rows], dtype=float)
    return {
        "rows": rows,
        "exponent_median_time": fit_exponent(dofs, np.array([r["median_time_s"] for r in rows])),
        "exponent_mean_time": fit_exponent(dofs, np.array([r["mean_time_s"] for r in rows])),
        "exponent_time_per_attempt": fit_exponent(
            dofs, np.array([r["median_time_per_attempt_s"] for r in rows])
        ),
    }


# --------------------------------------------------------------------------------------------- reporting


def machine_info() -> dict:
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = {}
    for pkg in ("hyperik", "numpy", "scipy", "roboticstoolbox-python", "ikpy"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    repo = Path(__file__).resolve().parent.parent
    try:
        commit = subprocess.run(
            ["git", "-C", str(repo), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(repo), "status", "--porcelain", "--untracked-files=no", "hyperik"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        commit += " (hyperik/ has uncommitted changes)" if dirty else ""
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    return {
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "versions": versions,
        "hyperik_commit": commit,
        "load_average_1min_at_start": round(os.getloadavg()[0], 2),
        "threads": {var: os.environ.get(var) for var in THREAD_VARIABLES},
    }


def _ms(t: float | None) -> str:
    if t is None:
        return "-"
    return f"{t * 1e3:.3g}" if t < 1.0 else f"{t * 1e3:.0f}"


def markdown_report(report: dict) -> str:
    m = report["machine"]
    lines = [
        f"Date {m['date']}; CPU {m['cpu']}, {m['cores']} cores; Python {m['python']}; "
        + ", ".join(f"{k} {v}" for k, v in m["versions"].items() if v)
        + f"; hyperik at {m['hyperik_commit']}; 1-min load average at start {m['load_average_1min_at_start']}; "
        + ", ".join(f"{k}={v}" for k, v in m["threads"].items())
        + ".",
        "",
    ]
    if "sizes" in report:
        lines += [
            (
                "| DOF | solver | constrains | targets | median ms | median CPU ms | mean ms | p90 ms "
                "| batch ms per target | success (1e-6 m) | within 1e-9 m | success + k 1e-6 rad |"
            ),
            "|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for size in report["sizes"]:
            for r in size["rows"]:
                lines.append(
                    f"| {r['dof']} | {r['solver']} | {r['constrains']} | {r['targets']} | {_ms(r['median_time_s'])} "
                    f"| {_ms(r['median_cpu_s'])} | {_ms(r['mean_time_s'])} | {_ms(r['p90_time_s'])} "
                    f"| {_ms(r.get('batch_time_per_target_s'))} | {r['successes']}/{r['targets']} ({100 * r['success_rate']:.0f}%) "
                    f"| {r['within_1e-9_m']} | {r['success_and_direction_1e-6_rad']} |"
                )
        lines.append("")
        seen = {}
        for size in report["sizes"]:
            for r in size["rows"]:
                seen.setdefault(r["solver"], r["settings"])
        lines += [f"- {name}: {settings}" for name, settings in seen.items()]
    if "scaling" in report:
        sc = report["scaling"]
        lines += [
            (
                "| DOF | targets | median ms | median CPU ms | mean ms | median attempts | median ms per attempt "
                "| success (1e-6 m) | within 1e-9 m |"
            ),
            "|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for r in sc["rows"]:
            lines.append(
                f"| {r['dof']} | {r['targets']} | {_ms(r['median_time_s'])} | {_ms(r['median_cpu_s'])} "
                f"| {_ms(r['mean_time_s'])} "
                f"| {r['median_attempts']:.0f} | {_ms(r['median_time_per_attempt_s'])} "
                f"| {r['successes']}/{r['targets']} | {r['within_1e-9_m']} |"
            )
        lines += [
            "",
            (
                f"Fitted exponent (time ~ n^e, least squares on log-log): median time e = "
                f"{sc['exponent_median_time']:.2f}, mean time e = {sc['exponent_mean_time']:.2f}, "
                f"time per attempt e = {sc['exponent_time_per_attempt']:.2f}."
            ),
        ]
    return "\n".join(lines)


def _sizes(text: str) -> tuple[int, ...]:
    try:
        sizes = tuple(int(x) for x in text.split(",") if x.strip())
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"sizes: expected comma-separated integers, got {text!r}") from exc
    bad = [n for n in sizes if n % 2 or n < 4]
    if not sizes or bad:
        raise argparse.ArgumentTypeError(f"sizes: every size must be an even DOF >= 4, got {text!r}")
    return sizes


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--sizes", type=_sizes, help="comma-separated DOFs (default 12,20,40,80; scaling 12..200)"
    )
    ap.add_argument(
        "--count", type=int, help="targets per size (default 100 up to 40 DOF, 50 beyond; scaling 30)"
    )
    ap.add_argument("--solvers", default=",".join(ALL_SOLVERS), help="comma-separated subset of the solvers")
    ap.add_argument(
        "--seed", type=int, default=DEFAULT_SEED, help="seed of the targets and of ik_LM's starts"
    )
    ap.add_argument("--scaling", action="store_true", help="hyperik alone over 12..200 DOF, fitted exponent")
    ap.add_argument("--json", type=Path, help="also write the full results to this JSON file")
    args = ap.parse_args(argv)
    if args.count is not None and args.count < 1:
        ap.error("count: must be at least 1")
    report: dict = {"machine": machine_info()}
    if args.scaling:
        sizes = args.sizes or SCALING_SIZES
        report["scaling"] = run_scaling(sizes, args.count or 30, args.seed)
    else:
        names = tuple(s.strip() for s in args.solvers.split(",") if s.strip())
        unknown = [s for s in names if s not in ALL_SOLVERS]
        if unknown:
            ap.error(f"solvers: unknown {unknown}; choose from {', '.join(ALL_SOLVERS)}")
        missing = [mod for name, mod in PEER_MODULES.items() if name in names and find_spec(mod) is None]
        if missing:
            ap.error(
                f"solvers: {', '.join(missing)} not installed here; use the benchmark environment "
                "(benchmarks/requirements-bench.txt) or --solvers hyperik"
            )
        sizes = args.sizes or DEFAULT_SIZES
        report["sizes"] = [run_size(n, args.count or default_count(n), names, args.seed) for n in sizes]
    report["command"] = " ".join([Path(sys.argv[0]).name] + (argv if argv is not None else sys.argv[1:]))
    print(markdown_report(report))
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
