"""Pydantic's validation errors as the problems a user reads: the key path as written (``trajectory.nodes[1].
direction``) and what is wrong with it, unknown keys with the nearest valid name."""

from __future__ import annotations

import difflib
import types
import typing
from typing import Any, Union

from pydantic import BaseModel

from hyperik.mission.values import show
from hyperik.mission.walk import models, tag, unwrap

Problem = tuple[str, str]  # (field path such as "trajectory.nodes[1].direction", what is wrong)


def format_path(loc: tuple) -> str:
    """``("trajectory", "nodes", 1, "direction")`` -> ``"trajectory.nodes[1].direction"``."""
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def describe(err: dict, root: type[BaseModel]) -> Problem:
    """The problem of one pydantic error ``err`` in a model of type ``root``."""
    kind, ctx = err["type"], err.get("ctx") or {}
    loc, model = _resolve(tuple(err["loc"]), root)
    got = show(err.get("input"))
    if kind == "extra_forbidden":
        return format_path(loc), UNKNOWN + key_hint(str(loc[-1]), list(model.model_fields) if model else [])
    if kind == "union_tag_not_found":
        return format_path(loc + ("kind",)), "required key is missing (one of 'waypoints', 'circle')"
    if kind == "union_tag_invalid":
        expected = f"must be one of {ctx.get('expected_tags')}, got {ctx.get('tag')!r}"
        return format_path(loc + ("kind",)), expected
    messages = {
        "missing": MISSING,
        "model_type": f"must be a mapping of keys, got {got}",
        "model_attributes_type": f"must be a mapping of keys, got {got}",
        "dict_type": f"must be a mapping of keys, got {got}",
        "list_type": f"must be a list, got {got}",
        "string_type": f"must be a string, got {got}",
        "bool_type": f"must be true or false, got {got}",
        "literal_error": f"must be {ctx.get('expected')}, got {got}",
        "too_short": f"must have at least {ctx.get('min_length')} items, got {ctx.get('actual_length')}",
    }
    message = messages.get(kind, err["msg"].replace("Input should", "must").replace("Value error, ", ""))
    return format_path(loc), message


MISSING = "required key is missing"
UNKNOWN = "unknown key"


def key_hint(key: str, valid: list[str], listed: str = "valid keys") -> str:
    """What follows a message on the unknown ``key``: `` (did you mean 'x'?)`` where it is close to one of
    ``valid``, else ``; <listed>: ...`` (nothing where there are no valid keys)."""
    close = difflib.get_close_matches(key, valid, n=1, cutoff=0.6)
    if close:
        return f" (did you mean '{close[0]}'?)"
    return f"; {listed}: {', '.join(valid)}" if valid else ""


def meant_path(message: str, path: str) -> str:
    """The path of the key an unknown-key message suggests (``a.b.kee`` -> ``a.b.key``)."""
    if "'" not in message:
        return ""
    suggestion = message.split("'")[1]
    parent, dot, _ = path.rpartition(".")
    return f"{parent}{dot}{suggestion}"


def _resolve(loc: tuple, root: type[BaseModel]) -> tuple[tuple, type[BaseModel] | None]:
    """The pydantic error location ``loc`` as the user wrote it (without the tag pydantic adds for the
    trajectory ``kind``), and the model that holds its last element (whose keys an unknown key is compared
    with)."""
    tp: Any = root
    clean: list = []
    parent: type[BaseModel] | None = None
    for part in loc:
        tp = unwrap(tp)
        origin = typing.get_origin(tp)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            parent = tp
            clean.append(part)
            field = tp.model_fields.get(part) if isinstance(part, str) else None
            tp = field.annotation if field is not None else None
        elif origin in (list, tuple) and isinstance(part, int):
            clean.append(part)
            tp = typing.get_args(tp)[0]
        elif origin in (Union, types.UnionType):
            tp = next((m for m in models(tp) if tag(m) == part), None)
            if tp is None:
                clean.append(part)
        else:
            clean.append(part)
            tp = None
    return tuple(clean), parent
