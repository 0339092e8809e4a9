"""The parts of ``ctc bench`` a run can be limited to (``ctc bench --only``).

Kept apart from the bench's configuration so that the command line lists the names
without loading the planners.
"""

from __future__ import annotations

from enum import Enum

from ctc.errors import ConfigError


class BenchSection(Enum):
    """One part of ``ctc bench``, named as ``--only`` takes it."""

    TABLE1 = "table1"
    RANDOM_TASKS = "random-tasks"
    SINGLE_MOVES = "single-moves"
    WAYPOINT_SCALING = "waypoint-scaling"
    GRID_SCALING = "grid-scaling"
    VERIFY_SPEED = "verify-speed"
    CAMPAIGN = "campaign"
    VERIFY_BATCH = "verify-batch"


ALL_SECTIONS = frozenset(BenchSection)
SECTION_NAMES = tuple(s.value for s in BenchSection)


def parse_sections(text: str) -> frozenset[BenchSection]:
    """The sections named in ``text`` (comma-separated :class:`BenchSection` values)."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in SECTION_NAMES]
    if unknown or not names:
        raise ConfigError("BenchConfig", "sections", text,
                          "comma-separated names among " + ", ".join(SECTION_NAMES))
    return frozenset(BenchSection(n) for n in names)


__all__ = ["ALL_SECTIONS", "SECTION_NAMES", "BenchSection", "parse_sections"]
