"""The problems ``ctc bench`` plans: Table 1 under every scenario, and fixed-seed random sets.

Every set is a pure function of its seed, so two runs (or two machines) plan the same
problems. The random generators are the benchmark's own (they follow the idea of the
test suite's invariant tasks but do not import from the tests):

* :func:`random_task`: ``numpy.random.default_rng(seed)`` draws, in this order, derating
  on or off (1/2 each), a payload on or off (1/2 each), then per joint a position
  half-range U(0.6, 2.5) rad around a centre U(-0.5, 0.5) * half-range, a speed limit
  U(1, 3.14) rad/s, an acceleration limit U(3, 40) rad/s^2, a derating k U(0.05, 0.4) /s
  (when on) and a payload U(0.5, 5) kg (when on), the UR5e effort limits as torque limits;
  then 2 to 8 waypoints from :func:`random_waypoints` (a second stream of the same seed).
  Half of :func:`random_tasks` (the odd offsets) are near-limit tasks.
* :func:`random_waypoints`: each joint uniform in the inner 80% of its range; in a
  near-limit set, at every waypoint two or three joints (drawn) sit within 1-8% of the
  range width from one of their range ends (end and distance drawn per joint).
* :func:`single_move`: a rest-to-rest move between two configurations drawn uniformly in
  the inner 80% of Table 2's ranges (``table2``: torque limits present, they do not bind at
  6.28 rad/s^2).
* :func:`random_walk_waypoints`: the scaling sweep's waypoints: from the middle of the
  ranges, each step U(-0.25, 0.25) of each joint's range, clipped to the inner 70%.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import Enum

import numpy as np

from ctc.core.problem import PlanningProblem
from ctc.core.spec import BuiltinSpec, ConstraintSpec, builtin_spec
from ctc.core.waypoints import TABLE1, Waypoints
from ctc.errors import ConfigError
from ur5e.parameters import EFFORT_LIMITS_NM

# The jerk limit of the seed's jerk-limited Table 1 variant (ruckig's jerk-limited optimum
# of Table 1 under table2 at this limit lasts 1.032 s).
TABLE1_JERK_RAD_S3 = 200.0
RANDOM_TASK_SEED = 8000
SINGLE_MOVE_SEED = 8100
WALK_SEED = 8200


class ProblemGroup(Enum):
    """Which set a benchmark problem belongs to."""

    TABLE1 = "table1"
    RANDOM = "random"
    SINGLE_MOVE = "single_move"


@dataclass(frozen=True, eq=False)
class BenchProblem:
    """One benchmark problem: a name, its set, the problem and the seed that made it."""

    name: str
    group: ProblemGroup
    problem: PlanningProblem
    seed: int | None = None
    description: str = ""

    @property
    def spec(self) -> ConstraintSpec:
        return self.problem.spec

    def __repr__(self) -> str:
        return (f"BenchProblem({self.name!r}, group={self.group.value}, "
                f"spec={self.spec.name!r}, waypoints={self.problem.waypoints.count})")


def kinematic_only(spec: ConstraintSpec) -> ConstraintSpec:
    """``spec`` without its torque limits (named ``<name>-kinematic``)."""
    return replace(spec, torque_max_Nm=None, name=f"{spec.name}-kinematic",
                   description=f"{spec.name} without torque limits (kinematic limits only)")


def table1_problems() -> tuple[BenchProblem, ...]:
    """Table 1 under every shipped spec, kinematic-only table2, and table2 + jerk 200."""
    out = [BenchProblem(f"table1/{b.value}", ProblemGroup.TABLE1,
                        PlanningProblem(TABLE1, builtin_spec(b)),
                        description=f"Table 1 under the shipped {b.value!r} spec")
           for b in BuiltinSpec]
    table2 = builtin_spec(BuiltinSpec.TABLE2)
    out.append(BenchProblem("table1/table2-kinematic", ProblemGroup.TABLE1,
                            PlanningProblem(TABLE1, kinematic_only(table2)),
                            description="Table 1 under table2 without torque limits (the "
                                        "peers' usual setting)"))
    jerk = replace(table2.with_overrides(jerk_max_rad_s3=TABLE1_JERK_RAD_S3),
                   name=f"table2-jerk{TABLE1_JERK_RAD_S3:g}")
    out.append(BenchProblem(f"table1/{jerk.name}", ProblemGroup.TABLE1,
                            PlanningProblem(TABLE1, jerk),
                            description=f"Table 1 under table2 with jerk_max "
                                        f"{TABLE1_JERK_RAD_S3:g} rad/s^3"))
    return tuple(out)


def random_spec(rng: np.random.Generator, *, derating: bool, payload: bool) -> ConstraintSpec:
    """Random limits in sane ranges (see the module docstring for the distributions)."""
    half_range = rng.uniform(0.6, 2.5, 6)
    centre = rng.uniform(-0.5, 0.5, 6) * half_range
    vmax = rng.uniform(1.0, 3.14, 6)
    amax = rng.uniform(3.0, 40.0, 6)
    k = rng.uniform(0.05, 0.4, 6) if derating else None
    mass = float(rng.uniform(0.5, 5.0)) if payload else 0.0
    flags = "+".join(x for x, on in (("derated", derating), ("payload", payload)) if on)
    return ConstraintSpec(
        position_min_rad=centre - half_range, position_max_rad=centre + half_range,
        velocity_max_rad_s=vmax, acceleration_max_rad_s2=amax,
        torque_max_Nm=EFFORT_LIMITS_NM.tolist(), velocity_derating_per_s=k,
        payload_kg=mass, name=f"random{'-' + flags if flags else ''}")


# A near-limit waypoint has this many joints (inclusive range) near a range end, each
# within this fraction of the range width from the end.
NEAR_LIMIT_JOINTS = (2, 3)
NEAR_LIMIT_FRACTION = (0.01, 0.08)
# The waypoints' own stream of a task's seed (the spec is drawn from the seed itself).
_WAYPOINT_STREAM = 1


def random_waypoints(seed: int, spec: ConstraintSpec, n_waypoints: int, *,
                     near_limits: bool = False) -> Waypoints:
    """``n_waypoints`` seeded waypoints inside ``spec``'s position ranges [rad].

    Every joint is uniform in the inner 80% of its range; with ``near_limits`` two or
    three joints of every waypoint instead lie 1-8% of the range width from one of their
    range ends. The same arguments give the same waypoints.
    """
    if not (isinstance(n_waypoints, int) and n_waypoints >= 2):
        raise ConfigError("random_waypoints", "n_waypoints", n_waypoints, "an integer >= 2")
    rng = np.random.default_rng([seed, _WAYPOINT_STREAM])
    lo, hi = spec.position_min_rad, spec.position_max_rad
    span = hi - lo
    q = lo + span * rng.uniform(0.1, 0.9, (n_waypoints, lo.size))
    if near_limits:
        for row in q:
            joints = rng.choice(lo.size, int(rng.integers(NEAR_LIMIT_JOINTS[0],
                                                          NEAR_LIMIT_JOINTS[1] + 1)),
                                replace=False)
            gap = rng.uniform(*NEAR_LIMIT_FRACTION, joints.size) * span[joints]
            at_top = rng.integers(2, size=joints.size).astype(bool)
            row[joints] = np.where(at_top, hi[joints] - gap, lo[joints] + gap)
    kind = "near" if near_limits else "random"
    return Waypoints(q, name=f"{kind}{seed}")


def random_task(seed: int, *, near_limits: bool = False) -> BenchProblem:
    """One random task (2 to 8 waypoints under a random spec) from ``seed``; with
    ``near_limits`` its waypoints hug the range ends (see :func:`random_waypoints`)."""
    rng = np.random.default_rng(seed)
    derating, payload = bool(rng.integers(2)), bool(rng.integers(2))
    spec = random_spec(rng, derating=derating, payload=payload)
    count = int(rng.integers(2, 9))
    waypoints = random_waypoints(seed, spec, count, near_limits=near_limits)
    kind = "near" if near_limits else "random"
    where = ", near the range ends" if near_limits else ""
    return BenchProblem(f"{kind}/{seed}", ProblemGroup.RANDOM, PlanningProblem(waypoints, spec),
                        seed, f"{count} waypoints under {spec.name}{where}")


def random_tasks(count: int, base_seed: int = RANDOM_TASK_SEED) -> tuple[BenchProblem, ...]:
    """``count`` random tasks with seeds base_seed, base_seed + 1, ...; the odd offsets
    are near-limit tasks, so half of them (rounded down) are."""
    return tuple(random_task(base_seed + i, near_limits=i % 2 == 1) for i in range(count))


def single_move(seed: int) -> BenchProblem:
    """A rest-to-rest move between two random configurations under ``table2``."""
    rng = np.random.default_rng(seed)
    spec = builtin_spec(BuiltinSpec.TABLE2)
    lo, hi = spec.position_min_rad, spec.position_max_rad
    q = lo + (hi - lo) * rng.uniform(0.1, 0.9, (2, 6))
    return BenchProblem(f"move/{seed}", ProblemGroup.SINGLE_MOVE,
                        PlanningProblem(Waypoints(q, name=f"move{seed}"), spec), seed,
                        "two random configurations under table2")


def single_moves(count: int, base_seed: int = SINGLE_MOVE_SEED) -> tuple[BenchProblem, ...]:
    """``count`` single moves with seeds base_seed, base_seed + 1, ..."""
    return tuple(single_move(base_seed + i) for i in range(count))


def random_walk_waypoints(count: int, spec: ConstraintSpec, seed: int = WALK_SEED
                          ) -> Waypoints:
    """``count`` waypoints of a random walk inside ``spec``'s ranges (the scaling sweep).

    The same seed gives the same walk, so a longer walk extends a shorter one.
    """
    rng = np.random.default_rng(seed)
    lo, hi = spec.position_min_rad, spec.position_max_rad
    span = hi - lo
    q = [lo + 0.5 * span]
    for _ in range(count - 1):
        q.append(np.clip(q[-1] + rng.uniform(-0.25, 0.25, span.size) * span,
                         lo + 0.15 * span, hi - 0.15 * span))
    return Waypoints(np.array(q), name=f"walk{count}")


def collinear_deviation_rad(waypoints: Waypoints) -> float:
    """How far [rad] the interior waypoints lie from the straight segment first -> last,
    visited in order (inf when they are out of order or beyond the ends)."""
    q = waypoints.positions_rad
    direction = q[-1] - q[0]
    length_sq = float(direction @ direction)
    if q.shape[0] == 2:
        return 0.0
    if length_sq == 0.0:
        return float("inf")
    u = (q[1:-1] - q[0]) @ direction / length_sq
    if np.any(np.diff(np.concatenate([[0.0], u, [1.0]])) < 0.0):
        return float("inf")
    off = q[1:-1] - q[0] - u[:, None] * direction[None, :]
    return float(np.max(np.abs(off)))
