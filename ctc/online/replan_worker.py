"""Replans computed beside the control loop, switched in at an instant fixed in advance.

A replan is a :class:`ReplanJob`: from where the running plan will be at a *switch
instant* (predicted by stepping a private copy of its scaling filter with the limits in
use, so the new plan starts exactly at the setpoint the running plan would have
commanded then), plan the new reference and set up its filter. A job has one or two
stages: the first answer (the critical reference to the new target, or the configured
planner's plan) and, in :attr:`ReplanMode.PLANNER`, the planner's plan warm-started from
the critical reference (its durations and waypoint velocities seed the swarm), switched
in later. Each stage publishes a :class:`StageOutcome` when it is done; the loop only
reads finished outcomes.

Executors: :class:`SimulatedExecutor` computes the jobs in the loop's idle time
(:meth:`~SimulatedExecutor.work`) and shows each outcome at its switch instant in loop
time, so a run does not depend on the machine's load (the wall time of each stage is
still measured); :class:`ThreadExecutor` computes them on one worker thread and shows an
outcome as soon as it is done.
"""

from __future__ import annotations

import copy
import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field, replace

import numpy as np

from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from ctc.online.config import OnlineConfig, PlanInUse, ReplanTrigger
from ctc.online.replanning import ReferenceBuilder, waypoint_pass_times
from ctc.online.scaling_filter.config import FilterConfig
from ctc.online.scaling_filter.filter import AdaptiveScalingFilter
from ctc.online.scaling_filter.limits import ReferenceLimits
from ctc.online.scaling_filter.reference import segment_usage
from ctc.planners.improved.search import ReferenceSeed
from ur5e.errors import ToolkitError
from ur5e.model import UR5eModel

State = tuple[np.ndarray, np.ndarray, np.ndarray]



def require_viable_start(scaling: AdaptiveScalingFilter, trajectory: JointTrajectory,
                         what: str) -> None:
    """Raise :class:`PlanningError` (INFEASIBLE, with the filter's capacity) when the
    filter's start lies outside its controllable set; ``what`` opens the message."""
    if scaling.start_viable:
        return
    from ctc.errors import PlanningError
    from ctc.planners.base import PlanStatus

    raise PlanningError(
        f"{what}: its start lies outside its controllable set under the limits in use",
        planner=str(trajectory.metadata.get("planner", "reference")),
        status=PlanStatus.INFEASIBLE,
        details={"capacity_b": scaling.capacity_b(scaling.sigma)})

@dataclass(frozen=True)
class Origin:
    """Where a job starts: a private copy of the running filter whose next ``step()``
    commands the setpoint of time ``next_time_s``, or (no filter) the rest position.
    ``live`` says ``scaling`` is the running filter itself, still to be copied before the
    loop steps it again (the simulated worker copies it in the loop's idle time)."""

    next_time_s: float
    scaling: AdaptiveScalingFilter | None
    rest_rad: np.ndarray | None = None
    waypoints_rad: np.ndarray | None = None
    pass_s: np.ndarray | None = None
    live: bool = False


# ``Origin.waypoints_rad`` (with the plan's pass times ``pass_s``) is set when the origin's
# plan already goes to the job's target: the new plan then passes those it has not passed.


@dataclass(frozen=True)
class Stage:
    """One stage of a job: which plan it makes and the instant it takes over [s]."""

    plan: PlanInUse
    switch_time_s: float


@dataclass
class ReplanJob:
    """A replan to ``target_rad`` (N, n) under ``spec`` with the limits ``limits_rad_s2``
    (n,) held from the event to the switch; ``cancelled`` is set by the loop when the job
    is no longer wanted (a later target, a late or stale plan), ``installed`` when it took
    a stage's plan (a thread starts the next stage only then, so no work is spent on a
    stage whose origin never ran); ``submitted_s`` the wall time it was submitted."""

    number: int
    trigger: ReplanTrigger
    event_time_s: float
    origin: Origin
    stages: tuple[Stage, ...]
    target_rad: np.ndarray
    spec: ConstraintSpec
    limits_rad_s2: np.ndarray
    cancelled: threading.Event = field(default_factory=threading.Event)
    installed: threading.Event = field(default_factory=threading.Event)
    parked: threading.Event = field(default_factory=threading.Event)
    submitted_s: float = field(default_factory=time.perf_counter)


