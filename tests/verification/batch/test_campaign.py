"""Tests of campaigns on the local engine: results by seed only, resume, crashes, exit codes."""

from __future__ import annotations

import dataclasses
import json

import pytest

from ctc.errors import InputFileError, PlanningError
from ctc.planners.base import PlanStatus
from tests.helpers.cli import run_ctc
from tests.verification.batch.conftest import SMALL, deterministic_records
from verification.batch import runner
from verification.batch.campaign import run_campaign
from verification.batch.local_pool import LocalEngine
from verification.batch.tasks import CampaignTask, task_seed


def _args(out, *extra: str) -> list[str]:
    return ["campaign", "--tasks", str(SMALL.tasks), "--seed", str(SMALL.seed),
            "--waypoints-max", "3", "--near-limits", "0.5", "--out", str(out), *extra]


def test_reference_campaign_plans_every_task_within_limits(small_campaign):
    """Six tasks, some near the limits: none is refused (their waypoints are inside the
    range), each passes exact verification with a lower bound no longer than its
    duration."""
    assert len(small_campaign) == SMALL.tasks
    assert {r["index"] for r in small_campaign.values()} == set(range(SMALL.tasks))
    for record in small_campaign.values():
        if record["status"] == "refused":
            assert record["reason"] and record["duration_s"] is None, record
            continue
        assert record["status"] == "planned" and record["verdict"] == "pass", record
        assert record["lower_bound_s"] <= record["duration_s"] * (1 + 1e-9)
        assert record["worst_violation"] is None
    assert any(r["near_limits"] for r in small_campaign.values())
    assert not any(r["status"] == "refused" for r in small_campaign.values())


def test_a_refused_task_is_recorded_with_its_reason_and_no_duration():
    """A planner's PlanningError becomes a refused record carrying the planner's message,
    no duration and no verdict (counted, not a crash)."""
    task_runner = runner.TaskRunner(SMALL)

    def refuse(problem):
        raise PlanningError("the limits cannot be met along the path", planner="improved",
                            status=PlanStatus.INFEASIBLE)

    task_runner.planner.plan = refuse  # type: ignore[method-assign]
    record = task_runner.run(CampaignTask(0, task_seed(SMALL.seed, 0))).to_dict()
    assert record["status"] == "refused"
    assert "the limits cannot be met along the path" in record["reason"]
    assert record["duration_s"] is None and record["verdict"] is None


def _planned_line(records: dict[int, dict]) -> str:
    refused = sum(r["status"] == "refused" for r in records.values())
    return f"planned {len(records) - refused}, refused {refused}, crashed 0, violations 0"


def test_two_local_jobs_give_the_same_records_as_one(small_campaign, tmp_path, capsys):
    """ctc campaign --jobs 2 writes, seed for seed, the records one job wrote (timing aside)
    and exits 0 with a summary."""
    out = tmp_path / "two.jsonl"
    code, stdout, stderr = run_ctc(*_args(out, "--jobs", "2"), capsys=capsys)
    assert code == 0, stderr
    assert deterministic_records(out) == small_campaign
    assert _planned_line(small_campaign) in stdout
    assert "campaign: 6/6 tasks" in stderr


def test_resume_after_a_kill_mid_line_finishes_without_duplicates(small_campaign, tmp_path,
                                                                    capsys):
    """A file cut inside its third line is finished by --resume: the partial line is
    dropped and redone, the whole ones kept, every seed once, records as a fresh run's."""
    out = tmp_path / "cut.jsonl"
    whole = [json.dumps({**r, "solve_time_s": 0.0}) + "\n" for r in small_campaign.values()]
    out.write_text("".join(whole[:2]) + whole[2][:40])
    code, stdout, stderr = run_ctc(*_args(out, "--resume"), capsys=capsys)
    assert code == 0, stderr
    assert "dropped a partial last line" in stderr
    assert "this run: 4 tasks" in stdout
    assert deterministic_records(out) == small_campaign
    code, stdout, _ = run_ctc(*_args(out, "--resume"), capsys=capsys)
    assert code == 0 and "this run: 0 tasks" in stdout
    assert len(out.read_text().splitlines()) == SMALL.tasks


def test_a_crashing_task_is_recorded_and_fails_the_campaign(tmp_path, monkeypatch, capsys):
    """An exception inside the planner becomes a 'crashed' line with the error; the other
    tasks still run and the campaign exits 1."""
    bad_seed = task_seed(SMALL.seed, 1)
    real = runner.TaskRunner.run

    def flaky(self, task):
        if task.seed != bad_seed:
            return real(self, task)
        planner = self.planner
        self.planner = _Exploding()
        try:
            return real(self, task)
        finally:
            self.planner = planner

    monkeypatch.setattr(runner.TaskRunner, "run", flaky)
    out = tmp_path / "crash.jsonl"
    code, stdout, _ = run_ctc(*_args(out), capsys=capsys)
    monkeypatch.undo()
    records = deterministic_records(out)
    assert code == 1
    assert records[bad_seed]["status"] == "crashed"
    assert records[bad_seed]["reason"] == "RuntimeError: solver exploded"
    assert sum(r["status"] != "crashed" for r in records.values()) == SMALL.tasks - 1
    assert "crashed 1" in stdout and stdout.splitlines()[-2].startswith("FAIL")


