"""The sweep folder on disk: the records that make a sweep resumable, and the folder read back.

Layout of a sweep folder ``DIR``::

    DIR/sweep.json              the definition: mission, keys, values, case ids (written before any case)
    DIR/cases/<case id>/        the plan folder of a case (``write_plan``); ``<case id>.failed`` if it failed
    DIR/records/<case id>.json  the record of a finished case, written atomically after its folder
    DIR/sweep.csv, DIR/sweep.html, DIR/plots/*.png    the table, the page and the plots

A case is done only when its record exists, names the same values and (unless the case raised) its folder
exists; anything else the next run redoes.  A run with other keys, values or mission is refused.

``sweep.csv`` has a row per case: ``case``, one column per key (values as YAML flow text), ``success`` (empty
for a case not run), ``reason`` (``error: ...`` for a case that raised, ``not run``) and the :data:`METRICS`.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import shutil
from collections.abc import Iterator
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from hyperik import __version__
from hyperik.atomic import atomic_write_text
from hyperik.errors import InvalidInputError
from hyperik.sweep.spec import Case, Sweep, canonical_json, value_text

DEFINITION = "sweep.json"
CASES = "cases"
RECORDS = "records"
LOCK = ".sweep.lock"
TABLE = "sweep.csv"
NOT_RUN = "not run"
FORMAT = 1

STATUS_SUCCEEDED = "succeeded"
STATUS_FAILED = "failed"  # the plan failed: a result, with its reason
STATUS_ERROR = "error"  # the case raised an exception, or its worker process died
METRICS = ("min_clearance_m", "min_clearance_default_m", "duration_s", "max_position_error_m", "solve_time_s")


def now_text() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def is_sweep_folder(path: Path | str) -> bool:
    return (Path(path) / DEFINITION).is_file()


def definition(sweep: Sweep, cases: list[Case]) -> dict:
    return {
        "format": FORMAT,
        "mission": str(sweep.mission_path),
        "mission_name": sweep.mission_name,
        "mission_digest": hashlib.sha256(canonical_json(sweep.mission_data).encode("utf-8")).hexdigest(),
        "keys": list(sweep.keys),
        "values": [list(a.values) for a in sweep.axes],
        "cases": [{"id": c.case_id, "values": list(c.values)} for c in cases],
        "mission_yaml": sweep.mission_text,
        "created": now_text(),
        "version": __version__,
    }


def read_definition(out_dir: Path | str) -> dict:
    path = Path(out_dir) / DEFINITION
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InvalidInputError(f"{out_dir}: not a sweep folder (no {DEFINITION})") from None
    except (OSError, ValueError) as exc:
        raise InvalidInputError(f"{path}: cannot be read: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT or not isinstance(data.get("cases"), list):
        raise InvalidInputError(f"{path}: not a sweep definition of format {FORMAT}")
    return data


def claim(out_dir: Path, sweep: Sweep, cases: list[Case]) -> dict:
    """Write the definition of ``sweep`` into ``out_dir``, or check that the one there is the same sweep
    (InvalidInputError where it holds another sweep, or is not a sweep folder)."""
    new = definition(sweep, cases)
    if not (out_dir / DEFINITION).exists():
        if out_dir.exists() and any(p.name != LOCK for p in out_dir.iterdir()):
            why = f"exists and is not a sweep folder (no {DEFINITION}); choose another --out"
            raise InvalidInputError(f"{out_dir}: {why}")
        atomic_write_text(out_dir / DEFINITION, json.dumps(new, indent=1) + "\n")
        return new
    old = read_definition(out_dir)
    differs = []
    if old.get("keys") != new["keys"]:
        before, now = ", ".join(old.get("keys") or []), ", ".join(new["keys"])
        differs.append(f"it sweeps {before}, this sweep sets {now}")
    elif canonical_json(old.get("values")) != canonical_json(new["values"]):
        pairs = zip(new["keys"], old["values"], new["values"])
        changed = [k for k, a, b in pairs if canonical_json(a) != canonical_json(b)]
        differs.append(f"the values of {', '.join(changed)} differ")
    if old.get("mission_digest") != new["mission_digest"]:
        differs.append(f"its mission ({old.get('mission')}) differs from {sweep.mission_path}")
    if differs:
        raise InvalidInputError(
            f"{out_dir} holds another sweep: {'; '.join(differs)}. Give another --out, or delete the folder "
            "to start over"
        )
    return old


def record_path(out_dir: Path, case_id: str) -> Path:
    return out_dir / RECORDS / f"{case_id}.json"


def started_path(out_dir: Path, case_id: str) -> Path:
    return out_dir / RECORDS / f"{case_id}.started"


def write_record(out_dir: Path, record: dict) -> None:
    atomic_write_text(record_path(out_dir, record["case"]), json.dumps(record, indent=1) + "\n")


def read_record(out_dir: Path, case_id: str, values: list) -> dict | None:
    """The record of a finished case, or None when the case has to run (no record, an unreadable one, other
    values, or its folder gone)."""
    try:
        record = json.loads(record_path(out_dir, case_id).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or canonical_json(record.get("values")) != canonical_json(values):
        return None
    if record.get("status") != STATUS_ERROR and not (out_dir / str(record.get("folder", ""))).is_dir():
        return None
    return record


@contextlib.contextmanager
def locked(out_dir: Path) -> Iterator[None]:
    """Hold ``out_dir``'s lock file: a second sweep into the same folder is refused while this one runs."""
    out_dir.mkdir(parents=True, exist_ok=True)
    try:
        import fcntl
    except ImportError:  # no advisory locks on this platform
        yield
        return
    with open(out_dir / LOCK, "a+") as fh:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise InvalidInputError(f"{out_dir}: another hyperik sweep is writing into this folder") from None
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def clean_leftovers(out_dir: Path) -> None:
    """Remove what interrupted runs leave: temporary case folders and files, and start markers."""
    places = ((out_dir / CASES, (".*.partial", ".*.old")), (out_dir / RECORDS, (".*.tmp", "*.started")))
    for folder, patterns in places:
        for pattern in patterns:  # nothing matches in a folder that does not exist
            for path in folder.glob(pattern):
                if path.is_dir():
                    shutil.rmtree(path, ignore_errors=True)
                else:
                    path.unlink(missing_ok=True)


