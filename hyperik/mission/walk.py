"""Walking the mission schema's types: the models a type holds, the keys of a block, the items of a list (for
the messages of :mod:`hyperik.mission.messages` and the sweep's dotted keys)."""

from __future__ import annotations

import types
import typing
from typing import Annotated, Any, Union

from pydantic import BaseModel


def unwrap(tp: Any) -> Any:
    """Strip Annotated and Optional from a type."""
    while True:
        origin = typing.get_origin(tp)
        if origin is Annotated:
            tp = typing.get_args(tp)[0]
        elif origin in (Union, types.UnionType):
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            if len(args) != 1:
                return tp
            tp = args[0]
        else:
            return tp


def models(tp: Any) -> list[type[BaseModel]]:
    tp = unwrap(tp)
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return [tp]
    if typing.get_origin(tp) in (Union, types.UnionType):
        return [m for a in typing.get_args(tp) for m in models(a)]
    return []


def schema_fields(tp: Any, node: dict) -> dict[str, Any] | None:
    """The keys a mission mapping ``node`` may hold where its schema type is ``tp``, each with the schema type
    of its value; None where unknown.  Of a union of blocks (the trajectory kinds) the one that
    ``node['kind']`` names."""
    found = models(tp) if tp is not None else []
    if not found:
        return None
    if len(found) > 1:
        found = [m for m in found if tag(m) == node.get("kind")] or found
    return {name: f.annotation for m in found for name, f in m.model_fields.items()}


def tag(model: type[BaseModel]) -> Any:
    field = model.model_fields.get("kind")
    args = typing.get_args(field.annotation) if field is not None else ()
    return args[0] if args else None


def schema_item_type(tp: Any) -> Any:
    """The schema type of the items of a list whose schema type is ``tp`` (None where unknown)."""
    tp = unwrap(tp) if tp is not None else None
    args = typing.get_args(tp) if typing.get_origin(tp) in (list, tuple) else ()
    return args[0] if args else None