@dataclass(frozen=True)
class StageOutcome:
    """A finished stage: the filter ready to play the new reference (None when it failed),
    the state (q, qd, qdd) it starts from, the waypoints (M, n) it passes, when, the wall
    time it took [s], who made it, the reason of a failure and ``ready_s``, the wall time
    from the job's start to this outcome (its stages run one after the other)."""

    job: ReplanJob
    stage: Stage
    scaling: AdaptiveScalingFilter | None
    start: State | None
    waypoints_rad: np.ndarray
    pass_s: np.ndarray
    compute_s: float
    label: str
    error: str | None = None
    ready_s: float = float("nan")

    @property
    def succeeded(self) -> bool:
        return self.scaling is not None


class StageComputer:
    """Computes the stages of a job. ``model`` is the control loop's arm (the new filters
    use it, they are only stepped by the loop); ``worker_model`` a second instance for the
    predictions, so the two threads never share a plant context."""

    def __init__(self, builder: ReferenceBuilder, config: OnlineConfig,
                 model: UR5eModel | None, worker_model: UR5eModel | None) -> None:
        self.builder = builder
        self.config = config
        self.model = model
        self.worker_model = worker_model
        self._filter_configs: dict[float, FilterConfig] = {}

    def private_copy(self, scaling: AdaptiveScalingFilter) -> AdaptiveScalingFilter:
        """A deep copy of ``scaling`` that shares its immutable reference and spec and uses
        the worker's model."""
        memo: dict[int, object] = {id(scaling.reference): scaling.reference,
                                   id(scaling.spec): scaling.spec}
        if scaling.model is not None:
            memo[id(scaling.model)] = self.worker_model
        duplicate = copy.deepcopy(scaling, memo)
        duplicate.defer_capacity(False)  # the worker computes its sets where it runs
        return duplicate

    def frozen(self, origin: Origin) -> Origin:
        """The origin with a private copy of a live running filter."""
        if not origin.live or origin.scaling is None:
            return origin
        return replace(origin, scaling=self.private_copy(origin.scaling), live=False)

    def run(self, job: ReplanJob, publish: Callable[[StageOutcome], None],
            wait_for_install: bool = False) -> None:
        """Every stage of ``job`` in order, each published when done (``ready_s`` from the
        job's submission); a failed stage ends the job (the later ones would start from its
        plan). With ``wait_for_install`` a later stage starts only once the loop took the
        one before (or gives up when the job is cancelled)."""
        origin = self.frozen(job.origin)
        for i, stage in enumerate(job.stages):
            if i and wait_for_install:
                job.parked.set()
                while not job.installed.wait(0.001):
                    if job.cancelled.is_set():
                        return
                job.installed.clear()
                job.parked.clear()
            if job.cancelled.is_set():
                return
            outcome, origin = self._stage(job, stage, origin)
            publish(replace(outcome, ready_s=time.perf_counter() - job.submitted_s))
            if not outcome.succeeded:
                return

    def _stage(self, job: ReplanJob, stage: Stage, origin: Origin,
               ) -> tuple[StageOutcome, Origin]:
        start = time.perf_counter()
        label = self.builder.label_of(stage.plan)
        waypoints = job.target_rad
        try:
            state, sigma = self._predict(origin, stage.switch_time_s, job.limits_rad_s2)
            if origin.waypoints_rad is not None:  # the origin's plan passes the target
                passed = _passed(origin, sigma)
                waypoints = origin.waypoints_rad[min(passed, origin.waypoints_rad.shape[0] - 1):]
            seed = _running_seed(origin, sigma, waypoints.shape[0])
            trajectory, rate_max, label = self.builder.build_stage(
                stage.plan, *state, waypoints, job.spec, seed)
            scaling = self.new_filter(trajectory, job.spec, rate_max)
            pass_s = waypoint_pass_times(trajectory, waypoints, self.config.period_s)
        except ToolkitError as exc:
            return (StageOutcome(job, stage, None, None, waypoints, np.zeros(0),
                                 time.perf_counter() - start, label, str(exc)), origin)
        outcome = StageOutcome(job, stage, scaling, state, waypoints, pass_s,
                               time.perf_counter() - start, label)
        following = Origin(stage.switch_time_s, self.private_copy(scaling), None, waypoints,
                           pass_s)
        return outcome, following

    def _predict(self, origin: Origin, switch_time_s: float, limits: np.ndarray,
                 ) -> tuple[State, float]:
        """The setpoint (q, qd, qdd) the origin commands at ``switch_time_s`` and its
        reference time then (the origin's copy is stepped up to that cycle)."""
        if origin.scaling is None:
            assert origin.rest_rad is not None
            q = np.array(origin.rest_rad, dtype=float)
            return (q, np.zeros_like(q), np.zeros_like(q)), 0.0
        scaling = origin.scaling
        cycles = round((switch_time_s - origin.next_time_s) / self.config.period_s) + 1
        out = None
        for _ in range(max(cycles, 1)):
            out = scaling.step(limits)
        assert out is not None
        return (out.position_rad.copy(), out.velocity_rad_s.copy(),
                out.acceleration_rad_s2.copy()), float(out.sigma_s)

    def new_filter(self, trajectory: JointTrajectory, spec: ConstraintSpec,
                   rate_max: float) -> AdaptiveScalingFilter:
        """The filter that plays a new reference up to ``rate_max`` times faster than
        planned. When the reference keeps the limits at rate 1 (the critical reference)
        every rate in [0, 1] is controllable and the filter is complete without a backward
        pass: the set for faster rates is then left to be computed off the control path
        (:meth:`AdaptiveScalingFilter.defer_capacity`), the plan is ready at once. When it
        keeps them (less the lookahead margin) from a break on, only the segments before
        it need a backward pass for rates up to 1 (:func:`kept_from`), the rest again off
        the path; when the start is not controllable in that set, or there is no such
        break, one backward pass over the whole reference decides."""
        acceleration = np.array(spec.acceleration_max_rad_s2, dtype=float)
        velocity = np.array(spec.velocity_max_rad_s, dtype=float)
        per_segment = segment_usage(trajectory, np.array(spec.velocity_derating_per_s,
                                                         dtype=float))
        usage = (np.max(per_segment[0], axis=0), np.max(per_segment[1], axis=0))
        kept = ReferenceLimits(usage[0], usage[1], spec.tolerance).in_force(
            acceleration, velocity).keeps_reference
        margin = 1.0 - self.config.filter.lookahead_margin
        since = None if kept else kept_from(trajectory, per_segment, acceleration * margin,
                                            velocity * margin, spec)
        scaling = None
        if kept or since is not None:  # rate 1: no set, or the prefix's; faster ones later
            planned = self._filter_config(min(rate_max, 1.0))
            scaling = AdaptiveScalingFilter(trajectory, spec, planned, reference_limits=usage,
                                            model=self.model, kept_from_s=since)
            if since is not None and not scaling.start_viable:
                scaling = None  # the prefix's set is a subset: the whole one decides
        if scaling is None:  # one backward pass for rate_max
            planned = self._filter_config(rate_max)
            scaling = AdaptiveScalingFilter(trajectory, spec, planned, reference_limits=usage,
                                            model=self.model)
        require_viable_start(scaling, trajectory,
                             "the new reference cannot be followed from the predicted state")
        if rate_max != planned.rate_max:
            scaling.defer_capacity(True)  # the faster set: computed beside the loop
            scaling.retime(rate_max)
        return scaling

    def _filter_config(self, rate_max: float) -> FilterConfig:
        """The filter's settings with ``rate_max`` (built and validated once per value)."""
        cached = self._filter_configs.get(rate_max)
        if cached is None:
            cached = self.config.filter if rate_max == self.config.filter.rate_max \
                else replace(self.config.filter, rate_max=rate_max)
            self._filter_configs[rate_max] = cached
        return cached


