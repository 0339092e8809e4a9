"""Tests of the local engine on a tiny work: every item answered once, a dying worker's
item reported lost and the rest finished on a new pool."""

from __future__ import annotations

import os

from tests.helpers.batch_work import KILLER, PidWork, SquareWork
from verification.batch.engine import IN_FLIGHT_PER_WORKER
from verification.batch.local_pool import LocalEngine


def test_two_workers_answer_every_item_once():
    """Twenty items on two spawned workers: each answered once, by two distinct processes."""
    with LocalEngine(2) as engine:
        engine.start(SquareWork())
        results = sorted(engine.results(range(20)))
        assert len(set(engine.worker_pids())) == 2
    assert results == [(i, i * i) for i in range(20)]


def test_items_run_in_the_workers_each_built_once():
    """Thirty items on two workers: all run in the two started worker processes (not in
    this one), each of which built its state exactly once."""
    with LocalEngine(2) as engine:
        engine.start(PidWork())
        results = list(engine.results(range(30)))
        workers = set(engine.worker_pids())
    assert sorted(item for item, _, _ in results) == list(range(30))
    pids = {pid for _, pid, _ in results}
    assert pids <= workers and os.getpid() not in pids
    assert {builds for _, _, builds in results} == {1}


def test_a_dying_worker_loses_its_item_not_the_batch():
    """A worker that exits mid-item: that item comes back as lost, every other item is
    answered (some on a fresh pool), none twice."""
    items = [*range(6), KILLER, *range(6, 12)]
    with LocalEngine(2) as engine:
        engine.start(SquareWork())
        results = list(engine.results(items))
    by_item: dict[int, object] = {}
    for item, value in results:
        assert item not in by_item, f"item {item} answered twice"
        by_item[item] = value
    assert set(by_item) == set(items)
    assert isinstance(by_item[KILLER], str) and by_item[KILLER].startswith("lost:")
    answered = [i for i in items if i != KILLER and by_item[i] == i * i]
    lost = [i for i in items if i != KILLER and by_item[i] != i * i]
    assert all(isinstance(by_item[i], str) for i in lost)
    # at most the other items in flight with it when the pool broke are lost
    assert len(lost) <= IN_FLIGHT_PER_WORKER * 2 - 1
    assert len(answered) + len(lost) == len(items) - 1
