"""The UR5e's recursive Newton-Euler equations in DH link frames: each link's constant data,
and the joint torques at many states at once (vectorised over the states).

The recursion is the classical one (Luh, Walker and Paul) with the parameters the Drake
plant is built from (``ur5e.parameters``: standard DH table, link masses, centres of mass
and tensors about them, a point payload on the flange, gravity 9.81 m/s^2 along -z of the
base); :mod:`ur5e.interval_dynamics` writes out the equations and evaluates the same
recursion on interval jets. :func:`inverse_dynamics_points` is the plain-float form over K
states: the same torques as ``UR5eModel.inverse_dynamics_batch`` (Drake, one state per
call; tested against it to 1e-9 N m) at a small fraction of its cost on long logs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ur5e.parameters import DH_TABLE, GRAVITY_M_S2, LINK_INERTIALS, NUM_JOINTS


def _snap(x: float) -> float:
    """Rounding-level values of cos/sin of the DH twists taken exactly (0, +-1)."""
    for exact in (0.0, 1.0, -1.0):
        if abs(x - exact) < 1e-15:
            return exact
    return x


@dataclass(frozen=True)
class NewtonEulerLink:
    """Constant data of one link in its own DH frame: twist cos/sin, ``p_m`` the vector from
    origin i-1 to origin i, ``s_m`` the centre of mass [m], ``mass_kg``, ``inertia_kgm2``
    the tensor about the centre of mass [kg m^2]."""

    cos_alpha: float
    sin_alpha: float
    p_m: tuple[float, float, float]
    s_m: tuple[float, float, float]
    mass_kg: float
    inertia_kgm2: tuple[tuple[float, float, float], ...]


def _links() -> tuple[NewtonEulerLink, ...]:
    out = []
    for row, inertial in zip(DH_TABLE, LINK_INERTIALS):
        ca, sa = _snap(math.cos(row.alpha_rad)), _snap(math.sin(row.alpha_rad))
        tensor = inertial.inertia_matrix()
        sx, sy, sz = (float(x) for x in inertial.p_LCm_m)
        out.append(NewtonEulerLink(ca, sa, (row.a_m, row.d_m * sa, row.d_m * ca),
                                   (sx, sy, sz), inertial.mass_kg,
                                   tuple((float(r[0]), float(r[1]), float(r[2]))
                                         for r in tensor)))
    return tuple(out)


# The six links, base to flange (constants of the robot, never changed).
LINKS: tuple[NewtonEulerLink, ...] = _links()


def _to_child(c: np.ndarray, s: np.ndarray, link: NewtonEulerLink, v: np.ndarray
              ) -> np.ndarray:
    """``R_i^T v = Rx(alpha)^T Rz(q)^T v`` for K vectors (K, 3) of frame i-1."""
    u0 = c * v[:, 0] + s * v[:, 1]
    u1 = c * v[:, 1] - s * v[:, 0]
    ca, sa = link.cos_alpha, link.sin_alpha
    return np.stack((u0, v[:, 2] * sa + u1 * ca, v[:, 2] * ca - u1 * sa), axis=1)


def _to_parent(c: np.ndarray, s: np.ndarray, link: NewtonEulerLink, v: np.ndarray
               ) -> np.ndarray:
    """``R_i v = Rz(q) Rx(alpha) v`` for K vectors (K, 3) of frame i."""
    ca, sa = link.cos_alpha, link.sin_alpha
    u1 = v[:, 1] * ca - v[:, 2] * sa
    u2 = v[:, 1] * sa + v[:, 2] * ca
    return np.stack((c * v[:, 0] - s * u1, s * v[:, 0] + c * u1, u2), axis=1)


def _point_acceleration(w: np.ndarray, wd: np.ndarray, a: np.ndarray, r: np.ndarray
                        ) -> np.ndarray:
    """``wd x r + w x (w x r) + a``: the acceleration of the point ``r`` (3,) of the link."""
    return np.cross(wd, r) + np.cross(w, np.cross(w, r)) + a


def inverse_dynamics_points(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                            payload_kg: float = 0.0,
                            payload_p_TP_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
                            ) -> np.ndarray:
    """(K, 6) [N m] joint torques that produce ``qdd`` at the states (``q``, ``qd``), each
    (K, 6) [rad, rad/s, rad/s^2], gravity held; a point payload of ``payload_kg`` at
    ``payload_p_TP_m`` in tool0 [m]."""
    k = q.shape[0]
    w = np.zeros((k, 3))
    wd = np.zeros((k, 3))
    a = np.tile([0.0, 0.0, GRAVITY_M_S2], (k, 1))  # gravity as an upward base acceleration
    cos_q, sin_q = np.cos(q), np.sin(q)
    frames = []
    for i, link in enumerate(LINKS):
        c, s = cos_q[:, i], sin_q[:, i]
        spin = np.column_stack((w[:, 1] * qd[:, i], -w[:, 0] * qd[:, i], qdd[:, i]))
        w = _to_child(c, s, link, w + np.column_stack((0 * c, 0 * c, qd[:, i])))
        wd = _to_child(c, s, link, wd + spin)
        p, com = np.array(link.p_m), np.array(link.s_m)
        a = _point_acceleration(w, wd, _to_child(c, s, link, a), p)
        force = link.mass_kg * _point_acceleration(w, wd, a, com)
        inertia = np.array(link.inertia_kgm2)
        moment = wd @ inertia.T + np.cross(w, w @ inertia.T) + np.cross(p + com, force)
        frames.append((force, moment))
    if payload_kg > 0.0:
        r = np.array(payload_p_TP_m, dtype=float)
        pay = payload_kg * _point_acceleration(w, wd, a, r)
        force, moment = frames[-1]
        frames[-1] = (force + pay, moment + np.cross(np.array(LINKS[-1].p_m) + r, pay))
    tau = np.empty((k, NUM_JOINTS))
    f = np.zeros((k, 3))
    n = np.zeros((k, 3))
    for i in range(NUM_JOINTS - 1, -1, -1):
        link = LINKS[i]
        if i < NUM_JOINTS - 1:
            child = LINKS[i + 1]
            f = _to_parent(cos_q[:, i + 1], sin_q[:, i + 1], child, f)
            n = _to_parent(cos_q[:, i + 1], sin_q[:, i + 1], child, n)
        force, moment = frames[i]
        n = n + np.cross(np.array(link.p_m), f) + moment
        f = f + force
        tau[:, i] = n[:, 1] * link.sin_alpha + n[:, 2] * link.cos_alpha
    return tau


def link_arrays() -> tuple[np.ndarray, ...]:
    """:data:`LINKS` as arrays for compiled code: cos and sin of the twists (6,), ``p_m``
    (6, 3) and ``s_m`` (6, 3) [m], masses (6,) [kg], tensors about the centres of mass
    (6, 3, 3) [kg m^2]."""
    return (np.array([link.cos_alpha for link in LINKS]),
            np.array([link.sin_alpha for link in LINKS]),
            np.array([link.p_m for link in LINKS]),
            np.array([link.s_m for link in LINKS]),
            np.array([link.mass_kg for link in LINKS]),
            np.array([link.inertia_kgm2 for link in LINKS]))


__all__ = ["LINKS", "NewtonEulerLink", "inverse_dynamics_points", "link_arrays"]
