"""Trajectories for tests: seeded random quintics, the Table 1 quintic, dense sampling."""

from __future__ import annotations

import numpy as np

from ctc.core.trajectory import JointTrajectory
from ctc.core.waypoints import TABLE1

# a configuration inside every built-in spec's position range [rad]
STILL_RAD = np.array([0.0, 0.0, -0.5, -1.0, 0.0, 0.0])


def random_trajectory(seed: int, segments: int = 5, scale: float = 1.0) -> JointTrajectory:
    """C2 quintic Hermite pieces through seeded random knots around ``STILL_RAD``.

    Knot positions within 0.4 ``scale`` rad of it, velocities ~N(0, ``scale``) rad/s,
    accelerations ~N(0, 4 ``scale``) rad/s^2, segments 0.1-0.4 s long.
    """
    rng = np.random.default_rng(seed)
    breaks = np.concatenate([[0.0], np.cumsum(rng.uniform(0.1, 0.4, segments))])
    knots_q = rng.uniform(-0.4, 0.4, (segments + 1, 6)) * scale + STILL_RAD
    knots_v = rng.normal(0.0, 1.0, (segments + 1, 6)) * scale
    knots_a = rng.normal(0.0, 4.0, (segments + 1, 6)) * scale
    return JointTrajectory.from_quintic_hermite(breaks, knots_q, knots_v, knots_a)


def dense(trajectory: JointTrajectory, order: int,
          count: int = 400001) -> tuple[np.ndarray, np.ndarray]:
    """``count`` uniform instants (K,) [s] over the trajectory and its derivative of
    ``order`` there (K, n): the sampled reference an exact extremum is held against."""
    t = np.linspace(trajectory.start_time_s, trajectory.end_time_s, count)
    return t, trajectory.evaluate(t, order)


def table1_quintic() -> JointTrajectory:
    """Quintic through the seed's Table 1 at 0, 0.4, 0.8, 1.2 s, at rest at every knot."""
    q = TABLE1.positions_rad
    zero = np.zeros_like(q)
    return JointTrajectory.from_quintic_hermite(np.array([0.0, 0.4, 0.8, 1.2]), q, zero, zero)


# s^3 (1 - s)^3 scaled to 1 at s = 1/2: q, qd and qdd vanish at both ends of its segment
_BUMP_POWERS = np.array([0.0, 0.0, 0.0, 64.0, -192.0, 192.0, -64.0])
# d^2/ds^2 of that bump at s = 1/2 (its acceleration peak)
BUMP_CENTRE_CURVATURE = -24.0


def bump_trajectory(rest_rad: np.ndarray, bumps: list[tuple[float, float, int, float]],
                    end_s: float) -> JointTrajectory:
    """At rest at ``rest_rad`` (6,) except inside each bump segment.

    ``bumps`` lists (start [s], width [s], joint, amplitude [rad]), sorted and disjoint: on
    its own segment joint ``joint`` follows ``rest + amplitude 64 s^3 (1 - s)^3`` with
    ``s = (t - start) / width`` (degree 6), so position, velocity and acceleration equal the
    rest state at both ends and the motion happens only inside the segment.
    """
    breaks, pieces = [0.0], []
    rest = np.asarray(rest_rad, dtype=float)

    def still() -> np.ndarray:
        c = np.zeros((7, rest.size))
        c[0] = rest
        return c

    for start, width, joint, amplitude in bumps:
        if start > breaks[-1]:
            breaks.append(start)
            pieces.append(still())
        c = still()
        c[:, joint] += amplitude * _BUMP_POWERS / width ** np.arange(7)
        breaks.append(start + width)
        pieces.append(c)
    if end_s > breaks[-1]:
        breaks.append(end_s)
        pieces.append(still())
    return JointTrajectory(np.array(breaks), np.array(pieces))


def bump_amplitude(model, rest_rad: np.ndarray, joint: int, width_s: float,
                   torque_Nm: float) -> float:
    """The amplitude [rad] whose bump puts ``torque_Nm`` on ``joint`` at the bump's centre,
    from the rest state's gravity torque and mass-matrix diagonal (velocity there is 0)."""
    gravity = model.gravity_torque(rest_rad)[joint]
    inertia = model.mass_matrix(rest_rad)[joint, joint]
    return (torque_Nm - gravity) * width_s**2 / (inertia * BUMP_CENTRE_CURVATURE)
