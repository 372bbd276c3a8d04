"""The whole check of a parsed mission: every key on its own (:mod:`hyperik.mission.schema`), then the rules
that relate several (:mod:`hyperik.mission.rules`); every problem found, each with its key path."""

from __future__ import annotations

from pathlib import Path

from pydantic import ValidationError

from hyperik.mission.messages import MISSING, UNKNOWN, Problem, describe, meant_path
from hyperik.mission.rules import cross_check
from hyperik.mission.schema import MissionSchema


def validate(data: dict, base_dir: Path) -> tuple[MissionSchema | None, list[Problem]]:
    """The validated schema of the parsed mission ``data`` and no problems, or None and every problem found;
    relative mesh paths are resolved against ``base_dir``."""
    try:
        schema = MissionSchema.model_validate(data, context={"base_dir": str(base_dir)})
    except ValidationError as exc:
        problems = [describe(err, MissionSchema) for err in exc.errors()]
        # A misspelt required key shows as unknown; its "missing" twin adds nothing to "did you mean".
        meant = {meant_path(msg, path) for path, msg in problems if msg.startswith(UNKNOWN)}
        return None, [(p, m) for p, m in problems if not (m == MISSING and p in meant)]
    problems = cross_check(schema)
    return (None, problems) if problems else (schema, [])
