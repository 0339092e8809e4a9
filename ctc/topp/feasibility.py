"""The planners' own limit check of a finished trajectory (before it is returned).

Planners in ``ctc`` may not import ``verification`` (it sits above them), and the
verification suite must not trust how planners build trajectories, so this is a second,
independent implementation with a planner's needs: fast, conservative, and returning the
figures a planner acts on (the worst ratio of each limit and where it occurs).

Kinematic limits are checked exactly per polynomial segment (end values and real roots of
the next derivative). The velocity-derated bound |qdd_i| + k_i ||qd|| <= a_i,0 is checked
with a conservative bound per segment (max |qdd_i| + k_i * ||max |qd_j| ||), so a pass is a
proof. Torque is sampled at ``torque_rate_hz`` and at every break.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ctc.core.polynomial import derivative_coefficients
from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from ur5e.model import UR5eModel


@dataclass(frozen=True)
class LimitRatio:
    """Peak |value| / limit of one kind of limit, and where it occurs."""

    name: str
    ratio: float
    joint: int
    time_s: float


@dataclass(frozen=True)
class FeasibilityReport:
    """Every checked limit's peak ratio; ``ok`` when none exceeds 1 beyond tolerance."""

    ratios: tuple[LimitRatio, ...]
    ok: bool
    excess: dict[str, float] = field(default_factory=dict)

    def ratio(self, name: str) -> float:
        """The peak ratio of the limit ``name``; 0 when it was not checked."""
        return next((r.ratio for r in self.ratios if r.name == name), 0.0)

    def worst(self) -> LimitRatio:
        return max(self.ratios, key=lambda r: r.ratio)

    def __repr__(self) -> str:
        body = ", ".join(f"{r.name}={r.ratio:.6f}" for r in self.ratios)
        return f"FeasibilityReport(ok={self.ok}, {body})"


