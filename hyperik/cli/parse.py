"""Parsing what users type on the command line into numbers; every error names the option."""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator, Mapping

from hyperik.errors import InvalidInputError


def finite_number(text: str, where: str) -> float:
    """The finite number ``text`` reads as, or an error that names ``where`` it was."""
    try:
        value = float(text)
    except ValueError:
        raise InvalidInputError(f"{where}: not a number: {text.strip()!r}") from None
    if not math.isfinite(value):
        raise InvalidInputError(f"{where}: must be finite, got {text.strip()!r}")
    return value


def float_list(text: str, option: str, count: int | None = None) -> list[float]:
    """Comma-separated numbers, e.g. ``0.1,0.2,0.3``; ``count`` checks how many."""
    values = [finite_number(p, option) for p in text.split(",")]
    if count is not None and len(values) != count:
        raise InvalidInputError(f"{option}: expected {count} comma-separated numbers, got {len(values)}")
    return values


@contextlib.contextmanager
def options_named(options: Mapping[str, str]) -> Iterator[None]:
    """Inside, a library error that names a field of ``options`` (``link_length_m: must be ...``) names its
    option instead (``--link-length: must be ...``)."""
    try:
        yield
    except InvalidInputError as exc:
        field, colon, problem = str(exc).partition(": ")
        if colon and field in options:
            raise InvalidInputError(f"{options[field]}: {problem}") from None
        raise
