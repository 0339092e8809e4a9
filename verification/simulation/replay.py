"""The online planner's latencies, measured on a finished run's own record.

The run is never touched: a step latency is taken from the run's cycles and from replays
of a fresh online planner on the run's inputs; a replan latency from a shadow planner
replanning from commanded states of the run (or, in ``limit-drop``, from the retime a
change of limits makes).
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from ctc.core.trajectory import JointTrajectory
from ctc.online.config import PlanInUse, ReplanMethod
from ctc.online.scaling_filter.filter import AdaptiveScalingFilter
from verification.simulation.config import Scenario
from verification.simulation.latency import LatencyStats
from verification.simulation.record import CycleRecord, garbage_collection_paused

if TYPE_CHECKING:
    from verification.simulation.loop import ClosedLoopSimulation

MAX_REPLAYS = 100
# a replan that raises is quick and says nothing about the latency of a new reference, so
# only successful ones count, over up to this many passes of the sampled states
SHADOW_PASSES = 3


def _replay_steps(sim: ClosedLoopSimulation, rec: CycleRecord, offline: JointTrajectory,
                  plain: list[float], every: list[float], plain_cpu: list[float]) -> None:
    """One replay of a fresh online planner on the run's inputs; appends its step times [s]
    to ``every`` and, for the cycles without a replan, to ``plain`` (their CPU times to
    ``plain_cpu``)."""
    online = sim.online_planner()
    online.install(offline, sim.target_at(0.0), rec.limits_arg[0])
    try:
        with garbage_collection_paused():
            for t, measured, target, limits in zip(rec.t, rec.measured, rec.targets,
                                                   rec.limits_arg):
                start, cpu = time.perf_counter(), time.thread_time()
                setpoint = online.step(t, measured, target, limits)
                elapsed = time.perf_counter() - start
                cpu = time.thread_time() - cpu
                online.work()
                every.append(elapsed)
                if setpoint.replan is None:
                    plain.append(elapsed)
                    plain_cpu.append(cpu)
    finally:
        online.close()


def step_latencies(sim: ClosedLoopSimulation, rec: CycleRecord, offline: JointTrajectory,
                   ) -> tuple[LatencyStats, LatencyStats, LatencyStats]:
    """(cycles without a replan, every cycle, the CPU time of the cycles without a
    replan): the run's steps, then replays of a fresh online planner on the run's inputs
    until ``step_latency_cycles`` cycles without a replan are timed."""
    plain = [s for s, r in zip(rec.step_s, rec.replanned) if not r]
    plain_cpu = [s for s, r in zip(rec.step_cpu_s, rec.replanned) if not r]
    every = list(rec.step_s)
    replays = 0
    while len(plain) < sim.config.step_latency_cycles and rec.t and replays < MAX_REPLAYS:
        _replay_steps(sim, rec, offline, plain, every, plain_cpu)
        replays += 1
    source = (f"OnlinePlanner.step wall time, the run and {replays} replay(s) of it on "
              "its own inputs")
    return (LatencyStats.of(plain, source + "; cycles without a replan"),
            LatencyStats.of(every, source + "; every cycle, replans included"),
            LatencyStats.of(plain_cpu, source + "; thread CPU time, cycles without a "
                                                "replan"))


def _sampled_cycles(rec: CycleRecord, count: int) -> np.ndarray | None:
    """``count`` cycle indices spread evenly over the cycles where the arm moves (repeated
    when there are fewer); None when it never moves."""
    qd = np.array(rec.qd_cmd)
    moving = np.flatnonzero(np.any(np.abs(qd) > 0.0, axis=1))
    if moving.size == 0:
        return None
    return moving[np.linspace(0, moving.size - 1, count).round().astype(int)]


def shadow_replan_latency(sim: ClosedLoopSimulation, rec: CycleRecord,
                          plan: PlanInUse = PlanInUse.CRITICAL_REFERENCE,
                          samples: int | None = None) -> tuple[LatencyStats, LatencyStats]:
    """Replan stages timed from ``samples`` (default ``latency_samples``) commanded states
    of the run.

    target-change and table1 time the stage ``plan`` of the replan a new target makes (the
    first answer, the critical reference, or the planner's plan warm-started from it)
    toward the target in force at that cycle, limit-drop the retime a change of limits
    makes; every sampled cycle is one where the arm moves, sampled evenly (cycles repeat
    when the motion has fewer than the samples asked for). Only successful replans count.
    The run itself is not touched. Returns the wall times and the thread CPU times of
    the same calls.
    """
    cfg = sim.config
    count = cfg.latency_samples if samples is None else samples
    if count == 0:
        none = LatencyStats.of([], "not measured (latency_samples = 0)")
        return none, none
    picks = _sampled_cycles(rec, count)
    if picks is None:
        none = LatencyStats.of([], "no moving cycle to replan from")
        return none, none
    if cfg.scenario is Scenario.LIMIT_DROP:
        cpu_samples: list[float] = []
        wall = retime_latency(sim, rec, picks, cpu=cpu_samples)
        return wall, LatencyStats.of(cpu_samples, "thread CPU time of the same retimes")
    shadow = sim.online_planner()
    timed: list[float] = []
    timed_cpu: list[float] = []
    failed: list[float] = []
    attempts = 0
    try:
        while len(timed) < count and attempts < SHADOW_PASSES * count:
            k = picks[attempts % picks.size]
            attempts += 1
            cpu = time.thread_time()
            latency, ok = shadow.plan_latency(rec.q_cmd[k], rec.qd_cmd[k], rec.qdd_cmd[k],
                                              rec.targets[k], plan)
            cpu = time.thread_time() - cpu
            (timed if ok else failed).append(latency)
            if ok:
                timed_cpu.append(cpu)
    finally:
        shadow.close()
    label = "critical reference, the first answer" if plan is PlanInUse.CRITICAL_REFERENCE \
        else f"{sim.planner.name} warm-started from the critical reference"
    wall = LatencyStats.of(timed, f"successful replan stages ({label} -> new reference + "
                                  f"filter + waypoint pass times) from commanded states "
                                  f"of the run; {len(failed)} of {attempts} attempts "
                                  "raised and are not counted")
    # (the planner's stage also spends CPU time on its seed, outside the wall time above)
    return wall, LatencyStats.of(timed_cpu, "thread CPU time of the same calls")


def retime_latency(sim: ClosedLoopSimulation, rec: CycleRecord, picks: np.ndarray,
                   exact: bool = False, cpu: list[float] | None = None) -> LatencyStats:
    """Retimes (the limit-change replan) timed at the sampled cycles ``picks`` of the run:
    each from the reference in force there, with the filter's state of that cycle, as the
    loop's filter makes it: the set held scaled into the new limits at once, a complete
    plan under them from the next setpoint on (what ``step()`` does); with ``exact`` the
    exact controllable sets computed beside the loop instead (what the worker does)."""
    online_config = sim.online_config
    samples = []
    for k in picks:
        reference, acc = rec.references[rec.reference_index[k]]
        spec = replace(sim.config.spec, acceleration_max_rad_s2=acc)
        scaling = AdaptiveScalingFilter(reference, spec, online_config.filter,
                                        model=sim.planning_model)
        scaling.defer_capacity(True)
        scaling.sigma = float(rec.sigma[k])
        scaling.rate = float(rec.rate[k])
        limits = np.array(rec.limits_in_use[k])
        start, cpu_start = time.perf_counter(), time.thread_time()
        scaling.set_limits(limits * 0.999)
        scaling.retime(online_config.reference_rate_max)
        in_step = time.perf_counter() - start
        if cpu is not None:
            cpu.append(time.thread_time() - cpu_start)
        request = scaling.capacity_request
        if exact and request is not None:
            start = time.perf_counter()
            request.compute()
            samples.append(time.perf_counter() - start)
        elif not exact:
            samples.append(in_step)
    if exact:
        return LatencyStats.of(samples, f"{len(samples)} exact controllable sets (with and "
                                        "without the margin) after a retime, computed "
                                        "beside the loop, at commanded states of the run")
    return LatencyStats.of(samples, f"{len(picks)} retimes ({ReplanMethod.RETIME.value}: "
                                    "new limits + the set held scaled into them, a "
                                    "complete plan from the next setpoint; the exact set "
                                    "follows from the worker) at commanded states of the "
                                    "run")


def exact_set_latency(sim: ClosedLoopSimulation, rec: CycleRecord) -> LatencyStats | None:
    """limit-drop: the worker's exact controllable sets after a retime, timed at
    ``latency_samples`` moving cycles of the run; None in the other scenarios."""
    if sim.config.scenario is not Scenario.LIMIT_DROP or sim.config.latency_samples == 0:
        return None
    picks = _sampled_cycles(rec, sim.config.latency_samples)
    return None if picks is None else retime_latency(sim, rec, picks, exact=True)


__all__ = ["exact_set_latency", "retime_latency", "shadow_replan_latency", "step_latencies"]