def segment_abs_max(trajectory: JointTrajectory, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Exact max |d^order q/dt^order| per segment and joint (M, n), with its local time.

    Candidates are the segment ends and the real roots of the next derivative inside the
    segment; the roots are found for every (segment, joint) at once from companion matrices.
    """
    return coefficient_abs_max(trajectory.derivative_coefficients(order),
                               np.diff(trajectory.breaks_s))


def coefficient_abs_max(c: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`segment_abs_max` of segments with coefficients c (M, K+1, n), lowest power
    first, and lengths h (M,) [s]: each segment's figures depend on its own alone."""
    M, K1, n = c.shape
    candidates = [np.zeros((M, n)), np.broadcast_to(h[:, None], (M, n))]
    if K1 >= 3:
        dc = c[:, 1:, :] * np.arange(1, K1, dtype=float)[None, :, None]  # derivative
        candidates.extend(_real_roots(dc, h))
    times = np.stack(candidates, axis=-1)  # (M, n, C)
    values = _evaluate_local(c, times)
    idx = np.argmax(np.abs(values), axis=-1)
    best = np.take_along_axis(np.abs(values), idx[..., None], axis=-1)[..., 0]
    when = np.take_along_axis(times, idx[..., None], axis=-1)[..., 0]
    return best, when


def _evaluate_local(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Evaluate per-(segment, joint) ascending polynomials c (M, K+1, n) at x (M, n, C)."""
    out = np.broadcast_to(c[:, -1, :, None], x.shape).copy()
    for k in range(c.shape[1] - 2, -1, -1):
        out = out * x + c[:, k, :, None]
    return out


def _real_roots(dc: np.ndarray, h: np.ndarray) -> list[np.ndarray]:
    """Roots in (0, h) of each (segment, joint) polynomial dc (M, D+1, n), as candidates.

    Returns D arrays (M, n); entries without a real root in range are set to 0 (a segment
    end, already a candidate). Degrees up to 3 are solved in closed form (vectorised),
    higher ones from companion matrices; leading coefficients that vanish reduce the degree.
    """
    M, D1, n = dc.shape
    D = D1 - 1
    polys = np.transpose(dc, (0, 2, 1)).reshape(M * n, D1)  # ascending
    h_rep = np.repeat(h, n)
    out = np.zeros((M * n, D))
    scale = np.max(np.abs(polys), axis=1)
    scale[scale == 0.0] = 1.0
    normalized = polys / scale[:, None]
    effective = np.zeros(M * n, dtype=int)
    for d in range(D, 0, -1):
        mask = (effective == 0) & (np.abs(normalized[:, d]) > 1e-13)
        effective[mask] = d
    for d in range(1, D + 1):
        rows = np.flatnonzero(effective == d)
        if rows.size == 0:
            continue
        roots = _roots_of_degree(normalized[rows, : d + 1])
        ok = np.isfinite(roots) & (roots > 0.0) & (roots < h_rep[rows, None])
        out[rows, :d] = np.where(ok, roots, 0.0)
    return [out[:, j].reshape(M, n) for j in range(D)]


def _roots_of_degree(p: np.ndarray) -> np.ndarray:
    """Real roots (P, d) of ascending polynomials p (P, d+1) with p[:, d] != 0; NaN if none."""
    d = p.shape[1] - 1
    if d == 1:
        return (-p[:, 0] / p[:, 1])[:, None]
    if d == 2:
        c, b, a = p[:, 0], p[:, 1], p[:, 2]
        disc = b * b - 4.0 * a * c
        sq = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
        q = -0.5 * (b + np.copysign(sq, b))
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.stack([q / a, c / q], axis=1)
    if d == 3:
        return _cubic_roots(p)
    companion = np.zeros((p.shape[0], d, d))
    companion[:, 1:, :-1] = np.eye(d - 1)
    companion[:, :, -1] = -p[:, :d] / p[:, d:d + 1]
    roots = np.linalg.eigvals(companion)
    real = np.abs(roots.imag) <= 1e-7 * np.maximum(1.0, np.abs(roots.real))
    return np.where(real, roots.real, np.nan)


def _cubic_roots(p: np.ndarray) -> np.ndarray:
    """Real roots (P, 3) of cubics (trigonometric / Cardano), polished by Newton steps."""
    a = p[:, 2] / p[:, 3]
    b = p[:, 1] / p[:, 3]
    c = p[:, 0] / p[:, 3]
    # depressed cubic t^3 + P t + Q with x = t - a/3
    P = b - a * a / 3.0
    # cubes as products: numpy's pow takes a slow path on negative bases (~1 us each)
    Q = 2.0 * (a * a * a) / 27.0 - a * b / 3.0 + c
    third = P / 3.0
    disc = (Q / 2.0) ** 2 + third * third * third
    roots = np.full((p.shape[0], 3), np.nan)
    three = disc < 0.0
    if np.any(three):
        Pm, Qm = P[three], Q[three]
        r = np.sqrt(-Pm / 3.0)
        phi = np.arccos(np.clip(-Qm / (2.0 * (r * r * r)), -1.0, 1.0))
        for k in range(3):
            roots[three, k] = 2.0 * r * np.cos((phi + 2.0 * np.pi * k) / 3.0)
    one = ~three
    if np.any(one):
        sq = np.sqrt(disc[one])
        roots[one, 0] = np.cbrt(-Q[one] / 2.0 + sq) + np.cbrt(-Q[one] / 2.0 - sq)
    roots = roots - (a / 3.0)[:, None]
    for _ in range(2):
        f = ((roots + a[:, None]) * roots + b[:, None]) * roots + c[:, None]
        df = (3.0 * roots + 2.0 * a[:, None]) * roots + b[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(np.abs(df) > 1e-300, f / df, 0.0)
        roots = roots - np.nan_to_num(step)
    return roots


def _ratio(name: str, values: np.ndarray, limits: np.ndarray, when: np.ndarray,
           starts: np.ndarray) -> LimitRatio:
    ratio = values / limits[None, :]
    seg, joint = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    return LimitRatio(name, float(ratio[seg, joint]), int(joint),
                      float(starts[seg] + when[seg, joint]))


def check_trajectory(trajectory: JointTrajectory, spec: ConstraintSpec,
                     model: UR5eModel | None = None, torque_rate_hz: float = 2000.0,
                     ) -> FeasibilityReport:
    """Peak ratios of every limit in ``spec``; torque needs ``model`` (with the payload)."""
    starts = trajectory.breaks_s[:-1]
    ratios: list[LimitRatio] = []
    tol = spec.tolerance
    excess: dict[str, float] = {}

    q_c = trajectory.coefficients
    q_lo, q_hi = polynomial_range(trajectory.breaks_s, q_c)
    span = spec.position_max_rad - spec.position_min_rad
    below = (spec.position_min_rad[None, :] - q_lo) / span[None, :]
    above = (q_hi - spec.position_max_rad[None, :]) / span[None, :]
    over = np.maximum(below, above)
    seg, joint = np.unravel_index(int(np.argmax(over)), over.shape)
    # position "ratio": 1 + how far outside, as a fraction of the range
    ratios.append(LimitRatio("position", float(1.0 + over[seg, joint]), int(joint),
                             float(starts[seg])))
    excess["position"] = float(np.max(np.maximum(spec.position_min_rad[None, :] - q_lo,
                                                 q_hi - spec.position_max_rad[None, :])))

    vmax, vwhen = segment_abs_max(trajectory, 1)
    ratios.append(_ratio("velocity", vmax, spec.velocity_max_rad_s, vwhen, starts))
    excess["velocity"] = float(np.max(vmax - spec.velocity_max_rad_s[None, :]))
    amax, awhen = segment_abs_max(trajectory, 2)
    ratios.append(_ratio("acceleration", amax, spec.acceleration_max_rad_s2, awhen, starts))
    excess["acceleration"] = float(np.max(amax - spec.acceleration_max_rad_s2[None, :]))
    if spec.has_derating:
        speed_bound = np.linalg.norm(vmax, axis=1)  # >= max ||qd|| on the segment
        derated = amax + spec.velocity_derating_per_s[None, :] * speed_bound[:, None]
        ratios.append(_ratio("derated_acceleration", derated, spec.acceleration_max_rad_s2,
                             awhen, starts))
        excess["derated_acceleration"] = float(
            np.max(derated - spec.acceleration_max_rad_s2[None, :]))
    if spec.jerk_max_rad_s3 is not None:
        jmax, jwhen = segment_abs_max(trajectory, 3)
        ratios.append(_ratio("jerk", jmax, spec.jerk_max_rad_s3, jwhen, starts))
        excess["jerk"] = float(np.max(jmax - spec.jerk_max_rad_s3[None, :]))
    if spec.torque_max_Nm is not None and model is not None:
        ratios.append(torque_ratio(trajectory, spec.torque_max_Nm, model, torque_rate_hz))
        excess["torque"] = (ratios[-1].ratio - 1.0) * float(spec.torque_max_Nm[ratios[-1].joint])

    allowed = {"position": tol.position_rad, "velocity": tol.velocity_rad_s,
               "acceleration": tol.acceleration_rad_s2,
               "derated_acceleration": tol.acceleration_rad_s2, "jerk": tol.jerk_rad_s3,
               "torque": tol.torque_Nm}
    ok = all(value <= allowed[name] for name, value in excess.items())
    return FeasibilityReport(tuple(ratios), ok, excess)


def polynomial_range(breaks: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact min and max per segment and channel (M, n) of a piecewise polynomial."""
    h = np.diff(breaks)
    M, K1, n = c.shape
    candidates = [np.zeros((M, n)), np.broadcast_to(h[:, None], (M, n))]
    if K1 >= 3:
        candidates.extend(_real_roots(derivative_coefficients(c, 1), h))
    times = np.stack(candidates, axis=-1)
    values = _evaluate_local(c, times)
    return values.min(axis=-1), values.max(axis=-1)


def torque_ratio(trajectory: JointTrajectory, torque_max_Nm: np.ndarray, model: UR5eModel,
                 rate_hz: float) -> LimitRatio:
    """Peak |tau|/tau_max over samples at ``rate_hz`` plus every break."""
    t = np.union1d(trajectory.sample_times(rate_hz), trajectory.breaks_s)
    tau = model.inverse_dynamics_batch(trajectory.position(t), trajectory.velocity(t),
                                       trajectory.acceleration(t))
    ratio = np.abs(tau) / torque_max_Nm[None, :]
    k, joint = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    return LimitRatio("torque", float(ratio[k, joint]), int(joint), float(t[k]))