@dataclass(frozen=True)
class Row:
    """One case of a sweep folder: ``record`` None when it has not run (or must run again)."""

    case_id: str
    values: tuple
    record: dict | None = field(default=None, repr=False)

    @property
    def status(self) -> str | None:
        return None if self.record is None else self.record.get("status")

    @property
    def success(self) -> bool | None:
        return None if self.record is None else bool(self.record.get("success"))

    @property
    def reason(self) -> str:
        return NOT_RUN if self.record is None else self.record.get("reason") or ""

    def metric(self, name: str) -> float | None:
        value = None if self.record is None else (self.record.get("metrics") or {}).get(name)
        return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


@dataclass(frozen=True)
class SweepResults:
    """A sweep folder read back: its definition (``sweep.json``), keys and one :class:`Row` per case."""

    out_dir: Path
    definition: dict = field(repr=False)
    keys: tuple[str, ...]
    rows: tuple[Row, ...]

    @property
    def mission_name(self) -> str:
        return str(self.definition.get("mission_name", ""))

    def key_values(self, index: int) -> list:
        """The values of key ``index`` in the order the sweep gave them."""
        return list(self.definition["values"][index])


def read_results(out_dir: Path | str) -> SweepResults:
    out_dir = Path(out_dir)
    d = read_definition(out_dir)
    rows = tuple(Row(c["id"], tuple(c["values"]), read_record(out_dir, c["id"], c["values"]))
                 for c in d["cases"])
    return SweepResults(out_dir, d, tuple(d["keys"]), rows)


def write_table(out_dir: Path | str) -> Path:
    """Write ``sweep.csv`` of the sweep folder ``out_dir`` atomically; return its path."""
    results, buf, path = read_results(out_dir), io.StringIO(), Path(out_dir) / TABLE
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["case", *results.keys, "success", "reason", *METRICS])
    for row in results.rows:
        success = "" if row.success is None else ("true" if row.success else "false")
        metrics = ("" if row.metric(m) is None else repr(row.metric(m)) for m in METRICS)
        w.writerow([row.case_id, *map(value_text, row.values), success, row.reason, *metrics])
    atomic_write_text(path, buf.getvalue())
    return path
