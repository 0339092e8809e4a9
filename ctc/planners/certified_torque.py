"""The smallest uniform time scale at which a trajectory's joint torque is certified inside
the limits at every instant, not only at samples.

Played k times slower, a trajectory has velocity qd/k and acceleration qdd/k^2, so its
torque is tau_k(t) = (tau(t) - g(t)) / k^2 + g(t): the dynamic part shrinks, gravity stays
(the torque form of the critical scale of Eq. 8, :func:`ctc.topp.critical.torque_scale`).
A planner proposes a scale (its sampled critical scale); the trajectory played at it is
certified by :func:`ur5e.torque_certificate.certify_torque` (a rigorous bound over every
instant). Where the certificate finds an instant above a limit, the scale is raised so that
instant lands just inside, the worst instant is located more closely and the trajectory
certified again; a scale is returned only with a proof, otherwise the planner's error says
which joint breaks its limit, when and by how much.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ctc.core.trajectory import JointTrajectory
from ctc.errors import PlanningError
from ctc.planners.base import PlanStatus
from ctc.topp.critical import torque_scale
from ur5e.errors import TorqueCertificateError
from ur5e.model import UR5eModel
from ur5e.torque_certificate import TorqueCertificate, certify_torque, coarse_torque_bound

# Certify-and-raise rounds before the planner gives up with an error.
CERTIFY_ROUNDS = 8
# A raised scale puts the worst instant found this fraction of its limit inside it, so the
# next proof needs no interval narrower than the curvature allows.
LANDING_REL = 1e-7
# After a violation, how closely the certificate locates the worst instant (fraction of
# each limit); before one, intervals settle as soon as they are proven (no gap asked).
LOCATE_GAP_REL = 1e-4
# Segments per group of the coarse (zeroth-order) bound that clears most of a trajectory.
SEGMENTS_PER_GROUP = 8
# Subdivision work allowed, as the verification check allows it.
MAX_INTERVALS_PER_SEGMENT = 2000
MIN_INTERVALS = 200_000


@dataclass(frozen=True)
class CertifiedScale:
    """A uniform time scale (>= the proposed one) with torque certified at every instant:
    the scale, the certificate rounds taken, the certified bound on |tau| (n,) [N m] at that
    scale, the certificate's intervals in its last round and the trajectory played at the
    scale (the one certified)."""

    scale: float
    rounds: int
    bound_Nm: np.ndarray
    intervals: int
    trajectory: JointTrajectory


def certified_torque_scale(trajectory: JointTrajectory, model: UR5eModel,
                           torque_max_Nm: np.ndarray, proposed_scale: float, planner: str,
                           ) -> CertifiedScale:
    """The smallest scale >= ``proposed_scale`` found at which ``trajectory`` played that
    much slower keeps ``|tau_i(t)| <= torque_max_Nm[i]`` at every instant, proven.

    Raises :class:`PlanningError` (``LIMITS_VIOLATED``, naming joint, time and limit) when
    no scale is certified within :data:`CERTIFY_ROUNDS` rounds, or ``INFEASIBLE`` where
    gravity alone exceeds a limit (no slowing helps).
    """
    limits = np.asarray(torque_max_Nm, dtype=float)
    scale = float(proposed_scale)
    gap = np.full(limits.shape, np.inf)
    for rounds in range(1, CERTIFY_ROUNDS + 1):
        scaled = trajectory.time_scaled(scale)
        cert = _certificate(scaled, model, limits, gap, planner)
        if np.all(cert.bound_Nm <= limits):
            return CertifiedScale(scale, rounds, cert.bound_Nm, cert.intervals, scaled)
        scale *= _raise_factor(scaled, model, limits, cert, planner)
        gap = LOCATE_GAP_REL * limits
    joint = int(np.argmax(np.abs(cert.worst_Nm) - limits))
    raise PlanningError(
        f"torque is not certified within the limit after {CERTIFY_ROUNDS} time scales: "
        f"joint {joint + 1} reaches {cert.worst_Nm[joint]:.6g} N m against "
        f"{limits[joint]:.6g} N m at t = {cert.worst_time_s[joint]:.6g} s",
        planner=planner, status=PlanStatus.LIMITS_VIOLATED,
        details=_violation(cert, limits, joint, scale))


def _certificate(trajectory: JointTrajectory, model: UR5eModel, limits: np.ndarray,
                 gap: np.ndarray, planner: str) -> TorqueCertificate:
    """The torque certificate of ``trajectory`` against ``limits``, coarse then fine: groups
    of :data:`SEGMENTS_PER_GROUP` segments proven by a zeroth-order bound
    (:func:`ur5e.torque_certificate.coarse_torque_bound`) need no more; the segments of the
    other groups are certified one by one. Its work errors are the planner's."""
    segments = trajectory.num_segments
    starts = np.arange(0, segments, SEGMENTS_PER_GROUP)
    coarse = coarse_torque_bound(trajectory, model, starts)
    proven = np.all(coarse <= limits, axis=1)
    coarse_bound = coarse[proven].max(axis=0) if proven.any() else np.zeros(limits.size)
    open_segments = np.flatnonzero(~proven[np.arange(segments) // SEGMENTS_PER_GROUP])
    if open_segments.size == 0:
        zeros = np.zeros(limits.size)
        return TorqueCertificate(zeros, zeros, coarse_bound, int(starts.size), 0, 0)
    budget = max(MIN_INTERVALS, MAX_INTERVALS_PER_SEGMENT * open_segments.size)
    try:
        fine = certify_torque(trajectory, model, limits, gap, budget, open_segments,
                              refine=bool(np.all(np.isfinite(gap))))
        return replace(fine, bound_Nm=np.maximum(fine.bound_Nm, coarse_bound))
    except TorqueCertificateError as exc:
        raise PlanningError(f"torque cannot be certified: {exc}", planner=planner,
                            status=PlanStatus.LIMITS_VIOLATED,
                            details={"time_s": exc.time_s, "budget": exc.budget}) from exc


def _raise_factor(trajectory: JointTrajectory, model: UR5eModel, limits: np.ndarray,
                  cert: TorqueCertificate, planner: str) -> float:
    """The slow-down that brings every joint's worst instant above its limit to
    ``1 - LANDING_REL`` of it: tau_k = (tau - g) / k^2 + g, g the gravity torque there."""
    over = np.flatnonzero(np.abs(cert.worst_Nm) > limits)
    factor = 1.0
    for i in over:
        q = trajectory.position(np.array([cert.worst_time_s[i]]))
        gravity = model.inverse_dynamics_batch(q, np.zeros_like(q), np.zeros_like(q))[0, i]
        k = float(torque_scale(np.array(cert.worst_Nm[i]), np.array(gravity),
                               np.array(limits[i] * (1.0 - LANDING_REL))))
        if not np.isfinite(k):
            raise PlanningError(
                f"gravity alone ({gravity:.6g} N m) exceeds joint {i + 1}'s torque limit "
                f"{limits[i]:.6g} N m at t = {cert.worst_time_s[i]:.6g} s",
                planner=planner, status=PlanStatus.INFEASIBLE,
                details=_violation(cert, limits, int(i), float("nan")))
        factor = max(factor, k)
    # the worst instant is above its limit, so the factor exceeds 1 (kept so, against rounding)
    return max(factor, 1.0 + 1e-12)


def _violation(cert: TorqueCertificate, limits: np.ndarray, joint: int,
               scale: float) -> dict[str, object]:
    """What the planner's error carries: joint (1-based), value, limit, time and scale."""
    return {"joint": joint + 1, "torque_Nm": float(cert.worst_Nm[joint]),
            "limit_Nm": float(limits[joint]), "time_s": float(cert.worst_time_s[joint]),
            "time_scale": scale, "certified_bound_Nm": cert.bound_Nm.tolist()}
