"""The Ray engine: long-lived actors, each holding its worker (planner) for the whole batch.

``ray.init(address=...)`` joins a running cluster (``auto``, ``ray://host:10001``); with
no address a local cluster of ``jobs`` CPUs is started for the batch and stopped after it.
When Ray is already initialised in this process (a test's fixture, a notebook) it is used
as it is and left running. Ray is imported on first use: it is an optional extra
(``pip install 'ctc-toolkit[ray]'``). An actor that dies (a lost node) has its item
reported through ``work.lost`` and is replaced.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Iterable, Iterator
from typing import Any

from verification.batch.engine import IN_FLIGHT_PER_WORKER, Engine, Work
from verification.errors import VerificationError

# A local cluster's object store [bytes]: results are small, so a small store suffices
# and leaves the machine's memory to the workers.
LOCAL_OBJECT_STORE_BYTES = 100 * 1024 * 1024


class _WorkerActor:
    """A Ray actor's body: builds the worker once and runs items on it."""

    def __init__(self, work: Work) -> None:
        self.worker = work.build()

    def ready(self) -> bool:
        return True

    def pid(self) -> int:
        import os

        return os.getpid()

    def run(self, item: Any) -> Any:
        return self.worker.run(item)


def import_ray() -> Any:
    """The ``ray`` module, or an error that says how to install it."""
    try:
        return importlib.import_module("ray")
    except ImportError:
        raise VerificationError("the ray engine needs Ray: pip install 'ctc-toolkit[ray]'",
                                name="engine", value="ray") from None


class RayEngine(Engine):
    """``jobs`` actors on a Ray cluster (``address``) or on a local one."""

    def __init__(self, jobs: int, address: str | None = None) -> None:
        super().__init__(jobs)
        self.address = address
        self._ray: Any = None
        self._owns_ray = False
        self._work: Work | None = None
        self._actor_class: Any = None
        self._actors: list[Any] = []

    def start(self, work: Work) -> float:
        begin = time.perf_counter()
        ray = self._ray = import_ray()
        if not ray.is_initialized():
            if self.address is None:
                ray.init(num_cpus=self.jobs, include_dashboard=False, log_to_driver=False,
                         object_store_memory=LOCAL_OBJECT_STORE_BYTES)
            else:
                ray.init(address=self.address, log_to_driver=False)
            self._owns_ray = True
        self._work = work
        self._actor_class = ray.remote(num_cpus=1)(_WorkerActor)
        self._actors = [self._actor_class.remote(work) for _ in range(self.jobs)]
        ray.get([actor.ready.remote() for actor in self._actors])
        return time.perf_counter() - begin

    def results(self, items: Iterable[Any]) -> Iterator[Any]:
        if self._work is None:
            raise VerificationError("RayEngine.results before start()", name="engine")
        ray, work = self._ray, self._work
        source = iter(items)
        pending: dict[Any, tuple[int, Any, Any]] = {}  # object ref -> (slot, actor, item)
        load = [0] * len(self._actors)
        exhausted = False
        while True:
            while not exhausted and min(load) < IN_FLIGHT_PER_WORKER:
                item = next(source, _END)
                if item is _END:
                    exhausted = True
                    break
                slot = load.index(min(load))
                actor = self._actors[slot]
                pending[actor.run.remote(item)] = (slot, actor, item)
                load[slot] += 1
            if not pending:
                return
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                slot, actor, item = pending.pop(ref)
                load[slot] -= 1
                try:
                    yield ray.get(ref)
                except ray.exceptions.RayActorError as exc:
                    yield work.lost(item, f"Ray actor died ({type(exc).__name__})")
                    if self._actors[slot] is actor:  # replace it once, not per lost item
                        self._actors[slot] = self._actor_class.remote(work)

    def worker_pids(self) -> tuple[int, ...]:
        """The actors' process ids (on their own nodes)."""
        return tuple(self._ray.get([actor.pid.remote() for actor in self._actors]))

    def round_trip_s(self, count: int) -> float:
        """The median round trip [s] of ``count`` empty calls to the first actor (Ray's
        own per-call overhead, nothing planned)."""
        import statistics

        times = []
        for _ in range(count):
            begin = time.perf_counter()
            self._ray.get(self._actors[0].ready.remote())
            times.append(time.perf_counter() - begin)
        return statistics.median(times)

    def close(self) -> None:
        if self._ray is None:
            return
        for actor in self._actors:
            self._ray.kill(actor)
        self._actors = []
        if self._owns_ray:
            self._ray.shutdown()
            self._owns_ray = False


_END = object()
