"""The path a fair path-following baseline runs on: the fastest user spline inside the range.

A toppra (or Drake) user planning rest-to-rest motion through waypoints builds a cubic
spline (scipy ``CubicSpline``: clamped or not-a-knot, knots uniform or by chord length)
and keeps the plan only when it stays inside the position range (a time law cannot move
the path back inside). :func:`user_spline_candidates` gives the four splines with their
exact range excess; :func:`fastest_in_range` picks, among planned candidates, the shortest
one that stays inside, or, when none does, the shortest of all with its excess stated.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar

from ctc.core.path import USER_SPLINES, UserSpline, path_range_excess, user_spline_path
from ctc.core.problem import PlanningProblem

T = TypeVar("T")


@dataclass(frozen=True, eq=False)
class SplineCandidate:
    """One user spline through the problem's waypoints, as a problem with that path, and
    how far [rad] the spline leaves the position range at worst (<= 0 inside, exact)."""

    spline: UserSpline
    problem: PlanningProblem
    range_excess_rad: float

    @property
    def label(self) -> str:
        return self.spline.label

    @property
    def in_range(self) -> bool:
        return self.range_excess_rad <= self.problem.spec.tolerance.position_rad


def user_spline_candidates(problem: PlanningProblem,
                           splines: Sequence[UserSpline] = USER_SPLINES
                           ) -> tuple[SplineCandidate, ...]:
    """Each user spline through the problem's distinct waypoints, with its range excess."""
    q, _ = problem.distinct_waypoints()
    out = []
    for spline in splines:
        path = user_spline_path(q, spline)
        out.append(SplineCandidate(spline, dataclasses.replace(problem, path=path),
                                   path_range_excess(path, problem.spec)))
    return tuple(out)


@dataclass(frozen=True, eq=False)
class SplineChoice(Generic[T]):
    """The chosen candidate and its outcome, and every planned outcome by label."""

    candidate: SplineCandidate
    outcome: T
    outcomes: dict[str, T]

    @property
    def in_range(self) -> bool:
        """False when no candidate both stays inside and plans: the shortest of all is shown."""
        return self.candidate.in_range

    def summary(self, duration: Callable[[T], float | None]) -> dict[str, object]:
        """What a row says about its path: which spline, inside or not, the others."""
        return {"spline": self.candidate.label, "in_range": self.in_range,
                "range_excess_rad": self.candidate.range_excess_rad,
                "spline_durations_s": {k: duration(v) for k, v in self.outcomes.items()}}

    def describe(self) -> str:
        """One line: which spline, and whether it stays inside the position range."""
        if self.in_range:
            return (f"{self.candidate.label}, the shortest of the user splines that stay "
                    "inside the position range")
        return (f"{self.candidate.label}: no user spline stays inside the position range; "
                f"the shortest is shown, leaving it by {self.candidate.range_excess_rad:.3g} "
                "rad")


def _shortest(pool: Sequence[SplineCandidate], outcomes: Mapping[str, T],
              duration: Callable[[T], float | None]) -> SplineCandidate | None:
    timed = [(d, i) for i, c in enumerate(pool)
             if (d := duration(outcomes[c.label])) is not None]
    return pool[min(timed)[1]] if timed else None


def fastest_in_range(candidates: Sequence[SplineCandidate], plan: Callable[[SplineCandidate], T],
                     duration: Callable[[T], float | None]) -> SplineChoice[T]:
    """Plan the in-range candidates and keep the shortest that planned; when none is in
    range (or none of those planned), plan the others too and keep the shortest of all.

    ``duration`` gives an outcome's duration [s], None when the planner failed; when
    every outcome failed the first candidate's failure is kept.
    """
    inside = [c for c in candidates if c.in_range]
    outcomes = {c.label: plan(c) for c in inside}
    best = _shortest(inside, outcomes, duration)
    if best is None:
        outcomes.update({c.label: plan(c) for c in candidates
                         if c.label not in outcomes})
        best = _shortest(candidates, outcomes, duration) or candidates[0]
    return SplineChoice(best, outcomes[best.label], outcomes)
