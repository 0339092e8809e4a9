"""The improved CTC's reference trajectory and its dynamic critical function (Eq. 12).

A reference is one quintic per segment in time through the waypoints; its free decision
variables are the segment durations T_k and the interior waypoint velocities (the QPSO
searches them). Waypoint accelerations follow from the velocities (a central difference),
so the reference is C2. The dynamic critical function

    g_i(tau, t) = |qdd_i(tau, T)| / qdd_i,max(t) - 1,   qdd_i,max(t) = a_i,0 - k_i ||qd(t)||

(Eq. 12 with Eq. 9) and its velocity and jerk counterparts give, at every sample, the
slow-down factor at which the reference would just touch the limit; the largest over the
reference, times its duration, is the reference's critical duration, the QPSO's objective.
Everything here is vectorised over a whole swarm of candidate references.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ctc.core import polynomial
from ctc.core.path import JointPath
from ctc.core.spec import ConstraintSpec
from ctc.topp.critical import derated_acceleration_scale

POSITION_PENALTY = 1e3


@dataclass(frozen=True)
class ReferenceTask:
    """Waypoints (N, n) [rad] and boundary states (n,) a reference must meet."""

    waypoints_rad: np.ndarray
    start_velocity_rad_s: np.ndarray
    end_velocity_rad_s: np.ndarray
    start_acceleration_rad_s2: np.ndarray
    end_acceleration_rad_s2: np.ndarray

    @property
    def segments(self) -> int:
        return self.waypoints_rad.shape[0] - 1

    @property
    def joints(self) -> int:
        return self.waypoints_rad.shape[1]


def waypoint_accelerations(task: ReferenceTask, durations_s: np.ndarray,
                           velocities: np.ndarray) -> np.ndarray:
    """(P, N, n) waypoint accelerations: boundary values, central differences inside."""
    a = np.empty_like(velocities)
    a[:, 0] = task.start_acceleration_rad_s2
    a[:, -1] = task.end_acceleration_rad_s2
    if task.segments > 1:
        span = durations_s[:, :-1] + durations_s[:, 1:]
        a[:, 1:-1] = (velocities[:, 2:] - velocities[:, :-2]) / span[:, :, None]
    return a


def full_velocities(task: ReferenceTask, interior: np.ndarray) -> np.ndarray:
    """(P, N, n) waypoint velocities from the interior ones (P, N-2, n) and the boundaries."""
    P = interior.shape[0]
    start = np.broadcast_to(task.start_velocity_rad_s, (P, 1, task.joints))
    end = np.broadcast_to(task.end_velocity_rad_s, (P, 1, task.joints))
    return np.concatenate([start, interior, end], axis=1)


def segment_coefficients(task: ReferenceTask, durations_s: np.ndarray,
                         velocities: np.ndarray) -> np.ndarray:
    """(P, M, 6, n) quintic coefficients of each candidate reference's segments."""
    P, M = durations_s.shape
    n = task.joints
    acc = waypoint_accelerations(task, durations_s, velocities)
    q = np.broadcast_to(task.waypoints_rad, (P, M + 1, n))
    c = polynomial.quintic_hermite(
        durations_s.reshape(-1),
        q[:, :-1].reshape(-1, n), velocities[:, :-1].reshape(-1, n), acc[:, :-1].reshape(-1, n),
        q[:, 1:].reshape(-1, n), velocities[:, 1:].reshape(-1, n), acc[:, 1:].reshape(-1, n))
    return c.reshape(P, M, 6, n)


def _local_powers(tau: np.ndarray, h: np.ndarray) -> np.ndarray:
    """(P, M, S, 6) powers of the local time tau*h for tau (S,) in [0, 1]."""
    x = tau[None, None, :] * h[:, :, None]
    return x[..., None] ** np.arange(6)


