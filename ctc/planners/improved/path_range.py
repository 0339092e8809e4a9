"""Whether a planned path stays inside the joints' position range, and how to keep it there.

A time law cannot change where a path goes, so the position range is checked on the path
itself, before retiming (exact per segment: each segment's extrema are its end values and
the real roots of its derivative).

A searched reference may overshoot a range end between two waypoints that lie near it.
:func:`keep_inside_range` then limits the offending joint's waypoint derivatives so that
joint moves monotonically across the segment, and repeats until the path is inside. This
always terminates inside the range: a quintic Hermite segment of one joint from q0 to q1
with zero second derivatives at both ends and end slopes alpha (q1 - q0) / h and
beta (q1 - q0) / h, alpha and beta in [0, 1], is monotone (its derivative is
(1 - t)^2 (30 t^2 + alpha (1 + 2 t - 15 t^2)) + beta t^2 (-12 + 28 t - 15 t^2) + ...,
nonnegative on [0, 1] for such alpha, beta; checked exactly in the tests for [0, 2]), so it
never leaves [min(q0, q1), max(q0, q1)], and each round makes at least one more
(waypoint, joint) pair safe. Where every joint ends with zero slope at an interior
waypoint the arm stops there and the path is split (each piece then runs rest to rest).
"""

from __future__ import annotations

import itertools

import numpy as np

from ctc.core import polynomial
from ctc.core.path import JointPath, path_from_hermite, segment_range_excess
from ctc.core.spec import ConstraintSpec
from ctc.errors import PlanningError
from ctc.planners.base import PlanStatus
from ctc.planners.improved.path_memo import PathMemo

Piece = tuple[JointPath, dict[str, float]]
# An interior waypoint where every joint's path slope is at most this is a stop.
STOP_SLOPE = 1e-9


def _memo_excess(path: JointPath, spec: ConstraintSpec, memo: PathMemo | None) -> np.ndarray:
    """(M, n) how far [rad] each segment of each joint leaves the range (<= 0 inside), looked
    up in ``memo`` for a path (and range) met before."""
    if memo is None:
        return segment_range_excess(path, spec)
    limits = (spec.position_min_rad.tobytes(), spec.position_max_rad.tobytes())
    return memo.get("range", path, limits, lambda: segment_range_excess(path, spec))


def memo_range_excess(path: JointPath, spec: ConstraintSpec,
                      memo: PathMemo | None = None) -> float:
    """How far [rad] the path leaves the position range at worst (<= 0 inside)."""
    return float(np.max(_memo_excess(path, spec, memo)))


def hull_inside_range(path: JointPath, spec: ConstraintSpec,
                      memo: PathMemo | None = None) -> bool:
    """Whether every segment's Bernstein hull (:func:`ctc.core.polynomial.bernstein_hull`)
    lies inside the position range widened by its tolerance: then the exact extrema (the
    roots of the derivative, evaluated with far less rounding than the hull's slack) are
    inside it too and need not be computed; a False says nothing. Kept in ``memo``."""
    def inside() -> bool:
        lo, hi = polynomial.bernstein_hull(path.breaks, path.coefficients)
        tol = spec.tolerance.position_rad
        return bool(np.all(lo >= spec.position_min_rad[None, :] - tol)
                    and np.all(hi <= spec.position_max_rad[None, :] + tol))

    if memo is None:
        return inside()
    limits = (spec.position_min_rad.tobytes(), spec.position_max_rad.tobytes(),
              spec.tolerance.position_rad)
    return memo.get("hull", path, limits, inside)


def memo_leaves_range(path: JointPath, spec: ConstraintSpec,
                      memo: PathMemo | None = None) -> bool:
    """Whether the path leaves the position range by more than the tolerance (exact: a
    path whose hull is inside is inside, any other is judged on its exact extrema)."""
    if hull_inside_range(path, spec, memo):
        return False
    return memo_range_excess(path, spec, memo) > spec.tolerance.position_rad


def check_path_range(path: JointPath, spec: ConstraintSpec, planner: str,
                     memo: PathMemo | None = None) -> None:
    """Raise :class:`PlanningError` naming joint and segment where the path leaves the range."""
    if hull_inside_range(path, spec, memo):
        return
    worst = _memo_excess(path, spec, memo)
    if np.max(worst) > spec.tolerance.position_rad:
        seg, joint = np.unravel_index(int(np.argmax(worst)), worst.shape)
        raise PlanningError(
            f"the path leaves joint {joint + 1}'s position range by {worst[seg, joint]:.3g} rad "
            f"between waypoints {seg} and {seg + 1}", planner=planner,
            status=PlanStatus.INFEASIBLE,
            details={"joint": int(joint), "segment": int(seg),
                     "excess_rad": float(worst[seg, joint])})


def _rest_end(boundary: dict[str, float], end: str) -> bool:
    """Whether the path may be re-aimed at this end: the arm is at rest there with zero
    acceleration, so the path's slope there only sets a direction."""
    return boundary[f"{end}_speed"] == 0.0 and boundary[f"{end}_acceleration"] == 0.0


