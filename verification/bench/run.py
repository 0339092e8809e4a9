"""``ctc bench``: planning speed, optimality and scaling of every planner, in one run.

Everything is measured in one process, one run, so that ratios between planners (and
against the peers, :mod:`verification.bench.peers`) hold on a shared, noisy machine:

0. **Kernel warm-up** (:func:`ctc.warmup.warm_up`): every compiled kernel is compiled or
   loaded from numba's disk cache first, its time reported apart from the planning times.
1. **Planning time** (:mod:`verification.bench.timing`): one warm-up, then timed calls
   interleaved round-robin across the planners; median and p99.
2. **Optimality** (:mod:`verification.bench.records`): the duration, its ratio to the
   kinematic lower bound and to the best verified plan on the problem.
3. **Problems** (:mod:`verification.bench.problems`): Table 1 under every shipped spec plus
   its kinematic-only and jerk-limited variants, fixed-seed random tasks, and fixed-seed
   rest-to-rest single moves, where ruckig is the online reference.
4. **Scaling** (:mod:`verification.bench.sweeps`): planning time as the waypoints and the
   grid grow, and the fitted exponent.
5. **Verification speed** (:mod:`verification.bench.verify_speed`).
6. **Campaign throughput** (:mod:`verification.bench.campaign_speed`): one campaign on 1
   and 2 local workers and on 2 Ray actors, start-up apart.
7. **Batch verification** (:mod:`verification.bench.verify_batch_speed`): a fleet's RTDE
   logs verified on 1 and 2 local workers, start-up apart.

The environment (:mod:`verification.bench.environment`; the load average at the start of
every section and at the end) is recorded with the figures. Nothing here asserts on time;
the performance targets (:mod:`verification.bench.targets`) are reported as met or not.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from ctc.warmup import warm_up
from verification.bench.campaign_speed import CampaignSpeed, campaign_speed
from verification.bench.config import BenchConfig, BenchSection
from verification.bench.environment import Environment, environment, package_version
from verification.bench.problems import ProblemGroup, random_tasks, single_moves, table1_problems
from verification.bench.records import PlannerRun, ProblemRecord, to_jsonable_dict
from verification.bench.session import BenchSession, run_problem
from verification.bench.sweeps import ScalingSeries, grid_sweep, waypoint_sweep
from verification.bench.targets import Target, comparisons, targets
from verification.bench.verify_batch_speed import BatchVerifySpeed, batch_verify_speed
from verification.bench.verify_speed import VerifySpeedCase, verification_speed

SCHEMA = "ctc-bench/1"
LOWER_BOUND_DEFINITION = (
    "per joint, the sum over its monotone runs between direction changes of the "
    "waypoints of the rest-to-rest minimum time under its speed limit and rated "
    "acceleration a_i,0; the largest over the joints. The optimum of a "
    "relaxation where each joint moves alone (position range, derating, torque "
    "and jerk ignored): valid under every spec, reached on Table 1 under table2 "
    "and on single moves, usually not otherwise.")


@dataclass(frozen=True, eq=False)
class BenchResult:
    """Everything one ``ctc bench`` run measured."""

    config: BenchConfig
    environment: Environment
    load_average: Mapping[str, tuple[float, float, float]]
    problems: tuple[ProblemRecord, ...]
    scaling: tuple[ScalingSeries, ...]
    verify_speed: tuple[VerifySpeedCase, ...]
    ruckig: Mapping[str, object]
    elapsed_s: float
    campaign: CampaignSpeed | None = None
    warm_up_s: Mapping[str, float] | None = None
    verify_batch: BatchVerifySpeed | None = None

    def problem(self, name: str) -> ProblemRecord | None:
        return next((p for p in self.problems if p.name == name), None)

    def group(self, group: ProblemGroup) -> tuple[ProblemRecord, ...]:
        return tuple(p for p in self.problems if p.group is group)

    def series(self, planner: str, variable: str) -> ScalingSeries | None:
        return next((s for s in self.scaling
                     if s.planner == planner and s.variable == variable), None)

    @property
    def crashes(self) -> tuple[tuple[str, PlannerRun], ...]:
        """(problem, run) of every run that raised something other than a toolkit error."""
        out = [(p.name, r) for p in self.problems for r in p.runs if r.status == "crashed"]
        out += [(f"scaling/{s.variable}={size}", r) for s in self.scaling
                for size, r in zip(s.sizes, s.runs) if r.status == "crashed"]
        return tuple(out)

    def comparisons(self) -> dict:
        return comparisons(self)

    def targets(self) -> tuple[Target, ...]:
        return targets(self)

    def to_dict(self) -> dict[str, object]:
        return to_jsonable_dict({
            "schema": SCHEMA,
            "config": self.config.to_dict(),
            "environment": dict(self.environment),
            "load_average": {k: list(v) for k, v in self.load_average.items()},
            "elapsed_s": self.elapsed_s,
            "kernel_warm_up_s": dict(self.warm_up_s or {}),
            "ruckig": dict(self.ruckig),
            "lower_bound_definition": LOWER_BOUND_DEFINITION,
            "problems": [p.to_dict() for p in self.problems],
            "scaling": [s.to_dict() for s in self.scaling],
            "verification_speed": [c.to_dict() for c in self.verify_speed],
            "campaign": None if self.campaign is None else self.campaign.to_dict(),
            "verify_batch": None if self.verify_batch is None else self.verify_batch.to_dict(),
            "comparisons": self.comparisons(),
            "targets": [t.to_dict() for t in self.targets()],
        })


def _ruckig_status(session: BenchSession) -> dict[str, object]:
    if session.ruckig_error is not None:
        return {"available": False, "reason": session.ruckig_error}
    return {"available": True, "version": package_version("ruckig"),
            "used_on": "rest-to-rest problems whose waypoints lie on one straight line "
                       "(single moves, Table 1)",
            "limits": "speed, rated acceleration, jerk (inf when the spec has none); "
                      "derating and torque not imposed"}


def _problem_records(session: BenchSession) -> list[ProblemRecord]:
    """Table 1 under every scenario, the random tasks and the single moves."""
    config = session.config
    problems: list[ProblemRecord] = []
    if config.measures(BenchSection.TABLE1):
        session.section("Table 1 problems")
        for bp in table1_problems():
            session.say(f"  {bp.name}")
            problems.append(run_problem(session, bp, config.table1_repeats))
    if config.measures(BenchSection.RANDOM_TASKS):
        session.section("random tasks")
        for bp in random_tasks(config.random_tasks, config.random_seed):
            session.say(f"  {bp.name} ({bp.description})")
            problems.append(run_problem(session, bp, config.random_repeats))
    if config.measures(BenchSection.SINGLE_MOVES):
        session.section("single moves")
        for bp in single_moves(config.single_moves):
            session.say(f"  {bp.name}")
            problems.append(run_problem(session, bp, config.single_repeats))
    return problems


def _scaling(session: BenchSession) -> tuple[ScalingSeries, ...]:
    """The scaling sweeps this run measures (in waypoints, in grid intervals)."""
    scaling: tuple[ScalingSeries, ...] = ()
    if session.config.measures(BenchSection.WAYPOINT_SCALING):
        session.section("scaling in waypoints")
        scaling += waypoint_sweep(session)
    if session.config.measures(BenchSection.GRID_SCALING):
        session.section("scaling in grid intervals")
        scaling += grid_sweep(session)
    return scaling


def run_bench(config: BenchConfig | None = None,
              progress: Callable[[str], None] | None = None) -> BenchResult:
    """Measure everything in one run; ``progress`` receives one line per step."""
    config = config or BenchConfig()
    session = BenchSession(config, progress)
    session.section("start")
    env = environment()
    # compile (or load from numba's disk cache) every kernel before anything is timed
    warm = warm_up()
    session.say(f"  kernels warmed up in {sum(warm.values()):.3f} s")
    problems = _problem_records(session)
    scaling = _scaling(session)
    speed: tuple[VerifySpeedCase, ...] = ()
    if config.measures(BenchSection.VERIFY_SPEED):
        session.section("verification speed")
        speed = verification_speed(session)
    campaign = None
    if config.measures(BenchSection.CAMPAIGN):
        session.section("campaign throughput")
        campaign = campaign_speed(session)
    batch = None
    if config.measures(BenchSection.VERIFY_BATCH):
        session.section("batch verification")
        batch = batch_verify_speed(session)
    session.section("end")
    return BenchResult(config, env, dict(session.load_average), tuple(problems), scaling,
                       speed, _ruckig_status(session), session.elapsed_s(), campaign,
                       warm, batch)


__all__ = ["SCHEMA", "BenchResult", "run_bench"]
