"""Online planning in the control loop: replan when the target or the limits change, and
time-scale the motion between replans so it keeps limits that change while it runs.

Every control cycle (2 ms, the UR5e's 500 Hz) :meth:`OnlinePlanner.step` takes the
measured state, the target waypoints and the current limit estimate (e.g. the EKF's
``LimitEstimate``, :mod:`ctc.online.ekf`) and returns the next
:class:`~ctc.online.records.Setpoint`:

1. **Limits in use** (:class:`~ctc.online.limits.LimitsInUse`): the estimate's planning
   limits (mean minus ``sigma_margin`` standard deviations), joint by joint, with drops
   taken at once and noise kept out by a low-pass and a hysteresis band.
2. **Replan** from the current *commanded* state (q, qd, qdd: the setpoint stream stays
   continuous; the tracking controller closes the loop on the measurement) when the target
   changed or the limits in use moved ``limit_change_rel`` away from those the current
   reference was planned for (at most once per ``min_replan_interval_s``). The waypoints
   already passed are dropped. The replan is computed beside the loop
   (:mod:`ctc.online.replan_worker`): the loop keeps playing the running plan and switches
   at an instant fixed when the replan starts, from the setpoint the running plan commands
   then (continuous in q, qd and qdd). The first answer is the critical reference
   (:mod:`ctc.online.replanning`), then, in :attr:`ReplanMode.PLANNER`, the configured
   planner's plan warm-started from it; ``step()`` only reads finished plans. A change of
   the limits alone retimes the current reference by default (:attr:`LimitReplan.RETIME`):
   inside ``step()`` only the controllable set held is scaled into the new limits (exactly
   inside their set, :mod:`ctc.online.scaling_filter.deferred`); the exact set is computed
   beside the loop (:meth:`work` or a worker thread) and taken when ready. Nothing inside
   ``step()`` runs a backward pass, except the filter's excess path (limits that fell
   faster than the motion can follow).

The kernels are compiled (or loaded from numba's cache) when the planner is built
(``warm_up_s``), never inside a step.
3. **Between replans** the adaptive scaling filter (:mod:`ctc.online.scaling_filter`,
   Fig. 2 / Eq. 15 of the paper) plays the reference at the rate the limits in use allow;
   it never commands a setpoint outside them, and when they drop faster than it can follow
   it slows at the best rate allowed and says so in the setpoint's ``filter`` record.

A failed replan (the planner raised, or its plan was not ready at its switch instant)
keeps the current reference and says so in the setpoint's
:class:`~ctc.online.records.ReplanRecord`; a late plan is asked for again with twice the
lead, a failed first plan is retried after ``min_replan_interval_s``.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np

from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from ctc.online.config import (
    LimitReplan,
    OnlineConfig,
    OnlineStatus,
    PlanInUse,
    ReplanMethod,
    ReplanMode,
    ReplanTrigger,
    WorkerMode,
)
from ctc.online.ekf import LimitEstimate
from ctc.online.limits import LimitsInUse
from ctc.online.records import MeasuredState, ReplanRecord, Setpoint
from ctc.online.replan_worker import (
    Executor,
    Origin,
    ReplanJob,
    SimulatedExecutor,
    Stage,
    StageComputer,
    StageOutcome,
    ThreadExecutor,
    require_viable_start,
)
from ctc.online.replanning import ReferenceBuilder, waypoint_pass_times
from ctc.online.scaling_filter.config import FilterStatus
from ctc.online.scaling_filter.deferred import CapacityRequest
from ctc.online.scaling_filter.filter import AdaptiveScalingFilter
from ctc.planners.base import Planner
from ctc.planners.improved.search import ReferenceSeed
from ctc.warmup import warm_up
from ur5e.errors import ToolkitError
from ur5e.model import UR5eModel, load_model

RETIME_LABEL = "adaptive-filter"
MAX_LATE_FACTOR = 64.0
METHOD_OF = {PlanInUse.CRITICAL_REFERENCE: ReplanMethod.REFERENCE,
             PlanInUse.OPTIMISED: ReplanMethod.PLANNER}


class OnlinePlanner:
    """The online planner loop (one instance per arm and motion stream).

    ``spec`` is the base spec (its rated accelerations are replaced by the limits in use);
    ``planner`` any :class:`Planner` (default: the improved CTC); ``model`` the arm with the
    spec's payload for the filter's torque rows (loaded when the spec limits torque).
    ``replans`` records every replan in order; ``warm_up_s`` the seconds each kernel
    module took to compile or load when the planner was built (before any step). With
    :attr:`WorkerMode.THREAD` call :meth:`close` when done (it stops the worker threads).
    """

    def __init__(self, spec: ConstraintSpec, planner: Planner | None = None,
                 config: OnlineConfig | None = None, model: UR5eModel | None = None) -> None:
        self.config = config or OnlineConfig()
        self.spec = spec
        # compile (or load from numba's cache) every kernel now, before the loop's first
        # step: seconds per kernel module, never part of a step or replan latency
        self.warm_up_s = warm_up()
        if planner is None:
            from ctc.planners.improved.planner import ImprovedCtcPlanner

            planner = ImprovedCtcPlanner()
        self.planner = planner
        if model is None and spec.torque_max_Nm is not None:
            model = load_model(spec.payload_kg)
        self.model = model
        self.limits_in_use = LimitsInUse(spec.acceleration_max_rad_s2, self.config)
        self._builder = ReferenceBuilder(planner, self.config)
        threaded = self.config.worker is WorkerMode.THREAD
        worker_model = load_model(spec.payload_kg) if threaded and model is not None \
            else model
        computer = StageComputer(self._builder, self.config, model, worker_model)
        self._executor: Executor = ThreadExecutor(computer) if threaded \
            else SimulatedExecutor(computer)
        # the running filter's new controllable sets: a thread of their own (a replan on
        # the replan thread may take tens of ms), or the loop's idle time
        self._capacity_pool = ThreadPoolExecutor(max_workers=1,
                                                 thread_name_prefix="ctc-capacity") \
            if threaded else None
        self._handed: CapacityRequest | None = None
        self._filter: AdaptiveScalingFilter | None = None
        self._ref_acc = self.limits_in_use.acceleration_rad_s2.copy()
        self._target: np.ndarray | None = None
        self._plan_target: np.ndarray | None = None
        self._pass_s = np.zeros(0)
        self._last_replan_s = -math.inf
        self._hold: np.ndarray | None = None
        self._planning_spec: ConstraintSpec | None = None
        self._job: ReplanJob | None = None
        self._early: list[StageOutcome] = []
        self._jobs = 0
        self._late_factor = 1.0
        self._retries = 0
        self._retry_after_s: float | None = None
        self._resubmit: tuple[ReplanTrigger, np.ndarray, tuple[PlanInUse, ...]] | None = None
        self._seen_ready_s: dict[PlanInUse, float] = {}
        self.plan_in_use = PlanInUse.RUNNING
        self.replans: list[ReplanRecord] = []

    def planning_spec(self) -> ConstraintSpec:
        """The base spec with the limits in use as its rated accelerations."""
        acc = self.limits_in_use.acceleration_rad_s2
        cached = self._planning_spec
        if cached is None or not np.array_equal(cached.acceleration_max_rad_s2, acc):
            cached = replace(self.spec, acceleration_max_rad_s2=acc.copy())
            self._planning_spec = cached
        return cached

    @property
    def reference(self) -> JointTrajectory | None:
        """The reference the filter is playing (None before the first plan)."""
        return None if self._filter is None else self._filter.reference

    @property
    def replan_pending(self) -> bool:
        """Whether a replan is being computed or waits for its switch instant."""
        return self._job is not None

    # -- installing a reference ---------------------------------------------------------------
    def install(self, trajectory: JointTrajectory, target_waypoints_rad: np.ndarray,
                limits: LimitEstimate | np.ndarray | None = None) -> None:
        """Play ``trajectory`` (e.g. an offline plan) toward ``target_waypoints_rad``
        (N, n), the waypoints it passes after its start. Its limits are the ones in use."""
        self.limits_in_use.update(limits)
        self._target = np.array(target_waypoints_rad, dtype=float)
        scaling = AdaptiveScalingFilter(trajectory, self.planning_spec(), self.config.filter,
                                        model=self.model, initial_rate=1.0)
        require_viable_start(scaling, trajectory, "the installed trajectory cannot be followed")
        self._use(scaling, self._target, waypoint_pass_times(
            trajectory, self._target, self.config.period_s), PlanInUse.RUNNING)

    def _use(self, scaling: AdaptiveScalingFilter, waypoints: np.ndarray, pass_s: np.ndarray,
             plan: PlanInUse) -> None:
        # a new controllable set (new limits, a retime) is computed off the control path
        scaling.defer_capacity(True)
        self._filter = scaling
        self._plan_target = waypoints
        self._ref_acc = self.limits_in_use.acceleration_rad_s2.copy()
        self._pass_s = pass_s
        self.plan_in_use = plan

    # -- the cycle ----------------------------------------------------------------------------
    def step(self, t_s: float, measured: MeasuredState, target_waypoints_rad: np.ndarray,
             limits: LimitEstimate | np.ndarray | None = None) -> Setpoint:
        """The setpoint for time ``t_s`` (see the module docstring for what it does)."""
        self._executor.freeze()
        acc = self.limits_in_use.update(limits)
        target = np.asarray(target_waypoints_rad, dtype=float)
        record = self._switch_due(t_s, acc)
        trigger = self._trigger(t_s, target)
        if trigger is ReplanTrigger.LIMITS_CHANGED \
                and self.config.limit_replan is LimitReplan.RETIME:
            record = self._retime(t_s, target)
            trigger = None
        if self._filter is None:
            setpoint = self._holding(t_s, measured, record)
        else:
            out = self._filter.step(acc)
            status = OnlineStatus.REPLANNED if record is not None and record.succeeded \
                else OnlineStatus.FINISHED if out.status is FilterStatus.FINISHED \
                else OnlineStatus.FOLLOWING
            setpoint = Setpoint(t_s, out.position_rad, out.velocity_rad_s,
                                out.acceleration_rad_s2, status, acc.copy(), out, record)
        if trigger is not None:
            self._request(t_s, trigger, target, acc)
        elif self._resubmit is not None:
            again, wanted, plans = self._resubmit
            self._request(t_s, again, wanted, acc, plans)
        self._resubmit = None
        self._hand_capacity()
        return setpoint

    def _hand_capacity(self) -> None:
        """Give the running filter's pending controllable set to the worker (a thread
        starts on it now; the simulated worker computes it in :meth:`work`)."""
        request = None if self._filter is None else self._filter.capacity_request
        if request is None or request is self._handed or request.ready:
            return
        self._handed = request
        if self._capacity_pool is not None:
            self._capacity_pool.submit(request.compute)

    def work(self) -> None:
        """Let the worker compute (:attr:`WorkerMode.SIMULATED`: the loop's idle time
        between cycles, outside ``step()``; a thread works on its own)."""
        if self._capacity_pool is None and self._handed is not None:
            self._handed.compute()
            self._handed = None
        self._executor.work()

    def wait_for_worker(self, timeout_s: float = 30.0) -> None:
        """Until every submitted replan is computed (tests, shutdown): the simulated worker
        computes now, a thread is waited for."""
        if isinstance(self._executor, ThreadExecutor):
            self._executor.wait(timeout_s)
        else:
            self._executor.work()

    def close(self) -> None:
        """Stop the worker (a pending replan is dropped)."""
        if self._job is not None:
            self._job.cancelled.set()
        self._executor.close()
        if self._capacity_pool is not None:
            self._capacity_pool.shutdown(wait=True, cancel_futures=True)

    def _trigger(self, t_s: float, target: np.ndarray) -> ReplanTrigger | None:
        if self._retry_after_s is not None and t_s < self._retry_after_s - 1e-12:
            return None  # the first answer failed: ask again later
        if self._filter is None:
            return None if self._job is not None else ReplanTrigger.INITIAL
        if self._target is None or target.tolist() != self._target.tolist():  # array_equal
            return ReplanTrigger.TARGET_CHANGED
        if self._filter.finished or self._job is not None:
            return None
        if t_s - self._last_replan_s < self.config.min_replan_interval_s:
            return None
        rel = self.config.limit_change_rel  # plain Python: numpy's machinery is cold here
        if any(abs(a - r) > rel * r for a, r in zip(self.limits_in_use.acceleration_rad_s2
                                                    .tolist(), self._ref_acc.tolist())) \
                and not self._waypoint_imminent():
            return ReplanTrigger.LIMITS_CHANGED
        return None

    def _waypoint_imminent(self) -> bool:
        """A waypoint is about to be passed: replanning now would start right next to it."""
        assert self._filter is not None
        sigma = self._filter.sigma
        ahead = self._pass_s[self._pass_s > sigma]
        return bool(ahead.size and ahead[0] - sigma < self.config.waypoint_defer_s
                    and ahead.size > 1)

    # -- replanning beside the loop -----------------------------------------------------------
    def _stages(self, t_s: float, plans: tuple[PlanInUse, ...]) -> tuple[Stage, ...]:
        """The stages of a replan from the event at ``t_s``: each one's switch instant a
        whole number of cycles later (the leads stretched after a late plan and, on a
        worker thread, at least 1.25 times the wall time such a stage took last)."""
        cfg, dt = self.config, self.config.period_s
        leads = {PlanInUse.CRITICAL_REFERENCE: cfg.first_answer_lead_s,
                 PlanInUse.OPTIMISED: cfg.optimised_lead_s}
        stages: list[Stage] = []
        at = t_s
        for plan in plans:
            # after the stage before it by its own lead, and after the event by the wall
            # time such a stage took last (a thread)
            wanted = max(at - t_s + leads[plan] * self._late_factor,
                         1.25 * self._seen_ready_s.get(plan, 0.0))
            at = t_s + dt * max(math.ceil(wanted / dt - 1e-9), 1)
            stages.append(Stage(plan, at))
        return tuple(stages)

    def _request(self, t_s: float, trigger: ReplanTrigger, target: np.ndarray,
                 acc: np.ndarray, plans: tuple[PlanInUse, ...] | None = None) -> None:
        """Start a replan from this cycle's state (after its setpoint) toward ``target``."""
        if self._job is not None:
            self._job.cancelled.set()
        if plans is None:
            plans = (PlanInUse.CRITICAL_REFERENCE,) \
                if self.config.replan_mode is ReplanMode.REFERENCE \
                else (PlanInUse.CRITICAL_REFERENCE, PlanInUse.OPTIMISED)
        follows = self._follows(target)
        # the simulated worker copies the running filter in the loop's idle time (or at the
        # next step's start), a thread needs its copy now
        live = isinstance(self._executor, SimulatedExecutor)
        scaling = self._filter
        if scaling is not None and not live:
            scaling = self._executor.computer.private_copy(scaling)
        origin = Origin(t_s + self.config.period_s, scaling, self._hold_position(),
                        self._plan_target if follows else None,
                        self._pass_s if follows else None, live and scaling is not None)
        self._jobs += 1
        self._job = ReplanJob(self._jobs, trigger, t_s, origin, self._stages(t_s, plans),
                              target, self.planning_spec(), acc.copy())
        self._target = target
        self._last_replan_s = t_s
        self._early = []
        self._executor.submit(self._job)

    def _follows(self, target: np.ndarray) -> bool:
        """Whether the running plan goes to ``target``: its waypoints are the target's last."""
        mine = self._plan_target
        if self._filter is None or mine is None or mine.shape[1:] != target.shape[1:] \
                or mine.shape[0] > target.shape[0]:
            return False
        return bool(np.array_equal(mine, target[target.shape[0] - mine.shape[0]:]))

    def _hold_position(self) -> np.ndarray | None:
        return None if self._hold is None else self._hold.copy()

    def _switch_due(self, t_s: float, acc: np.ndarray) -> ReplanRecord | None:
        """Install the finished plan whose switch instant is now; drop (and ask again for)
        one that came late or was predicted with limits no longer in use."""
        job = self._job
        if job is None:
            return None
        dt = self.config.period_s
        outcomes = self._early + [o for o in self._executor.ready(t_s, dt) if o.job is job]
        self._early = [o for o in outcomes if o.stage.switch_time_s > t_s + 0.5 * dt]
        record = None
        for outcome in outcomes:
            if outcome in self._early:
                continue
            record = self._take(outcome, t_s, acc)
            if self._job is not job:
                break
        if self._job is job and not np.array_equal(acc, job.limits_rad_s2):
            record = record or self._drop(job, t_s, "the limits in use changed before its "
                                                     "switch instant", acc)
        return record

    def _take(self, outcome: StageOutcome, t_s: float, acc: np.ndarray) -> ReplanRecord:
        job, stage = outcome.job, outcome.stage
        if isinstance(self._executor, ThreadExecutor) and math.isfinite(outcome.ready_s):
            # wall time sets the next leads: the first stage's from the submission, a later
            # one's its own (it starts when the one before is taken)
            first = stage is job.stages[0]
            self._seen_ready_s[stage.plan] = outcome.ready_s if first else outcome.compute_s
        if not outcome.succeeded:
            self._job = None
            if stage.plan is PlanInUse.CRITICAL_REFERENCE:
                # without a first answer the new target would be lost: ask again later
                self._target = None
                self._retry_after_s = t_s + self.config.min_replan_interval_s
            return self._record(outcome, t_s, False, outcome.error)
        if t_s > stage.switch_time_s + 0.5 * self.config.period_s:
            return self._drop(job, t_s, f"late: ready {t_s - stage.switch_time_s:.4f} s after "
                                        "its switch instant", acc, outcome)
        assert outcome.scaling is not None
        self._use(outcome.scaling, outcome.waypoints_rad, outcome.pass_s, stage.plan)
        job.parked.clear()  # the worker goes on with the next stage (a thread)
        job.installed.set()
        self._late_factor = 1.0
        self._retries = 0
        if stage is job.stages[-1]:
            self._job = None
        return self._record(outcome, t_s, True, None)

    def _drop(self, job: ReplanJob, t_s: float, reason: str, acc: np.ndarray,
              outcome: StageOutcome | None = None) -> ReplanRecord:
        """Drop ``job`` and, within ``late_retries``, ask again for the stages it had left
        (a late plan with twice the lead)."""
        job.cancelled.set()
        self._job = None
        since = outcome.stage.switch_time_s if outcome is not None else t_s
        left = tuple(s.plan for s in job.stages if s.switch_time_s >= since)
        record = self._record(outcome, t_s, False, reason, job)
        # the first answer is asked for until it comes (else the new target would be lost),
        # the planner's plan at most late_retries times
        first = bool(left) and left[0] is PlanInUse.CRITICAL_REFERENCE
        if left and (first or self._retries < self.config.late_retries):
            self._retries += 1
            if outcome is not None:
                self._late_factor = min(2.0 * self._late_factor, MAX_LATE_FACTOR)
            # asked for after this cycle's setpoint, like any replan
            self._resubmit = (job.trigger, job.target_rad, left)
        return record

    def _record(self, outcome: StageOutcome | None, t_s: float, succeeded: bool,
                error: str | None, job: ReplanJob | None = None) -> ReplanRecord:
        """The record of a stage taken or dropped (the job's first stage when no outcome)."""
        job = job if job is not None else outcome.job if outcome is not None else None
        assert job is not None
        plan = outcome.stage.plan if outcome is not None else job.stages[0].plan
        waypoints = outcome.waypoints_rad if outcome is not None else job.target_rad
        start = outcome.start if outcome is not None else None
        q, qd, qdd = ((), (), ()) if start is None else (tuple(x.tolist()) for x in start)
        duration = outcome.scaling.reference.duration_s \
            if succeeded and outcome is not None and outcome.scaling is not None else None
        record = ReplanRecord(
            t_s, job.trigger, METHOD_OF[plan], self._builder.label_of(plan), succeeded,
            outcome.compute_s if outcome is not None else float("nan"), duration,
            tuple(job.limits_rad_s2.tolist()), int(waypoints.shape[0]), error,
            self.plan_in_use, job.event_time_s, q, qd, qdd,
            tuple(tuple(w) for w in waypoints.tolist()),
            outcome.ready_s if outcome is not None else None)
        self.replans.append(record)
        return record

    def _retime(self, t_s: float, target: np.ndarray) -> ReplanRecord:
        """A new time law along the current reference under the limits in use."""
        assert self._filter is not None
        acc = self.limits_in_use.acceleration_rad_s2
        q, qd, qdd = (tuple(x.tolist()) for x in self._filter.current_state())
        start = time.perf_counter()
        self._filter.set_limits(acc)
        self._filter.retime(self.config.reference_rate_max)
        latency = time.perf_counter() - start
        self._ref_acc = acc.copy()
        self._target = target
        self._last_replan_s = t_s
        self.plan_in_use = PlanInUse.RETIMED
        remaining = int(np.sum(self._pass_s > self._filter.sigma))
        ahead = () if self._plan_target is None else tuple(
            tuple(w) for w in self._plan_target[self._plan_target.shape[0] - remaining:]
            .tolist())
        record = ReplanRecord(t_s, ReplanTrigger.LIMITS_CHANGED, ReplanMethod.RETIME,
                              RETIME_LABEL, True, latency, self._filter.reference.duration_s,
                              tuple(acc.tolist()), remaining, None, PlanInUse.RETIMED, t_s,
                              q, qd, qdd, ahead)
        self.replans.append(record)
        return record

    def plan_latency(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                     target_waypoints_rad: np.ndarray,
                     plan: PlanInUse = PlanInUse.CRITICAL_REFERENCE) -> tuple[float, bool]:
        """Wall time [s] of one replan stage from (q, qd, qdd) to the target under the
        limits in use (new reference, its filter, its waypoint pass times), without
        touching the running motion; and whether it succeeded. The planner's stage is
        warm-started from the critical reference from the same state (built untimed)."""
        target = np.asarray(target_waypoints_rad, dtype=float)
        spec = self.planning_spec()
        seed = None
        if plan is PlanInUse.OPTIMISED:
            try:
                reference, _, _ = self._builder.build_stage(PlanInUse.CRITICAL_REFERENCE, q,
                                                            qd, qdd, target, spec)
                seed = ReferenceSeed(np.diff(reference.breaks_s),
                                     reference.velocity(reference.breaks_s[1:-1]))
            except ToolkitError:
                seed = None
        start = time.perf_counter()
        ok = True
        try:
            trajectory, rate_max, _ = self._builder.build_stage(plan, q, qd, qdd, target,
                                                                spec, seed)
            self._executor.computer.new_filter(trajectory, spec, rate_max)
            waypoint_pass_times(trajectory, target, self.config.period_s)
        except ToolkitError:
            ok = False
        return time.perf_counter() - start, ok

    def _holding(self, t_s: float, measured: MeasuredState,
                 record: ReplanRecord | None) -> Setpoint:
        if self._hold is None:
            self._hold = np.array(measured.position_rad, dtype=float)
        zeros = np.zeros_like(self._hold)
        return Setpoint(t_s, self._hold.copy(), zeros, zeros.copy(), OnlineStatus.HOLDING,
                        self.limits_in_use.acceleration_rad_s2.copy(), None, record)

    def __repr__(self) -> str:
        return (f"OnlinePlanner(planner={self.planner.name!r}, "
                f"mode={self.config.replan_mode.value}, replans={len(self.replans)}, "
                f"plan_in_use={self.plan_in_use.value}, reference={self.reference!r})")