def _safe_slopes(chord_slope: np.ndarray, v: np.ndarray, free_ends: tuple[bool, bool]
                 ) -> np.ndarray:
    """(N, n) waypoint slopes that keep every joint monotone on both adjacent segments.

    Inside: the slope clipped to [0, min of the two chord slopes] in their common
    direction, zero where the joint turns (or rests) at the waypoint. At a free (rest) end:
    the adjacent chord slope; at a fixed end: the slope it has.
    """
    left, right = chord_slope[:-1], chord_slope[1:]
    direction = np.where(np.sign(left) == np.sign(right), np.sign(left), 0.0)
    cap = np.minimum(np.abs(left), np.abs(right))
    inner = direction * np.clip(v[1:-1] * direction, 0.0, cap)
    first = chord_slope[:1] if free_ends[0] else v[:1]
    last = chord_slope[-1:] if free_ends[1] else v[-1:]
    return np.vstack([first, inner, last])


def _repair_once(s: np.ndarray, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                 spec: ConstraintSpec, free_ends: tuple[bool, bool], planner: str
                 ) -> tuple[JointPath, bool]:
    """One round: the path from the waypoint derivatives, and whether it is inside the
    range; when it is not, the offending joints' derivatives are made safe in place."""
    path = path_from_hermite(s, q, v, a)
    excess = segment_range_excess(path, spec)
    bad = excess > spec.tolerance.position_rad
    if not bad.any():
        return path, True
    safe = _safe_slopes(np.diff(q, axis=0) / np.diff(s)[:, None], v, free_ends)
    mask = np.zeros(q.shape, dtype=bool)
    mask[:-1] |= bad
    mask[1:] |= bad
    if not free_ends[0]:
        mask[0] = False
    if not free_ends[1]:
        mask[-1] = False
    changed = mask & ((v != safe) | (a != 0.0))
    if not changed.any():
        seg, joint = np.unravel_index(int(np.argmax(excess)), excess.shape)
        raise PlanningError(
            f"joint {joint + 1} leaves its position range by {excess[seg, joint]:.3g} rad "
            f"between waypoints {seg} and {seg + 1}, and the stated boundary motion leaves "
            "no path that stays inside", planner=planner, status=PlanStatus.INFEASIBLE,
            details={"joint": int(joint), "segment": int(seg),
                     "excess_rad": float(excess[seg, joint])})
    v[mask] = safe[mask]
    a[mask] = 0.0
    for k, free in ((0, free_ends[0]), (-1, free_ends[1])):
        if free and np.max(np.abs(v[k])) <= STOP_SLOPE:  # keep a rest end's direction
            v[k], a[k] = safe[k], 0.0
    return path, False


def _split_at_stops(s: np.ndarray, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                    boundary: dict[str, float]) -> list[tuple[slice, dict[str, float]]]:
    """Waypoint ranges of the pieces between interior stops, each with its boundary."""
    stops = [k for k in range(1, s.size - 1) if np.max(np.abs(v[k])) <= STOP_SLOPE]
    bounds = [0, *stops, s.size - 1]
    out = []
    for i, (lo, hi) in enumerate(itertools.pairwise(bounds)):
        b = {"start_speed": 0.0, "start_acceleration": 0.0, "end_speed": 0.0,
             "end_acceleration": 0.0}
        if i == 0:
            b["start_speed"], b["start_acceleration"] = (boundary["start_speed"],
                                                         boundary["start_acceleration"])
        if i == len(bounds) - 2:
            b["end_speed"], b["end_acceleration"] = (boundary["end_speed"],
                                                     boundary["end_acceleration"])
        out.append((slice(lo, hi + 1), b))
    return out


def keep_inside_range(path: JointPath, boundary: dict[str, float], spec: ConstraintSpec,
                      planner: str, memo: PathMemo | None = None) -> list[Piece]:
    """``path`` (a C2 quintic through waypoints at its breaks) as pieces inside the range.

    A path inside the range is returned unchanged. Otherwise the offending joints' slopes
    and second derivatives at the waypoints of offending segments are limited (see the
    module docstring) until the path is inside; it still passes every waypoint and is C2
    (the waypoint derivatives are shared by both adjacent segments). Where the arm has
    to stop at an interior waypoint the path is split there. Raises
    :class:`PlanningError` (INFEASIBLE, naming joint and segment) only when a stated
    moving or accelerating boundary state leaves no path inside. ``memo`` keeps the range
    check of a path met before.
    """
    if not memo_leaves_range(path, spec, memo):
        return [(path, boundary)]
    s = path.breaks
    q, v, a = (path.evaluate(s, order) for order in (0, 1, 2))
    free = (_rest_end(boundary, "start"), _rest_end(boundary, "end"))
    for _ in range(q.size + 1):
        repaired, inside = _repair_once(s, q, v, a, spec, free, planner)
        if inside:
            break
    else:  # pragma: no cover - each round makes one more derivative safe (module docstring)
        raise PlanningError("the range repair did not converge", planner=planner,
                            status=PlanStatus.INFEASIBLE)
    pieces = _split_at_stops(s, q, v, a, boundary)
    if len(pieces) == 1:
        return [(repaired, boundary)]
    out: list[Piece] = []
    for span, piece_boundary in pieces:
        ps, pq, pv, pa = s[span] - s[span][0], q[span], v[span].copy(), a[span].copy()
        chord = np.diff(pq, axis=0) / np.diff(ps)[:, None]
        for end, k in (("start", 0), ("end", -1)):
            if _rest_end(piece_boundary, end) and np.max(np.abs(pv[k])) <= STOP_SLOPE:
                pv[k], pa[k] = chord[k], 0.0  # a regular direction at the new stop
        out.extend(keep_inside_range(path_from_hermite(ps, pq, pv, pa), piece_boundary,
                                     spec, planner))
    return out
