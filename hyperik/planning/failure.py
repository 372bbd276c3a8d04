"""Why a plan failed, in words for its user: one short line (at most :data:`LINE_CHARS` characters) that
numbers the nodes as the mission does and ends with what to try, and beside it the whole account.  Segment i
of the plan's node list (inserted nodes among them) runs from its node i to node i + 1.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from hyperik.planning.path_check import BadSegment
    from hyperik.planning.result import NodePlan

LINE_CHARS = 200  # the most a failure's line may take
TRY = "; try: "
DEVIATION, JOINT_LIMIT, CLEARANCE = "deviation", "joint limit", "clearance"  # what makes a segment bad


@dataclass(frozen=True)
class Failure:
    """A plan's failure: ``line`` what the user reads, ``details`` the whole account."""

    line: str
    details: str

    def __post_init__(self) -> None:
        if len(self.line) > LINE_CHARS or "\n" in self.line:
            raise ValueError(f"a failure's line is one line of at most {LINE_CHARS} characters: "
                             f"{self.line!r}")

    @classmethod
    def of(cls, text: str | Failure) -> Failure:
        """A failure told by ``text`` alone, its line shortened to fit (a failure already made is itself)."""
        return text if isinstance(text, Failure) else cls(bounded(text), text)


def bounded(text: str, limit: int = LINE_CHARS) -> str:
    """``text`` (``what; try: advice, or advice, or ...``) on one line of at most ``limit`` characters: the
    last advice dropped where the failure fits beside the first, else the failure cut short ("...") and the
    advice kept to a third of the line."""
    text = " ".join(text.split())
    if len(text) <= limit:
        return text
    what, sep, advice = text.partition(TRY)
    if not sep:
        return _cut(what, limit)
    options = advice.split(", or ")

    def fits(k: int, room: int) -> bool:
        return len(", or ".join(options[:k])) <= room

    if len(what) + len(sep) + len(options[0]) <= limit:
        k = max(k for k in range(1, len(options) + 1) if fits(k, limit - len(what) - len(sep)))
        return what + sep + ", or ".join(options[:k])
    third = limit // 3 - len(sep)
    k = max([k for k in range(1, len(options) + 1) if fits(k, third)], default=1)
    advice = _cut(", or ".join(options[:k]), limit // 2 - len(sep))
    return _cut(what, limit - len(sep) - len(advice)) + sep + advice


def _cut(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[: max(limit - 3, 0)].rstrip(" ,;:(") + "..."


def node_name(nodes: list[NodePlan], i: int) -> str:
    """Node ``i``: "mission node 2", or "the node inserted between mission nodes 1 and 2"."""
    if nodes[i].source_index is not None:
        return f"mission node {nodes[i].source_index}"
    return f"the node inserted {span(nodes, i - 1)}"


def span(nodes: list[NodePlan], i: int) -> str:
    """Segment ``i``: "between mission nodes 1 and 2" (the mission's nodes on either side of it)."""
    a, b = _span(nodes, i)
    return f"between mission nodes {a} and {b}"


def _span(nodes: list[NodePlan], i: int) -> tuple[int, int]:
    before = [n.source_index for n in nodes[: i + 1] if n.source_index is not None]
    after = [n.source_index for n in nodes[i + 1:] if n.source_index is not None]
    return (before[-1] if before else 0), (after[0] if after else len(nodes) - 1)


def node_failure(nodes: list[NodePlan], i: int, reason: str) -> Failure:
    """Node ``i`` has no solution, for ``reason`` (the IK's or the search's, with its advice)."""
    return Failure.of(f"{node_name(nodes, i)}: {reason}")


def blocked_node_failure(nodes: list[NodePlan], i: int, worst, margin_m: float) -> Failure:
    """Node ``i``'s clearest arm is below ``margin_m`` (m); ``worst`` is what blocks it."""
    line = (f"{node_name(nodes, i)}: blocked: link {worst.link} of the clearest arm found is "
            f"{1e3 * worst.clearance_m:.1f} mm from {worst.against} (margin {1e3 * margin_m:g} mm){TRY}move the "
            f"target away from {worst.against}, or a larger optimize.max_evaluations, or a lower "
            "environment.clearance_margin_m")
    return Failure(bounded(line), f"{node_name(nodes, i)}: blocked: the clearest arm the search found: {worst}")


def path_failure(nodes: list[NodePlan], bad: dict[int, BadSegment], gave_up: str) -> Failure:
    """The path is still bad in the segments ``bad`` (segment -> why); ``gave_up`` says why it stays so."""
    spans: dict[tuple[int, int], list[BadSegment]] = {}
    for i in sorted(bad):
        spans.setdefault(_span(nodes, i), []).append(bad[i])
    (a, b), problems = min(spans.items(), key=lambda item: min(_severity(p) for p in item[1]))
    problem = min(problems, key=_severity)
    inserted = sum(1 for k in range(1, len(nodes))
                   if nodes[k].source_index is None and _span(nodes, k - 1) == (a, b))
    others = len(spans) - 1
    more = f"; {others} more bad span{'s' if others > 1 else ''}" if others else ""
    line = (f"the path between mission nodes {a} and {b}: {summary(problem)} ({inserted} "
            f"node{'s' if inserted != 1 else ''} inserted{gave_up}{more}){TRY}{advice(problem, a, b)}")
    details = "; ".join(f"{span(nodes, i)} (plan nodes {i} and {i + 1}): {bad[i]}" for i in sorted(bad))
    return Failure(bounded(line), f"the path could not be made good ({len(nodes)} nodes{gave_up}): {details}")


def inserted_failure(nodes: list[NodePlan], i: int, why: BadSegment, reason: str) -> Failure:
    """The node inserted in segment ``i`` (bad for ``why``) has no solution, for ``reason``."""
    a, b = _span(nodes, i)
    what = reason.partition(TRY)[0]
    line = (f"a node inserted between mission nodes {a} and {b} has no solution ({what})"
            f"{TRY}{advice(why, a, b)}")
    details = f"an intermediate node {span(nodes, i)} (plan nodes {i} and {i + 1}; {why}): {reason}"
    return Failure(bounded(line), details)


def connection_failure(nodes: list[NodePlan], i: int, why: BadSegment, reason: str) -> Failure:
    """Segment ``i`` (bad for ``why``) could not be connected by the transfer planner, for ``reason``."""
    a, b = _span(nodes, i)
    line = (f"the path between mission nodes {a} and {b}: {summary(why)}, and the transfer planner found no "
            f"clear way round it{TRY}a longer trajectory.transfer_time_limit_s, or {advice(why, a, b)}")
    details = f"{span(nodes, i)} (plan nodes {i} and {i + 1}): {why}; connecting them: {reason}"
    return Failure(bounded(line), details)


def transfer_failure(phase: str, where: str, node: str, reason: str) -> Failure:
    """The ``phase`` between ``where`` (the mission's key) and ``node`` found no path, for ``reason``."""
    text = f"the {phase} between {where} and {node}: {reason}"
    advice = f"a longer trajectory.transfer_time_limit_s, or move {where} or {node}"
    return Failure(bounded(f"{text}{TRY}{advice}"), text)


def summary(problem: BadSegment) -> str:
    """What is wrong in a bad segment, in a few words."""
    if problem.kind == DEVIATION:
        return (f"the tool strays {1e3 * problem.measured:.1f} mm from its path (allowed "
                f"{1e3 * problem.allowed:.1f} mm)")
    if problem.kind == JOINT_LIMIT:
        return (f"joint {problem.joint} overshoots its {np.degrees(problem.allowed):.4g} deg limit by "
                f"{np.degrees(problem.measured - problem.allowed):.2f} deg")
    near = problem.near
    depth_mm = 1e3 * problem.measured
    if depth_mm < 0:
        return f"link {near.link} cuts {-depth_mm:.1f} mm into {near.against}"
    return f"link {near.link} is {depth_mm:.1f} mm from {near.against} (margin {1e3 * problem.allowed:g} mm)"


def advice(problem: BadSegment, a: int, b: int) -> str:
    """What to try where a segment between mission nodes ``a`` and ``b`` ("them") is bad for ``problem``."""
    if problem.kind == DEVIATION:
        return "add nodes between them, or raise trajectory.max_path_deviation_m"
    if problem.kind == JOINT_LIMIT:
        return "add a node between them, or raise manipulator.joint_limit_deg"
    against = problem.near.against
    away = "so that the arm folds less" if against.startswith("link ") else f"away from {against}"
    return (f"move mission node {a} or {b} {away}, or add a node between them where the arm is clear, or "
            "lower environment.clearance_margin_m")


def _severity(problem: BadSegment) -> tuple[int, float]:
    """Which problem to tell first: the least clearance, the largest overshoot, the largest deviation."""
    if problem.kind == CLEARANCE:
        return 0, problem.measured
    return (1 if problem.kind == JOINT_LIMIT else 2), -problem.measured
