"""The local engine: a pool of ``spawn`` processes, each building its worker once.

Drake is not fork-safe once initialised, so workers are spawned (a fresh interpreter each)
and build their state in the pool's initializer. One job runs in this process: no pool to
start, and the same worker code. A worker process that dies (killed, out of memory) breaks
the pool: the items whose results failed with it are reported through ``work.lost`` and a
new pool takes over the ones still in flight and the rest.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
from collections.abc import Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from verification.batch.engine import IN_FLIGHT_PER_WORKER, Engine, Work, run_item, worker_for
from verification.errors import VerificationError

# How long to wait for every worker to answer after start-up [s] (Drake's import and the
# planners' compilation take a few seconds each on a loaded machine).
START_TIMEOUT_S = 600.0
# How long to wait for a terminated worker to exit [s].
STOP_TIMEOUT_S = 10.0


def _build_worker(work: Work) -> None:
    """A pool process's initializer: build its worker state once. Ctrl-C reaches the
    whole process group; only the parent acts on it (it stops the workers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    worker_for(work)


def _ready(work: Work) -> int:
    """A worker's answer once its state is built: its process id."""
    worker_for(work)
    time.sleep(0.05)  # hold the worker briefly, so each start-up probe reaches another one
    return os.getpid()


class LocalEngine(Engine):
    """``jobs`` local processes (one job: this process)."""

    def __init__(self, jobs: int) -> None:
        super().__init__(jobs)
        self._work: Work | None = None
        self._pool: ProcessPoolExecutor | None = None
        self._pids: tuple[int, ...] = ()

    def start(self, work: Work) -> float:
        begin = time.perf_counter()
        self._work = work
        if self.jobs == 1:
            worker_for(work)
            self._pids = (os.getpid(),)
        else:
            self._pool = self._new_pool(work)
            self._await_workers(self._pool, work)
        return time.perf_counter() - begin

    def _new_pool(self, work: Work) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(self.jobs, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_build_worker, initargs=(work,))

    def _await_workers(self, pool: ProcessPoolExecutor, work: Work) -> None:
        """Return once every worker process has built its state."""
        seen: set[int] = set()
        deadline = time.monotonic() + START_TIMEOUT_S
        while len(seen) < self.jobs and time.monotonic() < deadline:
            probes = [pool.submit(_ready, work) for _ in range(self.jobs)]
            seen.update(p.result() for p in probes)
        self._pids = tuple(sorted(seen))

    def worker_pids(self) -> tuple[int, ...]:
        return self._pids

    def results(self, items: Iterable[Any]) -> Iterator[Any]:
        if self._work is None:
            raise VerificationError("LocalEngine.results before start()", name="engine")
        work = self._work
        if self._pool is None:
            for item in items:
                yield run_item(work, item)
            return
        pending: dict[Future, Any] = {}
        source = iter(items)
        exhausted = False
        while True:
            while not exhausted and len(pending) < IN_FLIGHT_PER_WORKER * self.jobs:
                item = next(source, _END)
                if item is _END:
                    exhausted = True
                    break
                pending[self._pool.submit(run_item, work, item)] = item
            if not pending:
                return
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            broken = False
            for future in done:
                item = pending.pop(future)
                try:
                    yield future.result()
                except BrokenProcessPool as exc:
                    broken = True
                    yield work.lost(item, str(exc) or "a worker process died")
                except Exception as exc:  # e.g. a result that cannot be sent back
                    yield work.lost(item, f"{type(exc).__name__}: {exc}")
            if broken:
                self._replace_pool(work, pending)

    def _replace_pool(self, work: Work, pending: dict[Future, Any]) -> None:
        """After a worker died: a new pool, and the items still in flight resubmitted to it
        (those whose futures already failed were reported lost)."""
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool = self._new_pool(work)
        items = list(pending.values())
        pending.clear()
        for item in items:
            pending[self._pool.submit(run_item, work, item)] = item

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def stop_now(self) -> None:
        """Cancel the queued items and terminate the worker processes (their running items
        are dropped: a campaign's file holds only finished ones, ``--resume`` redoes them)."""
        if self._pool is None:
            return
        # the executor's own process table (Python 3.14 adds terminate_workers() for this)
        processes = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()
        for process in processes:
            process.join(STOP_TIMEOUT_S)
        self._pool = None


_END = object()
