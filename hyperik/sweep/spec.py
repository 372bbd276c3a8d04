"""What a sweep is: a mission, the keys it varies (dotted paths into the mission mapping, such as
``trajectory.nodes[2].position_m``) with their values, and the cases (their Cartesian product).

``--set KEY=VALUES`` (each value YAML): ``v1,v2`` (commas inside brackets belong to the value), ``v1;v2``
(split at semicolons only) or ``lo:hi:count`` (``count`` >= 2 evenly spaced numbers, both ends included; whole
numbers when ``lo``, ``hi`` and the step are whole).  A sweep file holds the same in YAML; it is told from a
mission file by its top-level ``sweep`` key::

    mission: truss_20dof.yaml          # relative to the sweep file
    sweep:                             # key: a list of values, or a text in the --set syntax
      environment.truss.bay_size_m: 0.45:0.55:3
      manipulator.link_radius_m: [0.02, 0.0225]
    out: results/sweeps/truss          # optional, relative to the working folder like --out
    workers: 2                         # optional
    scheduler: tcp://10.0.0.5:8786     # optional, a Dask scheduler
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from hyperik.errors import InvalidInputError
from hyperik.mission.load import MissionError, load_mission_dict, read_yaml
from hyperik.mission.messages import format_path, key_hint
from hyperik.mission.schema import MissionSchema
from hyperik.mission.walk import schema_fields, schema_item_type

SWEEP_FILE_KEYS = ("mission", "sweep", "out", "workers", "scheduler")
MAX_CASES = 100_000
MAX_ID_CHARS = 64
MAX_LISTED_PROBLEMS = 10

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_RANGE = re.compile(rf"\s*({_NUMBER})\s*:\s*({_NUMBER})\s*:\s*(\d+)\s*")
_EXPONENT_FLOAT = re.compile(r"\s*[-+]?(?:\d+\.?\d*|\.\d+)[eE][-+]?\d+\s*")  # YAML 1.1 reads 1e-3 as text
_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
_PART = re.compile(rf"({_NAME})((?:\[\d+\])*)")
_INDEX = re.compile(r"\[(\d+)\]")

KeyPath = tuple[str | int, ...]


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


@dataclass(frozen=True)
class Axis:
    """One swept key (a dotted path) and its ``values`` (plain YAML: numbers, text, true/false, lists)."""

    key: str
    values: tuple

    def __post_init__(self) -> None:
        object.__setattr__(self, "key", format_path(parse_key(self.key)))
        values = tuple(_plain(v, self.key) for v in self.values)
        if not values:
            raise InvalidInputError(f"sweep key {self.key}: no values given")
        for i, v in enumerate(values):
            if any(_same(v, s) for s in values[:i]):
                raise InvalidInputError(f"sweep key {self.key}: the value {value_text(v)} is given twice")
        object.__setattr__(self, "values", values)

    @property
    def path(self) -> KeyPath:
        return parse_key(self.key)


@dataclass(frozen=True)
class Case:
    """One case: ``case_id`` (its folder's name), the ``values`` of the keys (in the axes' order) and the
    mission mapping with them set."""

    case_id: str
    values: tuple
    data: dict = field(repr=False, compare=False)


@dataclass(frozen=True)
class Sweep:
    """A mission file (``mission_path``), its parsed mapping ``mission_data`` and text, and the ``axes``.
    ``out_dir``, ``workers`` and ``scheduler`` are what the sweep file gave (None: not given); ``name`` names
    the sweep's default folder (:attr:`default_out_dir`; empty: made of the mission's name and the keys)."""

    mission_path: Path
    mission_data: dict = field(repr=False)
    mission_text: str = field(repr=False)
    axes: tuple[Axis, ...]
    out_dir: Path | None = None
    workers: int | None = None
    scheduler: str | None = None
    name: str = ""

    def __post_init__(self) -> None:
        if not self.axes:
            raise InvalidInputError("sweep: no keys to sweep; give at least one --set KEY=VALUES")
        for k in self.keys:
            if self.keys.count(k) > 1:
                raise InvalidInputError(f"sweep key {k}: given twice")
        for a in self.axes:
            for b in self.axes:
                if a is not b and b.path[: len(a.path)] == a.path:
                    raise InvalidInputError(f"sweep keys {a.key} and {b.key}: one lies inside the other")
        if self.case_count > MAX_CASES:
            raise InvalidInputError(f"sweep: {self.case_count} cases, more than the {MAX_CASES} allowed")

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(a.key for a in self.axes)

    @property
    def case_count(self) -> int:
        return math.prod(len(a.values) for a in self.axes)

    @property
    def mission_name(self) -> str:
        name = self.mission_data.get("name")
        return name.strip() if isinstance(name, str) and name.strip() else self.mission_path.stem

    @property
    def default_out_dir(self) -> Path:
        """``results/sweeps/<name>`` without ``--out`` or ``out``: the sweep file's name, or the mission's and
        the keys' (``truss-inspection-20dof_link_radius_m``), so that sweeps of other keys do not meet."""
        return Path("results") / "sweeps" / (self.name or _folder_name(self.mission_name, self.keys))

    def cases(self) -> list[Case]:
        """Every case, the last key varying fastest; each mission mapping is a fresh copy."""
        width = max(3, len(str(self.case_count)))
        out = []
        for index, values in enumerate(itertools.product(*(a.values for a in self.axes)), start=1):
            data = copy.deepcopy(self.mission_data)
            for axis, value in zip(self.axes, values):
                set_key(data, axis.path, copy.deepcopy(value))
            out.append(Case(case_id(index, width, self.keys, values), tuple(values), data))
        return out