def kept_from(trajectory: JointTrajectory, per_segment: tuple[np.ndarray, np.ndarray],
              acceleration_rad_s2: np.ndarray, velocity_rad_s: np.ndarray,
              spec: ConstraintSpec) -> float | None:
    """The first interior break from which every segment keeps the rated accelerations
    (n,) [rad/s^2] (Eq. 9 with the derating) and velocity limits (n,) [rad/s] at rate 1,
    from ``per_segment`` (:func:`segment_usage`: (M, n) each, exact maxima); None when
    the last segment does not."""
    tol = spec.tolerance
    fits = (np.all(per_segment[0] <= acceleration_rad_s2 + tol.acceleration_rad_s2, axis=1)
            & np.all(per_segment[1] <= velocity_rad_s + tol.velocity_rad_s, axis=1))
    failing = np.flatnonzero(~fits)
    m = int(failing[-1]) + 1 if failing.size else 0
    if m == 0 or m >= fits.size:
        return None
    return float(trajectory.breaks_s[m])


def _passed(origin: Origin, sigma_s: float) -> int:
    """How many of the origin's waypoints its plan has passed at reference time sigma."""
    if origin.pass_s is None:
        return 0
    return int(np.sum(origin.pass_s <= sigma_s + 1e-12))


def _running_seed(origin: Origin, sigma_s: float, remaining: int) -> ReferenceSeed | None:
    """The running plan's decision vector through the ``remaining`` waypoints from
    reference time sigma: segment durations [s] between its pass times and its velocities
    at the interior waypoints; None when it does not pass them (another target)."""
    scaling, pass_s = origin.scaling, origin.pass_s
    if scaling is None or pass_s is None or origin.waypoints_rad is None:
        return None
    ahead = pass_s[pass_s > sigma_s + 1e-12]
    if ahead.size != remaining:
        return None
    durations = np.diff(np.concatenate([[sigma_s], ahead]))
    if not np.all(durations > 0.0):
        return None
    velocities = scaling.reference.velocity(ahead[:-1]) if remaining > 1 \
        else np.zeros((0, scaling.spec.num_joints))
    return ReferenceSeed(durations, np.atleast_2d(velocities).reshape(remaining - 1, -1))