class _Exploding:
    def plan(self, problem):
        raise RuntimeError("solver exploded")


def test_a_plan_that_breaks_a_limit_fails_the_campaign(tmp_path, monkeypatch, capsys):
    """A trajectory verified against halved speed limits breaks them: verdict 'fail', the
    worst violation recorded, exit 1."""
    real_verify = runner.verify

    def strict(trajectory, spec, **kwargs):
        halved = dataclasses.replace(spec, velocity_max_rad_s=0.5 * spec.velocity_max_rad_s)
        return real_verify(trajectory, halved, **kwargs)

    monkeypatch.setattr(runner, "verify", strict)
    out = tmp_path / "fast.jsonl"
    code, stdout, _ = run_ctc("campaign", "--tasks", "2", "--spec", "table2",
                              "--waypoints-max", "2", "--out", str(out), capsys=capsys)
    records = deterministic_records(out)
    assert code == 1
    for record in records.values():
        assert record["verdict"] == "fail" and record["worst_margin"] < 0.0
        assert record["worst_violation"]["check"] == "velocity"
    assert "violations 2" in stdout


def test_relative_tolerance_reaches_the_verification_and_names_the_campaign(
        small_campaign, tmp_path, monkeypatch):
    """--tolerance-rel X: each plan (the same plans) is verified against a spec whose
    relative tolerance is X, margins never shrink, and X is in the campaign's identity (a
    resume with another tolerance is refused)."""
    seen = []
    real = runner.verify

    def spy(trajectory, spec, **kwargs):
        seen.append(spec.tolerance.relative)
        return real(trajectory, spec, **kwargs)

    monkeypatch.setattr(runner, "verify", spy)
    out = tmp_path / "loose.jsonl"
    loose = dataclasses.replace(SMALL, tasks=2, tolerance_rel=0.25)
    with LocalEngine(1) as engine:
        run_campaign(loose, out, engine)
    assert seen == [0.25, 0.25]
    records = deterministic_records(out)
    assert records.keys() <= small_campaign.keys()
    for seed, record in records.items():
        strict = small_campaign[seed]
        assert record["campaign"] == {**strict["campaign"], "tolerance_rel": 0.25}
        assert record["duration_s"] == strict["duration_s"]
        assert record["worst_margin"] >= strict["worst_margin"]
    with LocalEngine(1) as engine, pytest.raises(InputFileError, match="other settings"):
        run_campaign(dataclasses.replace(loose, tolerance_rel=None), out, engine, resume=True)


@pytest.mark.parametrize("extra, said", [
    (["--near-limits", "1.5"], "--near-limits"),
    (["--jobs", "0"], "--jobs"),
    (["--engine", "dask"], "--engine"),
    (["--waypoints-min", "5", "--waypoints-max", "3"], "waypoints_max"),
    (["--spec", "nosuch"], "nosuch"),
    (["--address", "auto"], "--address"),
    (["--tolerance-rel", "1"], "--tolerance-rel"),
])
def test_bad_flags_exit_2_with_one_line(tmp_path, capsys, extra, said):
    """Bad flags or settings: exit 2, one line on stderr naming what is wrong, no file."""
    out = tmp_path / "c.jsonl"
    code, _, stderr = run_ctc("campaign", "--tasks", "2", "--out", str(out), *extra,
                              capsys=capsys)
    assert code == 2 and said in stderr and len(stderr.strip().splitlines()) == 1, stderr
    assert not out.exists()


def test_existing_file_needs_resume_and_the_same_settings(small_campaign, tmp_path):
    """Without --resume an existing file is refused; with it, a file of another campaign
    (other seed) is refused, naming the row."""
    out = tmp_path / "c.jsonl"
    out.write_text("".join(json.dumps({**r, "solve_time_s": 0.0}) + "\n"
                           for r in small_campaign.values()))
    with LocalEngine(1) as engine:
        with pytest.raises(InputFileError, match="--resume"):
            run_campaign(SMALL, out, engine)
        with pytest.raises(InputFileError, match=r"row 1.*other settings"):
            run_campaign(dataclasses.replace(SMALL, seed=12), out, engine, resume=True)


@pytest.mark.slow
def test_nine_thousand_task_campaign_on_two_workers(tmp_path, capsys):
    """9,000 seeded random tasks on two local workers, a third of them near the range ends
    (the jerk-limited 1,000 of the 10,000 are in the improved planner's tests): no plan
    breaks a limit, none crashes, none is refused."""
    out = tmp_path / "nine_thousand.jsonl"
    code, stdout, stderr = run_ctc("campaign", "--tasks", "9000", "--seed", "10000",
                                   "--near-limits", "0.3333", "--jobs", "2", "--out", str(out),
                                   capsys=capsys)
    print(stdout)
    assert code == 0, stdout + stderr[-2000:]
    records = deterministic_records(out)
    assert len(records) == 9000
    assert sum(r["status"] == "refused" for r in records.values()) == 0, stdout