def critical_durations(task: ReferenceTask, durations_s: np.ndarray,
                       velocities: np.ndarray, spec: ConstraintSpec,
                       samples_per_segment: int) -> np.ndarray:
    """(P,) critical duration of each candidate: its length times its critical scale.

    Candidates leaving the position range are penalised by how far they leave it, so the
    swarm is pushed back inside (position does not change with a time scale).
    """
    c = segment_coefficients(task, durations_s, velocities)  # (P, M, 6, n)
    tau = np.linspace(0.0, 1.0, samples_per_segment)
    X = _local_powers(tau, durations_s)  # (P, M, S, 6)
    k = np.arange(6, dtype=float)
    d1 = c[:, :, 1:, :] * k[1:, None]
    d2 = d1[:, :, 1:, :] * k[1:-1, None]
    q = np.matmul(X, c)
    qd = np.matmul(X[..., :5], d1)
    qdd = np.matmul(X[..., :4], d2)
    speed = np.linalg.norm(qd, axis=-1, keepdims=True)
    scale = np.maximum(np.abs(qd) / spec.velocity_max_rad_s,
                       derated_acceleration_scale(speed, np.abs(qdd),
                                                  spec.acceleration_max_rad_s2,
                                                  spec.velocity_derating_per_s))
    if spec.jerk_max_rad_s3 is not None:
        d3 = d2[:, :, 1:, :] * k[1:-2, None]
        qddd = np.matmul(X[..., :3], d3)
        scale = np.maximum(scale, np.cbrt(np.abs(qddd) / spec.jerk_max_rad_s3))
    lam = scale.reshape(scale.shape[0], -1).max(axis=1)
    span = spec.position_max_rad - spec.position_min_rad
    outside = np.maximum(spec.position_min_rad - q, q - spec.position_max_rad) / span
    excess = np.maximum(outside.reshape(outside.shape[0], -1).max(axis=1), 0.0)
    total = durations_s.sum(axis=1)
    return lam * total * (1.0 + POSITION_PENALTY * excess)


def path_time_estimates(task: ReferenceTask, durations_s: np.ndarray,
                        velocities: np.ndarray, spec: ConstraintSpec,
                        samples_per_segment: int) -> np.ndarray:
    """(P,) estimated time-optimal traversal time of each candidate's path.

    Along each candidate's path (sampled per segment) the arc length sigma, the unit tangent
    u and the curvature kappa = d2q/dsigma2 give a maximum speed curve from the velocity
    limits and the dynamic (Eq. 9) acceleration limits acting on the curvature,
    b <= min_i min((v_i/u_i)^2, b: |kappa_i| b + k_i sqrt(b) <= a_i,0), and a tangential
    acceleration budget min_i a_i,0/|u_i|. Forward and backward passes under that budget are
    running minima (vectorised over the swarm), and the time follows from b = sigma_dot^2.
    The critical time law this estimates is what the retiming computes exactly; it makes the
    swarm prefer paths that can be traversed fast, not references that happen to be timed
    well. Candidates leaving the position range are penalised as in
    :func:`critical_durations`.
    """
    c = segment_coefficients(task, durations_s, velocities)  # (P, M, 6, n)
    P = durations_s.shape[0]
    tau = np.linspace(0.0, 1.0, samples_per_segment)
    X = _local_powers(tau, durations_s)
    k = np.arange(6, dtype=float)
    d1 = c[:, :, 1:, :] * k[1:, None]
    d2 = d1[:, :, 1:, :] * k[1:-1, None]
    q = np.matmul(X, c)
    dq = np.matmul(X[..., :5], d1)
    ddq = np.matmul(X[..., :4], d2)
    t_local = tau[None, None, :] * durations_s[:, :, None]
    offsets = np.concatenate([np.zeros((P, 1)), np.cumsum(durations_s, axis=1)[:, :-1]], axis=1)
    t = (offsets[:, :, None] + t_local).reshape(P, -1)
    dq = dq.reshape(P, -1, task.joints)
    ddq = ddq.reshape(P, -1, task.joints)
    raw_speed = np.linalg.norm(dq, axis=-1)
    sigma = np.concatenate([np.zeros((P, 1)), np.cumsum(
        0.5 * (raw_speed[:, 1:] + raw_speed[:, :-1]) * np.diff(t, axis=1), axis=1)], axis=1)
    # At a rest end the tangent vanishes; use the geometry of the neighbouring sample there.
    still = raw_speed <= 1e-9 * np.maximum(raw_speed.max(axis=1, keepdims=True), 1e-300)
    still[:, 1:-1] = False
    for col, nb in ((0, 1), (-1, -2)):
        dq[:, col] = np.where(still[:, col, None], dq[:, nb], dq[:, col])
        ddq[:, col] = np.where(still[:, col, None], ddq[:, nb], ddq[:, col])
    speed = np.maximum(np.linalg.norm(dq, axis=-1), 1e-12)
    u = dq / speed[..., None]
    along = np.sum(u * ddq, axis=-1, keepdims=True)
    kappa = np.abs((ddq - u * along) / (speed**2)[..., None])
    a0, kd = spec.acceleration_max_rad_s2, spec.velocity_derating_per_s
    with np.errstate(divide="ignore", invalid="ignore"):
        b_vel = np.where(np.abs(u) > 1e-12, (spec.velocity_max_rad_s / np.abs(u)) ** 2, np.inf)
        root = np.where(kappa > 1e-12,
                        (-kd + np.sqrt(kd**2 + 4.0 * kappa * a0)) / (2.0 * kappa),
                        np.where(kd > 0.0, a0 / np.where(kd > 0.0, kd, 1.0), np.inf))
        budget = np.min(np.where(np.abs(u) > 1e-12, a0 / np.abs(u), np.inf), axis=-1)
    budget = np.minimum(budget, 1e6 * float(np.max(a0)))  # finite where the tangent vanishes
    mvc = np.min(np.minimum(b_vel, root**2), axis=-1)
    mvc[:, 0] = np.minimum(mvc[:, 0], 0.0 if not np.any(task.start_velocity_rad_s) else np.inf)
    mvc[:, -1] = np.minimum(mvc[:, -1], 0.0 if not np.any(task.end_velocity_rad_s) else np.inf)
    step = np.diff(sigma, axis=1)
    C = np.concatenate([np.zeros((P, 1)), np.cumsum(
        0.5 * (budget[:, 1:] + budget[:, :-1]) * step, axis=1)], axis=1)
    forward = np.minimum.accumulate(mvc - 2.0 * C, axis=1) + 2.0 * C
    backward = (np.minimum.accumulate((mvc + 2.0 * C)[:, ::-1], axis=1))[:, ::-1] - 2.0 * C
    b = np.maximum(np.minimum(forward, backward), 0.0)
    rs = np.sqrt(b)
    with np.errstate(divide="ignore", invalid="ignore"):
        times = np.where(step > 0.0, 2.0 * step / (rs[:, 1:] + rs[:, :-1]), 0.0)
    total = np.sum(np.nan_to_num(times, nan=np.inf, posinf=np.inf), axis=1)
    span = spec.position_max_rad - spec.position_min_rad
    outside = np.maximum(spec.position_min_rad - q, q - spec.position_max_rad) / span
    excess = np.maximum(outside.reshape(P, -1).max(axis=1), 0.0)
    return total * (1.0 + POSITION_PENALTY * excess)


