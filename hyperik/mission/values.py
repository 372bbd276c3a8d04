"""The value types of mission keys, each checked with a message that says what is wrong ("must be greater than
0, got -1"): the validators of :mod:`hyperik.mission.schema`'s fields."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from pydantic_core import PydanticCustomError

from hyperik.kinematics.chain import MAX_DOF, MIN_DOF
from hyperik.kinematics.parameters import RHO_MAX, RHO_MIN

MAX_SEED = 2**32 - 1
MAX_SEGMENTS = 10_000


def show(value: Any) -> str:
    text = repr(value) if isinstance(value, str) else str(value)
    return text if len(text) <= 60 else text[:57] + "..."


def fail(kind: str, message: str, value: Any = None) -> PydanticCustomError:
    return PydanticCustomError(kind, message, {"value": show(value)})


def number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise fail("number", "must be a number, got {value}", value)
    try:
        x = float(value)  # a string such as '1e-3' is how YAML 1.1 reads an exponent without a dot
    except ValueError:
        raise fail("number", "must be a number, got {value}", value) from None
    if not math.isfinite(x):
        raise fail("number", "must be a finite number, got {value}", value)
    return x


def whole(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not float(value).is_integer():
        raise fail("whole", "must be a whole number, got {value}", value)
    return int(value)


def _within(convert: Callable[[Any], Any], ok: Callable[[Any], bool], kind: str, message: str) -> Callable:
    """The validator that converts a value with ``convert`` and refuses it with ``message`` where ``ok`` of
    the result is false."""

    def check(value: Any) -> Any:
        x = convert(value)
        if not ok(x):
            raise fail(kind, message, value)
        return x

    return check


positive = _within(number, lambda x: x > 0, "positive", "must be greater than 0, got {value}")
non_negative = _within(number, lambda x: x >= 0, "non_negative", "must be 0 or more, got {value}")
dof = _within(whole, lambda n: n % 2 == 0 and MIN_DOF <= n <= MAX_DOF, "dof",
              f"must be an even whole number from {MIN_DOF} to {MAX_DOF}, got {{value}}")
joint_limit = _within(number, lambda x: 0 < x <= 180, "joint_limit", "must lie in (0, 180] deg, got {value}")
rho = _within(number, lambda x: RHO_MIN - 1e-12 <= x <= RHO_MAX + 1e-12, "rho",
              "must lie in [sqrt 2, 2] = [1.4142, 2] (in L), got {value}")
seed = _within(whole, lambda n: 0 <= n <= MAX_SEED, "seed", "must be a whole number from 0 to 2**32 - 1, got {value}")
count = _within(whole, lambda n: n >= 1, "count", "must be a whole number >= 1, got {value}")
segments = _within(count, lambda n: n <= MAX_SEGMENTS, "segments", f"must be at most {MAX_SEGMENTS}, got {{value}}")
sweep = _within(number, lambda x: x != 0 and abs(x) <= 360, "sweep",
                "must be non-zero and at most 360 deg in magnitude, got {value}")


def vector(value: Any) -> tuple[float, float, float]:
    try:
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise fail("vector", "", value)
        x, y, z = (number(c) for c in value)
    except PydanticCustomError:
        raise fail("vector", "must be a finite 3-vector [x, y, z], got {value}", value) from None
    return (x, y, z)


def positive_vector(value: Any) -> tuple[float, float, float]:
    v = vector(value)
    if min(v) <= 0:
        raise fail("vector", "every component must be greater than 0, got {value}", value)
    return v


def direction(value: Any) -> tuple[float, float, float]:
    try:
        v = vector(value)
    except PydanticCustomError:
        v = None
    if v is None or float(np.linalg.norm(v)) < 1e-12:
        raise fail("direction", "must be a non-zero 3-vector, got {value}", value)
    return v


def bays(value: Any) -> tuple[int, int, int]:
    ok = isinstance(value, (list, tuple)) and len(value) == 3
    ok = ok and all(not isinstance(b, bool) and isinstance(b, int) and b >= 1 for b in value)
    if not ok:
        raise fail("bays", "must be three whole numbers >= 1 (bays along x, y, z), got {value}", value)
    return (int(value[0]), int(value[1]), int(value[2]))


def name(value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise fail("name", "must be a non-empty string, got {value}", value)
    return value.strip()


def mesh_entry(value: Any) -> Any:
    """``mesh: truss.stl`` is short for ``mesh: {path: truss.stl}``."""
    return {"path": value} if isinstance(value, str) else value


def inertia(value: Any) -> tuple:
    """3 principal moments or a 3 x 3 matrix (kg m^2), checked as a rigid body's (:func:`inertia_matrix`)."""
    from hyperik.dynamics.mass import inertia_matrix
    from hyperik.errors import InvalidInputError

    shaped = isinstance(value, (list, tuple)) and len(value) == 3 and (
        all(not isinstance(r, (list, tuple)) for r in value)
        or all(isinstance(r, (list, tuple)) and len(r) == 3 for r in value)
    )
    try:
        if not shaped:
            raise fail("inertia", "", value)
        rows = [tuple(number(c) for c in r) if isinstance(r, (list, tuple)) else number(r) for r in value]
    except PydanticCustomError:
        raise fail("inertia", "must be 3 principal moments [Ixx, Iyy, Izz] or a 3 x 3 matrix (kg m^2), got {value}",
                   value) from None
    try:
        inertia_matrix("inertia", rows)
    except InvalidInputError as exc:
        raise PydanticCustomError("inertia", "{why}", {"why": str(exc).removeprefix("inertia: ")}) from None
    return tuple(rows)


def masses(value: Any) -> float | tuple[float, ...]:
    """One mass (kg, > 0) or a list of them; the list's length is a rule of the mission (one per link)."""
    if isinstance(value, (list, tuple)):
        if not value:
            raise fail("masses", "must be one mass or a list of masses (kg), got an empty list", value)
        try:
            return tuple(positive(m) for m in value)
        except PydanticCustomError:
            raise fail("masses", "every mass must be a number greater than 0 (kg), got {value}", value) from None
    return positive(value)