def _folder_name(name: str, keys: tuple[str, ...]) -> str:
    """``name`` and each key without its first part (``environment.truss.bay_size_m``: ``truss.bay_size_m``),
    joined by ``_``, as one folder name."""
    parts = [name, *(key.partition(".")[2] or key for key in keys)]
    return "_".join(re.sub(r"[^A-Za-z0-9._-]+", "", p) for p in parts) or "sweep"


def canonical_json(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False, default=str)


def _same(a: Any, b: Any) -> bool:
    return canonical_json(a) == canonical_json(b) and type(a) is type(b)


def _plain(value: Any, key: str) -> Any:
    """A value as plain JSON data; ``1e-3`` (text to YAML 1.1, a number to the schema) becomes a number."""
    if isinstance(value, str) and _EXPONENT_FLOAT.fullmatch(value):
        return float(value)
    if isinstance(value, float) and not math.isfinite(value):
        raise InvalidInputError(f"sweep key {key}: values must be finite, got {value}")
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, (list, tuple)):
        return [_plain(v, key) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v, key) for k, v in value.items()}
    raise InvalidInputError(
        f"sweep key {key}: {value!r} is not a number, true/false, text or list (quote it to give text)"
    )


def value_text(value: Any) -> str:
    """A value as one short line of YAML flow text: ``1.6``, ``true``, ``[0.6, 0.3, 0.1]``."""
    if isinstance(value, bool) or value is None:
        return json.dumps(value)
    if isinstance(value, (int, float, str)):
        return repr(value) if isinstance(value, float) else str(value)
    return yaml.safe_dump(value, default_flow_style=True, width=10_000).strip().removesuffix("...").strip()


def values_text(keys: tuple[str, ...], values) -> str:
    """``key=value, ...`` of a case."""
    return ", ".join(f"{k}={value_text(v)}" for k, v in zip(keys, values))


def case_id(index: int, width: int, keys: tuple[str, ...], values: tuple) -> str:
    """``c003-ik.rho_default=1.6``: the index, then each key=value (characters other than letters, digits and
    ``._+=-`` become ``_``).  Too long, the keys shorten to their last name, then everything to a hash."""
    head = f"c{index:0{width}d}"
    for short in (False, True):
        parts = []
        for key, value in zip(keys, values):
            name = key.rsplit(".", 1)[-1] if short else key
            text = value_text(value)
            text = text.replace(", ", "_") if isinstance(value, (list, dict)) else text
            parts.append(f"{name}={text}")
        label = re.sub(r"[^A-Za-z0-9._+=-]+", "_", "-".join(parts)).strip("_")
        if len(head) + 1 + len(label) <= MAX_ID_CHARS:
            return f"{head}-{label}"
    digest = hashlib.sha256(canonical_json([list(keys), list(values)]).encode("utf-8")).hexdigest()[:10]
    return f"{head}-{digest}"


def parse_values(text: str, key: str) -> tuple:
    """The values of one ``--set`` (see the module docstring for the syntax)."""
    if not isinstance(text, str) or not text.strip():
        raise InvalidInputError(f"--set {key}: no values after '='")
    if ";" in text:
        parts = text.split(";")
    else:
        rng = _RANGE.fullmatch(text)
        if rng is not None:
            return _range(rng.group(1), rng.group(2), int(rng.group(3)), key)
        parts = _split_top_level(text, key)
    values = []
    for part in parts:
        if not part.strip():
            raise InvalidInputError(f"--set {key}: an empty value in {text!r}")
        try:
            values.append(yaml.safe_load(part))
        except yaml.YAMLError as exc:
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            raise InvalidInputError(f"--set {key}: {part.strip()!r} is not a YAML value: {problem}") from None
    return tuple(values)


