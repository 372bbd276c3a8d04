"""Parsing what users type on the command line into numbers; every error names the option."""

from __future__ import annotations

import math

from hyperik.errors import InvalidInputError


def float_list(text: str, option: str, count: int | None = None) -> list[float]:
    """Comma-separated numbers, e.g. ``0.1,0.2,0.3``; ``count`` checks how many."""
    parts = [p.strip() for p in text.split(",")]
    values = []
    for p in parts:
        try:
            v = float(p)
        except ValueError:
            raise InvalidInputError(f"{option}: not a number: {p!r} (in {text!r})") from None
        if not math.isfinite(v):
            raise InvalidInputError(f"{option}: must be finite, got {p!r}")
        values.append(v)
    if count is not None and len(values) != count:
        raise InvalidInputError(f"{option}: expected {count} comma-separated numbers, got {len(values)}")
    return values
