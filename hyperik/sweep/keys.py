"""Dotted key paths into a mission mapping: ``ik.rho_default``, ``trajectory.nodes[2].position_m`` (names,
each optionally followed by list indexes from 0 in brackets)."""

from __future__ import annotations

import re
from typing import Any

from hyperik.errors import InvalidInputError
from hyperik.mission.messages import format_path, key_hint
from hyperik.mission.schema import MissionSchema
from hyperik.mission.walk import schema_fields, schema_item_type

KeyPath = tuple[str | int, ...]

_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
_PART = re.compile(rf"({_NAME})((?:\[\d+\])*)")
_INDEX = re.compile(r"\[(\d+)\]")


def parse_key(key: str) -> KeyPath:
    """``"trajectory.nodes[2].position_m"`` -> ``("trajectory", "nodes", 2, "position_m")``."""
    if not isinstance(key, str) or not key.strip():
        raise InvalidInputError("sweep key: must be a dotted key path such as ik.rho_default, got nothing")
    path: list[str | int] = []
    for part in key.strip().split("."):
        match = _PART.fullmatch(part)
        if match is None:
            raise InvalidInputError(
                f"sweep key {key!r}: {part!r} is not a key name (letters, digits, _) with optional [index] "
                "suffixes; write keys like ik.rho_default or trajectory.nodes[2].position_m"
            )
        path.append(match.group(1))
        path.extend(int(i) for i in _INDEX.findall(match.group(2)))
    return tuple(path)


def set_key(data: dict, path: KeyPath, value: Any) -> None:
    """Set ``value`` at ``path`` in the mission mapping ``data`` (in place).  Every mapping and list along the
    path must exist, except a key the mission schema allows and the mission leaves out (or gives as empty):
    it is created, with the mappings that hold it."""
    key = format_path(path)
    node: Any = data
    schema: Any = MissionSchema
    for i, part in enumerate(path):
        last = i == len(path) - 1
        here = format_path(path[:i]) or "the mission"
        if isinstance(part, int):
            if not isinstance(node, list):
                raise InvalidInputError(f"sweep key {key}: {here} is not a list, so [{part}] cannot index it")
            if part >= len(node):
                why = f"index {part} is out of range, {here} has {len(node)} items"
                raise InvalidInputError(f"sweep key {key}: {why}")
            schema = schema_item_type(schema)
        else:
            if not isinstance(node, dict):
                raise InvalidInputError(f"sweep key {key}: {here} is not a mapping, it has no key '{part}'")
            fields = schema_fields(schema, node)
            known = fields is not None and part in fields
            if part not in node and not known:
                hint = key_hint(part, list(fields or {}), "valid keys there")
                why = f"no key '{part}' in {here}, and the mission schema has none there either{hint}"
                raise InvalidInputError(f"sweep key {key}: {why}")
            if not last and node.get(part) is None:
                if not known or isinstance(path[i + 1], int):
                    why = f"the mission gives no {format_path(path[: i + 1])} to look into"
                    raise InvalidInputError(f"sweep key {key}: {why}")
                node[part] = {}
            schema = fields[part] if known else None
        if last:
            node[part] = value
        else:
            node = node[part]
