"""The sweep folder on disk, and the record that makes a sweep resumable.

Layout of a sweep folder ``DIR``::

    DIR/sweep.json              the definition: mission, keys, values, case ids (written before any case)
    DIR/cases/<case id>/        the plan folder of a case (``write_plan``); ``<case id>.failed`` if it failed
    DIR/records/<case id>.json  the record of a finished case, written atomically after its folder
    DIR/sweep.csv, DIR/sweep.html, DIR/plots/*.png    the table, the page and the plots

A case is done only when its record exists, names the same values and (unless the case raised) its folder
exists; anything else the next run redoes.  A run with other keys, values or mission is refused.
"""

from __future__ import annotations

import contextlib
import json
import shutil
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path

from hyperik import __version__
from hyperik.atomic import atomic_write_text
from hyperik.errors import InvalidInputError
from hyperik.sweep.spec import Case, Sweep, canonical_json

DEFINITION = "sweep.json"
CASES = "cases"
RECORDS = "records"
LOCK = ".sweep.lock"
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
        "mission_digest": sweep.mission_digest(),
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


def clean_leftovers(out_dir: Path) -> list[Path]:
    """Remove what interrupted runs leave: temporary case folders and files, and start markers."""
    removed = []
    places = ((out_dir / CASES, (".*.partial", ".*.old")), (out_dir / RECORDS, (".*.tmp", "*.started")))
    for folder, patterns in places:
        for pattern in patterns:  # nothing matches in a folder that does not exist
            for path in folder.glob(pattern):
                if path.is_dir():
                    shutil.rmtree(path, ignore_errors=True)
                else:
                    path.unlink(missing_ok=True)
                removed.append(path)
    return removed