def path_time_estimates_compiled(task: ReferenceTask, durations_s: np.ndarray,
                                 velocities: np.ndarray, spec: ConstraintSpec,
                                 samples_per_segment: int) -> np.ndarray:
    """(P,) :func:`path_time_estimates` by the compiled kernel (the QPSO's hot path)."""
    return path_time_objective(task, spec, samples_per_segment)(durations_s, velocities)


def path_time_objective(task: ReferenceTask, spec: ConstraintSpec, samples_per_segment: int,
                        ) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """:func:`path_time_estimates_compiled` of durations (P, M) [s] and velocities
    (P, M+1, n) [rad/s] for one task and spec, with what does not change between calls
    (waypoints, samples, limits) prepared once: the swarm calls it every iteration."""
    from ctc.planners.improved.kernels import swarm_path_time_kernel

    q = np.ascontiguousarray(task.waypoints_rad, dtype=float)
    a_start = np.ascontiguousarray(task.start_acceleration_rad_s2, dtype=float)
    a_end = np.ascontiguousarray(task.end_acceleration_rad_s2, dtype=float)
    tau = np.linspace(0.0, 1.0, samples_per_segment)
    start_moving = bool(np.any(task.start_velocity_rad_s))
    end_moving = bool(np.any(task.end_velocity_rad_s))
    limits = (spec.velocity_max_rad_s, spec.acceleration_max_rad_s2,
              spec.velocity_derating_per_s)
    position = (spec.position_min_rad, spec.position_max_rad)

    def estimates(durations_s: np.ndarray, velocities: np.ndarray) -> np.ndarray:
        return swarm_path_time_kernel(
            q, np.ascontiguousarray(velocities, dtype=float), a_start, a_end,
            np.ascontiguousarray(durations_s, dtype=float), tau, *limits, start_moving,
            end_moving, *position, POSITION_PENALTY)

    return estimates


