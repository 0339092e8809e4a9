"""A tiny batch work for engine tests: squares numbers; item -1 kills its worker process."""

from __future__ import annotations

import os
from dataclasses import dataclass

KILLER = -1


class Squarer:
    def run(self, item: int) -> tuple[int, int]:
        if item == KILLER:
            os._exit(3)  # the worker process dies without answering
        return item, item * item


@dataclass(frozen=True)
class SquareWork:
    def build(self) -> Squarer:
        return Squarer()

    def lost(self, item: int, reason: str) -> tuple[int, str]:
        return item, f"lost: {reason}"


class _Builds:
    """How many worker states this process built (one per process is the contract)."""

    count = 0


class PidReporter:
    def __init__(self) -> None:
        _Builds.count += 1

    def run(self, item: int) -> tuple[int, int, int]:
        return item, os.getpid(), _Builds.count


@dataclass(frozen=True)
class PidWork:
    """Each item answered with the process that ran it and how often it built its state."""

    def build(self) -> PidReporter:
        return PidReporter()

    def lost(self, item: int, reason: str) -> tuple[int, int, int]:
        return item, -1, -1
