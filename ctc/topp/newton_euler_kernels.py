"""Compiled path torque coefficients from the UR5e's recursive Newton-Euler equations.

Along a path q(s) the joint torque is tau = m(s) sdd + c(s) sd^2 + g(s) (Eq. 14 of the
paper's torque rows), with m = M(q) q', c = M(q) q'' + C(q, q') q' and g the gravity torque.
Each is one inverse dynamics ID(q, qd, qdd) (gravity held) of the arm:

    g = ID(q, 0, 0),   m = ID(q, 0, q') - g,   c = ID(q, q', q'') - g

since ID is M qdd + C(q, qd) qd + g and C(q, qd) qd is quadratic in qd. The recursion is the
one of :func:`ur5e.newton_euler.inverse_dynamics_points` (the plain vectorised reference,
itself tested against Drake), written per point in scalar loops over the link constants
(:func:`ur5e.newton_euler.link_arrays`) and the point payload on the flange.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ctc.core.jit import kernel
from ur5e.newton_euler import link_arrays
from ur5e.parameters import GRAVITY_M_S2


@kernel
def _cross_into(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """``out = a x b`` for 3-vectors."""
    x = a[1] * b[2] - a[2] * b[1]
    y = a[2] * b[0] - a[0] * b[2]
    z = a[0] * b[1] - a[1] * b[0]
    out[0], out[1], out[2] = x, y, z


@kernel
def _to_child(c: float, s: float, ca: float, sa: float, v: np.ndarray) -> None:
    """``v <- Rx(alpha)^T Rz(q)^T v`` in place (frame i-1 to frame i)."""
    u0 = c * v[0] + s * v[1]
    u1 = c * v[1] - s * v[0]
    v2 = v[2]
    v[0] = u0
    v[1] = v2 * sa + u1 * ca
    v[2] = v2 * ca - u1 * sa


@kernel
def _to_parent(c: float, s: float, ca: float, sa: float, v: np.ndarray) -> None:
    """``v <- Rz(q) Rx(alpha) v`` in place (frame i to frame i-1)."""
    u1 = v[1] * ca - v[2] * sa
    u2 = v[1] * sa + v[2] * ca
    v0 = v[0]
    v[0] = c * v0 - s * u1
    v[1] = s * v0 + c * u1
    v[2] = u2


@kernel
def _point_acceleration(w: np.ndarray, wd: np.ndarray, a: np.ndarray, r: np.ndarray,
                        tmp: np.ndarray, out: np.ndarray) -> None:
    """``out = wd x r + w x (w x r) + a``: acceleration of the link point ``r``."""
    _cross_into(w, r, tmp)
    x = w[1] * tmp[2] - w[2] * tmp[1]
    y = w[2] * tmp[0] - w[0] * tmp[2]
    z = w[0] * tmp[1] - w[1] * tmp[0]
    _cross_into(wd, r, tmp)
    out[0] = tmp[0] + x + a[0]
    out[1] = tmp[1] + y + a[1]
    out[2] = tmp[2] + z + a[2]


@kernel
def inverse_dynamics_point(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                           cos_q: np.ndarray, sin_q: np.ndarray,
                           ca: np.ndarray, sa: np.ndarray, p: np.ndarray, com: np.ndarray,
                           mass: np.ndarray, inertia: np.ndarray, payload_kg: float,
                           payload_r: np.ndarray, gravity: float, tau: np.ndarray) -> None:
    """(6,) [N m] torques ``tau`` giving ``qdd`` at (``q``, ``qd``), gravity held.

    ``cos_q``/``sin_q`` are cos/sin of ``q`` (computed once per point by the caller); the
    link constants are :func:`ur5e.newton_euler.link_arrays`.
    """
    n_links = q.shape[0]
    w = np.zeros(3)
    wd = np.zeros(3)
    a = np.zeros(3)
    a[2] = gravity  # gravity as an upward base acceleration
    tmp = np.empty(3)
    acc = np.empty(3)
    iw = np.empty(3)
    forces = np.empty((n_links, 3))
    moments = np.empty((n_links, 3))
    for i in range(n_links):
        c, s = cos_q[i], sin_q[i]
        spin0, spin1 = w[1] * qd[i], -w[0] * qd[i]
        w[2] += qd[i]
        _to_child(c, s, ca[i], sa[i], w)
        wd[0] += spin0
        wd[1] += spin1
        wd[2] += qdd[i]
        _to_child(c, s, ca[i], sa[i], wd)
        _to_child(c, s, ca[i], sa[i], a)
        _point_acceleration(w, wd, a, p[i], tmp, acc)
        a[0], a[1], a[2] = acc[0], acc[1], acc[2]
        _point_acceleration(w, wd, a, com[i], tmp, acc)
        for r in range(3):
            forces[i, r] = mass[i] * acc[r]
            iw[r] = inertia[i, r, 0] * w[0] + inertia[i, r, 1] * w[1] + inertia[i, r, 2] * w[2]
        _cross_into(w, iw, tmp)
        for r in range(3):
            moments[i, r] = (inertia[i, r, 0] * wd[0] + inertia[i, r, 1] * wd[1]
                             + inertia[i, r, 2] * wd[2]) + tmp[r]
            acc[r] = p[i, r] + com[i, r]
        _cross_into(acc, forces[i], tmp)
        for r in range(3):
            moments[i, r] += tmp[r]
    last = n_links - 1
    if payload_kg > 0.0:
        _point_acceleration(w, wd, a, payload_r, tmp, acc)
        for r in range(3):
            acc[r] *= payload_kg
            forces[last, r] += acc[r]
            iw[r] = p[last, r] + payload_r[r]
        _cross_into(iw, acc, tmp)
        for r in range(3):
            moments[last, r] += tmp[r]
    f = np.zeros(3)
    n = np.zeros(3)
    for i in range(last, -1, -1):
        if i < last:
            _to_parent(cos_q[i + 1], sin_q[i + 1], ca[i + 1], sa[i + 1], f)
            _to_parent(cos_q[i + 1], sin_q[i + 1], ca[i + 1], sa[i + 1], n)
        _cross_into(p[i], f, tmp)
        for r in range(3):
            n[r] += tmp[r] + moments[i, r]
            f[r] += forces[i, r]
        tau[i] = n[1] * sa[i] + n[2] * ca[i]


@kernel
def path_coefficients_kernel(q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                             ca: np.ndarray, sa: np.ndarray, p: np.ndarray, com: np.ndarray,
                             mass: np.ndarray, inertia: np.ndarray, payload_kg: float,
                             payload_r: np.ndarray, gravity: float,
                             m: np.ndarray, c: np.ndarray, g: np.ndarray) -> None:
    """m, c, g (K, 6) [N m per unit] at K path points (q, q', q'') (each (K, 6))."""
    n_joints = q.shape[1]
    zero = np.zeros(n_joints)
    cos_q = np.empty(n_joints)
    sin_q = np.empty(n_joints)
    for k in range(q.shape[0]):
        for j in range(n_joints):
            cos_q[j] = math.cos(q[k, j])
            sin_q[j] = math.sin(q[k, j])
        inverse_dynamics_point(q[k], zero, zero, cos_q, sin_q, ca, sa, p, com, mass,
                               inertia, payload_kg, payload_r, gravity, g[k])
        inverse_dynamics_point(q[k], zero, dq[k], cos_q, sin_q, ca, sa, p, com, mass,
                               inertia, payload_kg, payload_r, gravity, m[k])
        inverse_dynamics_point(q[k], dq[k], ddq[k], cos_q, sin_q, ca, sa, p, com, mass,
                               inertia, payload_kg, payload_r, gravity, c[k])
        for j in range(n_joints):
            m[k, j] -= g[k, j]
            c[k, j] -= g[k, j]


@lru_cache(maxsize=1)
def _constants() -> tuple[np.ndarray, ...]:
    """The link arrays, built once and read-only (constants of the robot)."""
    arrays = link_arrays()
    for array in arrays:
        array.setflags(write=False)
    return arrays


def newton_euler_path_coefficients(q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                                   payload_kg: float,
                                   payload_p_TP_m: tuple[float, float, float],
                                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """m = M q', c = M q'' + C(q, q') q' and g, each (K, 6) [N m per unit], at K path
    points (q, q', q'') (K, 6) [rad, rad/unit, rad/unit^2] of the arm with a point payload
    ``payload_kg`` at ``payload_p_TP_m`` in tool0 [m]."""
    q, dq, ddq = (np.ascontiguousarray(x, dtype=np.float64) for x in (q, dq, ddq))
    m, c, g = (np.empty_like(q) for _ in range(3))
    ca, sa, p, com, mass, inertia = _constants()
    path_coefficients_kernel(q, dq, ddq, ca, sa, p, com, mass, inertia, float(payload_kg),
                             np.asarray(payload_p_TP_m, dtype=np.float64), GRAVITY_M_S2,
                             m, c, g)
    return m, c, g


def warm_up() -> None:
    """Compile the kernel on two points, with and without payload."""
    q = np.array([[0.1, -1.0, 1.2, -0.5, 1.5, 0.0], [0.0, -1.5, 1.0, 0.3, -1.2, 0.4]])
    for payload_kg in (0.0, 1.0):
        newton_euler_path_coefficients(q, 0.5 * q, -q, payload_kg, (0.0, 0.0, 0.05))


__all__ = ["newton_euler_path_coefficients", "path_coefficients_kernel", "warm_up"]
