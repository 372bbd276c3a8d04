"""``sweep.csv``: one row per case, from the sweep folder's definition and records: ``case``, one column per
swept key (values as YAML flow text), ``success`` (empty for a case not run), ``reason`` (``error: ...`` for a
case that raised, ``not run``) and the metrics of :data:`hyperik.sweep.record.METRICS` (empty where none).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path

from hyperik.atomic import atomic_write_text
from hyperik.sweep import record as rec
from hyperik.sweep.spec import value_text

TABLE = "sweep.csv"
NOT_RUN = "not run"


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
    definition = rec.read_definition(out_dir)
    rows = tuple(
        Row(c["id"], tuple(c["values"]), rec.read_record(out_dir, c["id"], c["values"]))
        for c in definition["cases"]
    )
    return SweepResults(out_dir, definition, tuple(definition["keys"]), rows)


def _number_cell(value: float | None) -> str:
    return "" if value is None else repr(float(value))


def table_text(results: SweepResults) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["case", *results.keys, "success", "reason", *rec.METRICS])
    for row in results.rows:
        success = "" if row.success is None else ("true" if row.success else "false")
        w.writerow([row.case_id, *(value_text(v) for v in row.values), success, row.reason,
                    *(_number_cell(row.metric(m)) for m in rec.METRICS)])
    return buf.getvalue()


def write_table(out_dir: Path | str) -> Path:
    """Write ``sweep.csv`` of the sweep folder ``out_dir`` atomically; return its path."""
    path = Path(out_dir) / TABLE
    atomic_write_text(path, table_text(read_results(out_dir)))
    return path
