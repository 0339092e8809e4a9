"""Running a campaign: every task planned and verified on an engine, one line each.

Lines are appended to the output as tasks complete, each whole and flushed. A resumed
campaign first drops a partial last line (a kill mid-write), checks that the file holds a
campaign with the same settings, and skips every seed already in it, so nothing is
redone or written twice.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ctc.errors import InputFileError
from verification.batch.engine import Engine
from verification.batch.records import append_record, iter_records, repair_tail
from verification.batch.runner import CampaignWork
from verification.batch.summary import CampaignTally
from verification.batch.tasks import CampaignSettings, campaign_tasks

# progress(tasks done in this run, tasks to do in this run, the tally so far)
Progress = Callable[[int, int, CampaignTally], None]


@dataclass(frozen=True)
class CampaignOutcome:
    """What a run did: the tally over the whole file, how many tasks this run planned,
    the workers' start-up time and the time after it [s], and whether a partial line
    was dropped."""

    tally: CampaignTally
    ran: int
    start_up_s: float
    elapsed_s: float
    dropped_partial_line: bool

    @property
    def tasks_per_s(self) -> float:
        return self.ran / self.elapsed_s if self.elapsed_s > 0.0 else float("nan")


def _previous(settings: CampaignSettings, out: Path) -> tuple[CampaignTally, set[int]]:
    """The tally and seeds of the records already in ``out`` (same settings required)."""
    tally, seeds = CampaignTally(), set()
    identity = settings.identity()
    for row, record in enumerate(iter_records(out), start=1):
        if record.get("campaign") != identity:
            raise InputFileError(f"holds a campaign with other settings ({record.get('campaign')}"
                                 f"), not {identity}", path=str(out), row=row)
        if record["seed"] in seeds:
            raise InputFileError(f"seed {record['seed']} appears twice", path=str(out), row=row)
        seeds.add(int(record["seed"]))
        tally.add(record)
    return tally, seeds


def run_campaign(settings: CampaignSettings, out: str | Path, engine: Engine, *,
                 resume: bool = False, progress: Progress | None = None) -> CampaignOutcome:
    """Plan and verify the campaign's tasks on ``engine``, appending to ``out``.

    Without ``resume`` the file must not exist yet; with it, the tasks already in the
    file are kept and skipped.
    """
    out = Path(out)
    dropped = False
    if out.exists() and not resume:
        raise InputFileError("exists: pass --resume to finish that campaign, or choose "
                             "another file", path=str(out))
    if resume and out.exists():
        dropped = repair_tail(out)
        tally, done = _previous(settings, out)
    else:
        tally, done = CampaignTally(), set()
    todo = sum(1 for _ in campaign_tasks(settings, frozenset(done)))
    start_up_s = engine.start(CampaignWork(settings))
    begin = time.perf_counter()
    ran = 0
    with open(out, "a", encoding="utf-8") as stream:
        for record in engine.results(campaign_tasks(settings, frozenset(done))):
            append_record(stream, record)
            tally.add(record.to_dict())
            ran += 1
            if progress is not None:
                progress(ran, todo, tally)
    return CampaignOutcome(tally, ran, start_up_s, time.perf_counter() - begin, dropped)