class SimulatedExecutor:
    """Deterministic: jobs are computed when the loop calls :meth:`work` (its idle time,
    outside ``step()``; a job not yet worked is computed at the first :meth:`ready` call
    that needs it), and each outcome is shown at its switch instant in loop time."""

    def __init__(self, computer: StageComputer) -> None:
        self.computer = computer
        self._queue: deque[ReplanJob] = deque()
        self._done: list[StageOutcome] = []

    def submit(self, job: ReplanJob) -> None:
        self._queue.append(job)

    def freeze(self) -> None:
        """Copy the live filters of queued jobs (before the loop steps them again)."""
        for job in self._queue:
            job.origin = self.computer.frozen(job.origin)

    def work(self) -> None:
        """Compute every queued job (the worker's share of the cycle)."""
        while self._queue:
            job = self._queue.popleft()
            self.computer.run(job, self._done.append)

    def ready(self, t_s: float, period_s: float) -> list[StageOutcome]:
        """The outcomes whose switch instant is due at ``t_s`` (removed from the store)."""
        if self._queue and any(job.stages[0].switch_time_s <= t_s + 0.5 * period_s
                               for job in self._queue):
            self.work()
        due = [o for o in self._done if o.stage.switch_time_s <= t_s + 0.5 * period_s]
        self._done = [o for o in self._done if o not in due]
        return due

    def close(self) -> None:
        self._queue.clear()


class ThreadExecutor:
    """One worker thread computes the jobs; an outcome is shown as soon as it is done
    (``ready`` only pops finished outcomes: a short lock-free read)."""

    def __init__(self, computer: StageComputer) -> None:
        self.computer = computer
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="ctc-replan")
        self._done: deque[StageOutcome] = deque()
        self._futures: list[tuple[Future[None], ReplanJob]] = []

    def submit(self, job: ReplanJob) -> None:
        self._futures = [(f, j) for f, j in self._futures if not f.done()]
        self._futures.append((self._pool.submit(self.computer.run, job, self._done.append,
                                                True), job))

    def freeze(self) -> None:
        """Nothing to do: a job's filter is copied when it is submitted."""

    def work(self) -> None:
        """Nothing to do: the thread works on its own."""

    def ready(self, t_s: float, period_s: float) -> list[StageOutcome]:
        out = []
        while self._done:
            out.append(self._done.popleft())
        return out

    def wait(self, timeout_s: float = 10.0) -> None:
        """Block until every submitted job is done or waits for the loop to take a stage
        (tests); TimeoutError after ``timeout_s``."""
        deadline = time.perf_counter() + timeout_s
        for f, job in list(self._futures):
            while not (f.done() or job.parked.is_set() or job.cancelled.is_set()):
                if time.perf_counter() > deadline:
                    raise TimeoutError(f"replan job {job.number} still running")
                time.sleep(0.0005)
            if f.done():
                f.result()

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


Executor = SimulatedExecutor | ThreadExecutor

