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