def _range(lo_text: str, hi_text: str, count: int, key: str) -> tuple:
    if count < 2:
        raise InvalidInputError(f"--set {key}: a range lo:hi:count needs count >= 2, got {count}")
    lo, hi = float(lo_text), float(hi_text)
    whole = all(re.fullmatch(r"\s*[-+]?\d+\s*", t) for t in (lo_text, hi_text))
    if whole and (int(hi) - int(lo)) % (count - 1) == 0:
        step = (int(hi) - int(lo)) // (count - 1)
        return tuple(int(lo) + i * step for i in range(count))
    return tuple(float(f"{lo + (hi - lo) * i / (count - 1):.12g}") for i in range(count))


def _split_top_level(text: str, key: str) -> list[str]:
    """Split at the commas outside brackets, braces and quotes."""
    parts, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
            if depth < 0:
                raise InvalidInputError(f"--set {key}: unbalanced brackets in {text!r}")
        elif ch == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    if depth != 0 or quote:
        raise InvalidInputError(f"--set {key}: unbalanced brackets or quotes in {text!r}")
    parts.append(text[start:])
    return parts


def parse_set(option: str) -> Axis:
    """``"KEY=VALUES"`` (one ``--set``) as an :class:`Axis`."""
    key, eq, text = option.partition("=")
    if not eq or not key.strip():
        raise InvalidInputError(f"--set {option!r}: write KEY=VALUES, e.g. --set ik.rho_default=1.5,1.6,1.7")
    key = key.strip()
    parse_key(key)
    return Axis(key, parse_values(text, key))


def is_sweep_file(data: object) -> bool:
    """Whether a parsed YAML file is a sweep file (its top level has ``sweep``) rather than a mission."""
    return isinstance(data, dict) and "sweep" in data


def load_sweep(path: Path | str, sets: list[str] | tuple[str, ...] = ()) -> Sweep:
    """A sweep from a mission file plus ``sets`` (``--set`` texts), or from a sweep file (plus ``sets``)."""
    path = Path(path)
    data = read_yaml(path)
    out = workers = scheduler = None
    axes: list[Axis] = []
    if is_sweep_file(data):
        unknown = sorted(str(k) for k in data if k not in SWEEP_FILE_KEYS)
        if unknown:
            has = ", ".join(SWEEP_FILE_KEYS)
            raise InvalidInputError(f"{path}: unknown key(s) {', '.join(unknown)}; a sweep file has {has}")
        mission = data.get("mission")
        if not isinstance(mission, str) or not mission.strip():
            raise InvalidInputError(f"{path}: mission: required, the path of the mission file")
        block = data["sweep"]
        if not isinstance(block, dict) or not block:
            example = "ik.rho_default: [1.5, 1.7]"
            raise InvalidInputError(f"{path}: sweep: must map each key to its values, e.g. {example}")
        for key, spec in block.items():
            try:
                if isinstance(spec, str):
                    spec = parse_values(spec, str(key))
                axes.append(Axis(str(key), tuple(spec) if isinstance(spec, (list, tuple)) else (spec,)))
            except InvalidInputError as exc:
                raise InvalidInputError(f"{path}: sweep: {exc}") from None
        out = Path(data["out"]) if data.get("out") is not None else None
        workers = data.get("workers")
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
            raise InvalidInputError(f"{path}: workers: must be a whole number >= 1, got {workers!r}")
        scheduler = str(data["scheduler"]) if data.get("scheduler") is not None else None
        mission_path = (path.parent / Path(mission).expanduser()).resolve()
        mission_data = read_yaml(mission_path)
    else:
        mission_path, mission_data = path.resolve(), data
    if not isinstance(mission_data, dict):
        raise MissionError(str(mission_path), [("", "the top level must be a mapping of keys")])
    extra = [parse_set(s) for s in sets]
    name = _folder_name(path.stem, tuple(a.key for a in extra)) if axes else ""
    return Sweep(mission_path, mission_data, mission_path.read_text(encoding="utf-8"), tuple(axes + extra),
                 out, workers, scheduler, name)


def validate_cases(sweep: Sweep, cases: list[Case]) -> None:
    """Check every case as a mission; raise InvalidInputError naming each bad case, its key values and the
    mission's problems (the first few cases when many are bad)."""
    bad = []
    for case in cases:
        try:
            load_mission_dict(case.data, str(sweep.mission_path), sweep.mission_path.parent)
        except MissionError as exc:
            bad.append((case, exc))
    if not bad:
        return
    lines = [f"{len(bad)} of {len(cases)} sweep cases are not valid missions; nothing was run"]
    for case, exc in bad[:MAX_LISTED_PROBLEMS]:
        problems = "; ".join(f"{p}: {m}" if p else m for p, m in exc.problems)
        lines.append(f"  case {case.case_id} ({values_text(sweep.keys, case.values)}): {problems}")
    if len(bad) > MAX_LISTED_PROBLEMS:
        lines.append(f"  ... and {len(bad) - MAX_LISTED_PROBLEMS} more")
    raise InvalidInputError("\n".join(lines))
