"""Engines: how a batch's items are spread over workers, each holding its own state.

A batch is described by its *work*, a picklable, hashable frozen record with

* ``build()``: the worker state (a planner, a spec ...) with a ``run(item)`` method, built
  once per worker;
* ``lost(item, reason)``: the result to report for an item whose worker died.

An :class:`Engine` starts its workers (:meth:`Engine.start`, which returns the start-up
time so throughput can be measured without it), then :meth:`Engine.results` runs every
item and yields the results as they complete (not in item order: callers that need an
order carry an index in the item). At most a few items per worker are in flight, so a
campaign of any length keeps memory flat.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterable, Iterator
from enum import Enum
from functools import cache
from typing import Any, Protocol


class Worker(Protocol):
    """A worker's state: runs one item at a time."""

    def run(self, item: Any) -> Any: ...


class Work(Protocol):
    """What a batch's workers are built from (picklable and hashable)."""

    def build(self) -> Worker: ...

    def lost(self, item: Any, reason: str) -> Any: ...

    def __hash__(self) -> int: ...


class EngineKind(Enum):
    """Where the workers run: local processes or a Ray cluster."""

    LOCAL = "local"
    RAY = "ray"


# Items in flight per worker: one running, one queued behind it so the worker never idles.
IN_FLIGHT_PER_WORKER = 2


@cache
def worker_for(work: Work) -> Worker:
    """The worker state of ``work`` in this process, built on first use, then reused."""
    return work.build()


def run_item(work: Work, item: Any) -> Any:
    """Run ``item`` on this process's worker for ``work`` (what a pool's task calls)."""
    return worker_for(work).run(item)


class Engine(ABC):
    """Runs a batch's items on ``jobs`` workers."""

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs

    @abstractmethod
    def start(self, work: Work) -> float:
        """Start the workers and build their state; the wall time it took [s]."""

    @abstractmethod
    def results(self, items: Iterable[Any]) -> Iterator[Any]:
        """Run every item; yield each result as it completes."""

    @abstractmethod
    def close(self) -> None:
        """Stop the workers."""

    def worker_pids(self) -> tuple[int, ...]:
        """The process ids of the started workers (empty when not known), for the bench's
        CPU accounting."""
        return ()

    def stop_now(self) -> None:
        """Stop the workers without waiting for the items they run (Ctrl-C)."""
        self.close()

    def __enter__(self) -> Engine:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, *exc: object) -> None:
        if exc_type is not None and issubclass(exc_type, KeyboardInterrupt):
            self.stop_now()
        else:
            self.close()


def make_engine(kind: EngineKind, jobs: int, address: str | None = None) -> Engine:
    """The engine of ``kind`` with ``jobs`` workers (Ray: on the cluster at ``address``,
    or a local one when None)."""
    if kind is EngineKind.RAY:
        from verification.batch.ray_actors import RayEngine

        return RayEngine(jobs, address)
    from verification.batch.local_pool import LocalEngine

    return LocalEngine(jobs)