def _regular_tangent(candidates: tuple[np.ndarray, ...], chord: np.ndarray, h: float,
                     ) -> np.ndarray:
    """The first nonzero candidate direction, at the chord's average speed |chord| / h."""
    for direction in (*candidates, chord):
        norm = np.linalg.norm(direction)
        if norm > 1e-12:
            return direction / norm * (np.linalg.norm(chord) / h)
    return chord / h


def reference_path(task: ReferenceTask, durations_s: np.ndarray, interior_velocities: np.ndarray,
                   ) -> tuple[JointPath, dict[str, float]]:
    """The geometric path of one reference (s = reference time), with regular ends.

    Inside, the path is the reference itself. At an end where the reference is at rest its
    tangent vanishes, which would make the path parameterisation singular, so there the path
    keeps the direction of travel (the first nonzero of velocity, acceleration, jerk, chord)
    with the chord's average speed as its tangent. Returns the path and the path speed and
    acceleration at both ends that reproduce the boundary states.
    """
    T = durations_s[None, :]
    v = full_velocities(task, interior_velocities[None])
    a = waypoint_accelerations(task, T, v)[0]
    v = v[0].copy()
    q = task.waypoints_rad
    c = segment_coefficients(task, T, v[None])[0]  # (M, 6, n)
    boundary: dict[str, float] = {}
    ends = (("start", 0, q[1] - q[0], float(durations_s[0]), 1.0, 6.0 * c[0, 3]),
            ("end", -1, q[-1] - q[-2], float(durations_s[-1]), -1.0,
             _third_derivative_at_end(c[-1], float(durations_s[-1]))))
    for end, index, chord, h, travel, jerk in ends:
        vel, acc = v[index], a[index]
        moving = np.linalg.norm(vel) > 1e-12
        tangent = vel if moving else _regular_tangent((travel * acc, jerk), chord, h)
        along = float(acc @ tangent) / float(tangent @ tangent)
        a[index] = acc - tangent * along  # the rest of qdd is curvature (zero if parallel)
        v[index] = tangent
        boundary[f"{end}_speed"] = 1.0 if moving else 0.0
        boundary[f"{end}_acceleration"] = along
    s = np.concatenate([[0.0], np.cumsum(durations_s)])
    coefficients = polynomial.quintic_hermite(np.diff(s), q[:-1], v[:-1], a[:-1], q[1:],
                                              v[1:], a[1:])
    return JointPath(s, coefficients, s), boundary


def _third_derivative_at_end(coeffs: np.ndarray, h: float) -> np.ndarray:
    """Third time derivative (n,) of one quintic segment (6, n) at its end."""
    k = np.arange(6, dtype=float)
    third = np.zeros(coeffs.shape[1])
    for j in range(3, 6):
        third = third + coeffs[j] * k[j] * (k[j] - 1) * (k[j] - 2) * h ** (j - 3)
    return third


STOP_SPEED_RAD_S = 1e-9


def split_at_stops(task: ReferenceTask, durations_s: np.ndarray,
                   interior_velocities: np.ndarray,
                   ) -> list[tuple[ReferenceTask, np.ndarray, np.ndarray]]:
    """Split a reference where an interior waypoint velocity vanishes (the path reverses).

    At such a waypoint the arm stops; each piece is planned from rest to rest there.
    """
    n = task.joints
    stops = [k + 1 for k in range(interior_velocities.shape[0])
             if np.linalg.norm(interior_velocities[k]) <= STOP_SPEED_RAD_S]
    bounds = [0, *stops, task.segments]
    pieces = []
    zero = np.zeros(n)
    for a, b in itertools.pairwise(bounds):
        sub = ReferenceTask(
            task.waypoints_rad[a:b + 1],
            task.start_velocity_rad_s if a == 0 else zero,
            task.end_velocity_rad_s if b == task.segments else zero,
            task.start_acceleration_rad_s2 if a == 0 else zero,
            task.end_acceleration_rad_s2 if b == task.segments else zero)
        pieces.append((sub, durations_s[a:b], interior_velocities[a:b - 1]))
    return pieces
