"""Batch IK files: targets in (``x,y,z,kx,ky,kz``), one solution row per target out."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from hyperik.atomic import atomic_write_text
from hyperik.cli.parse import finite_number
from hyperik.errors import InvalidInputError
from hyperik.kinematics.batch import BatchResult
from hyperik.kinematics.parameters import Target

TARGET_COLUMNS = ("x", "y", "z", "kx", "ky", "kz")


def read_targets_csv(path: Path | str) -> list[Target]:
    """Targets from a CSV file with the header ``x,y,z,kx,ky,kz`` (m; directions need not be unit); errors
    name the file, the line and the field."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"{path}: targets file not found")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"{path}: cannot be read: {exc}") from None
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None:
        raise InvalidInputError(f"{path}: the file is empty; expected the header {','.join(TARGET_COLUMNS)}")
    header = [h.strip() for h in header]
    if tuple(header) != TARGET_COLUMNS:
        raise InvalidInputError(f"{path}: line 1: expected the header {','.join(TARGET_COLUMNS)}, got {','.join(header)}")
    targets = []
    for line_no, row in enumerate(reader, start=2):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(TARGET_COLUMNS):
            raise InvalidInputError(f"{path}: line {line_no}: expected 6 values, got {len(row)}")
        values = [finite_number(cell, f"{path}: line {line_no}: {name}") for name, cell in zip(TARGET_COLUMNS, row)]
        try:
            targets.append(Target(np.array(values[:3]), np.array(values[3:])))
        except InvalidInputError as exc:
            raise InvalidInputError(f"{path}: line {line_no}: {exc}") from None
    if not targets:
        raise InvalidInputError(f"{path}: no target rows after the header")
    return targets


def solutions_csv_text(batch: BatchResult, dof: int) -> str:
    """The solutions table (joint and error cells empty for a failed target).  ``batch_time_per_target_s``
    is the batch's wall time over its targets in every row: they are solved together, none has a time of its
    own."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(
        ["index", "success", *[f"q{i + 1}" for i in range(dof)], "position_error_m", "direction_error_rad",
         "reason", "attempts", "batch_time_per_target_s"]
    )
    per_target = f"{batch.wall_time_s / max(len(batch), 1):.6g}"
    for i, r in enumerate(batch.results):
        q = [repr(float(x)) for x in r.q_rad] if (r.success and r.q_rad is not None) else [""] * dof
        errs = [repr(r.position_error_m), repr(r.direction_error_rad)] if r.success else ["", ""]
        w.writerow([i, "true" if r.success else "false", *q, *errs, r.reason or "", r.attempts, per_target])
    return buf.getvalue()


def write_solutions_csv(path: Path | str, batch: BatchResult, dof: int) -> None:
    atomic_write_text(path, solutions_csv_text(batch, dof))
