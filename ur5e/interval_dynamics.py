"""Rigorous enclosures of the UR5e's joint torques and their time derivatives over a time
interval, by the recursive Newton-Euler equations evaluated on interval jets.

The recursion is the classical one in DH link frames (Luh, Walker and Paul), with the
same parameters the Drake plant is built from (``ur5e.parameters``: standard DH table,
link masses, centres of mass and tensors about them, a point payload on the flange, gravity
9.81 m/s^2 along -z of the base). With ``R_i = Rz(q_i) Rx(alpha_i)`` the rotation from
frame i to frame i-1, ``p_i = (a_i, d_i sin alpha_i, d_i cos alpha_i)`` the vector from
origin i-1 to origin i in frame i and ``s_i`` link i's centre of mass in frame i:

* outward: ``w_i = R_i^T (w_{i-1} + z qd_i)``,
  ``wd_i = R_i^T (wd_{i-1} + z qdd_i + w_{i-1} x z qd_i)``,
  ``a_i = wd_i x p_i + w_i x (w_i x p_i) + R_i^T a_{i-1}`` with ``a_0 = (0, 0, g)``
  (gravity as an upward acceleration of the base), ``F_i = m_i (wd_i x s_i +
  w_i x (w_i x s_i) + a_i)``, ``N_i = I_i wd_i + w_i x I_i w_i``;
* inward: ``f_i = R_{i+1} f_{i+1} + F_i``, ``n_i = R_{i+1} n_{i+1} + p_i x R_{i+1} f_{i+1}
  + (p_i + s_i) x F_i + N_i`` (moments about origin i-1, by ``sum M_P = dH_C/dt +
  r_PC x m a_C``);
* ``tau_i = n_i . R_i^T z = n_i . (0, sin alpha_i, cos alpha_i)``.

Evaluated on :class:`ur5e.intervals.Jet` inputs (q, qd, qdd, each with its first two time
derivatives enclosed over a time interval) every output part encloses the true value at
every instant of the interval, so ``tau''`` is bounded rigorously from the trajectory's own
bounds on q .. the fourth derivative (the natural interval extension: conservative, and
tighter the shorter the interval). Constants of the DH twist that are zero or one up to
rounding (cos 90 degrees = 6e-17) are taken exactly; that changes the model by ~1e-16
relative, far below every tolerance. Tested against Drake's inverse dynamics at points and
against finite differences along random trajectories.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from ur5e.intervals import Jet, Scalar, add, jet_sin_cos, mul
from ur5e.parameters import DH_TABLE, GRAVITY_M_S2, LINK_INERTIALS, NUM_JOINTS

Vector = tuple[Scalar, Scalar, Scalar]


def _snap(x: float) -> float:
    """Rounding-level values of cos/sin of the DH twists taken exactly (0, +-1)."""
    for exact in (0.0, 1.0, -1.0):
        if abs(x - exact) < 1e-15:
            return exact
    return x


@dataclass(frozen=True)
class Link:
    """Constant data of one link in its own DH frame: twist cos/sin, p_i, s_i, m_i, I_i."""

    cos_alpha: float
    sin_alpha: float
    p_m: tuple[float, float, float]
    s_m: tuple[float, float, float]
    mass_kg: float
    inertia_kgm2: tuple[tuple[float, float, float], ...]


def _links() -> tuple[Link, ...]:
    out = []
    for row, inertial in zip(DH_TABLE, LINK_INERTIALS):
        ca, sa = _snap(math.cos(row.alpha_rad)), _snap(math.sin(row.alpha_rad))
        tensor = inertial.inertia_matrix()
        sx, sy, sz = (float(x) for x in inertial.p_LCm_m)
        out.append(Link(ca, sa, (row.a_m, row.d_m * sa, row.d_m * ca), (sx, sy, sz),
                         inertial.mass_kg,
                         tuple((float(r[0]), float(r[1]), float(r[2])) for r in tensor)))
    return tuple(out)


LINKS = _links()


def _vadd(*vs: Vector) -> Vector:
    out = vs[0]
    for v in vs[1:]:
        out = (add(out[0], v[0]), add(out[1], v[1]), add(out[2], v[2]))
    return out


def _scale(v: Vector, k: float) -> Vector:
    return (mul(v[0], k), mul(v[1], k), mul(v[2], k))


def _cross(a: Vector, b: Vector) -> Vector:
    return (add(mul(a[1], b[2]), _negate(mul(a[2], b[1]))),
            add(mul(a[2], b[0]), _negate(mul(a[0], b[2]))),
            add(mul(a[0], b[1]), _negate(mul(a[1], b[0]))))


def _negate(x: Scalar) -> Scalar:
    return -x


def _mat_vec(m: tuple[tuple[float, float, float], ...], v: Vector) -> Vector:
    return tuple(add(add(mul(v[0], r[0]), mul(v[1], r[1])), mul(v[2], r[2]))  # type: ignore
                 for r in m)


def _rot_to_child(c: Jet, s: Jet, link: Link, v: Vector) -> Vector:
    """``R_i^T v = Rx(alpha)^T Rz(q)^T v``: a vector of frame i-1 in frame i."""
    u0 = add(mul(c, v[0]), mul(s, v[1]))
    u1 = add(mul(c, v[1]), _negate(mul(s, v[0])))
    ca, sa = link.cos_alpha, link.sin_alpha
    return (u0, add(mul(v[2], sa), mul(u1, ca)), add(mul(v[2], ca), _negate(mul(u1, sa))))


def _rot_to_parent(c: Jet, s: Jet, link: Link, v: Vector) -> Vector:
    """``R_i v = Rz(q) Rx(alpha) v``: a vector of frame i in frame i-1."""
    ca, sa = link.cos_alpha, link.sin_alpha
    u1 = add(mul(v[1], ca), _negate(mul(v[2], sa)))
    u2 = add(mul(v[1], sa), mul(v[2], ca))
    return (add(mul(c, v[0]), _negate(mul(s, u1))), add(mul(s, v[0]), mul(c, u1)), u2)


def _point_acceleration(w: Vector, wd: Vector, a: Vector, r: tuple[float, ...]) -> Vector:
    """Acceleration of the point at ``r`` (frame i) on link i: ``wd x r + w x (w x r) + a``."""
    rv: Vector = (r[0], r[1], r[2])
    return _vadd(_cross(wd, rv), _cross(w, _cross(w, rv)), a)


def torque_jets(q: Sequence[Jet], qd: Sequence[Jet], qdd: Sequence[Jet],
                payload_kg: float = 0.0,
                payload_p_TP_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
                ) -> list[Scalar]:
    """Jets (6,) of the joint torques [N m] that produce ``qdd`` at (``q``, ``qd``).

    Each input is one jet per joint: ``q[i]`` encloses (q_i, qd_i, qdd_i) over the time
    interval, ``qd[i]`` (qd_i, qdd_i, jerk_i), ``qdd[i]`` (qdd_i, jerk_i, snap_i). The
    result's parts enclose tau_i, its first and its second time derivative there (the
    same torques as ``UR5eModel.inverse_dynamics``, gravity held).
    """
    w: Vector = (0.0, 0.0, 0.0)
    wd: Vector = (0.0, 0.0, 0.0)
    a: Vector = (0.0, 0.0, GRAVITY_M_S2)
    frames = []
    for i, link in enumerate(LINKS):
        s, c = jet_sin_cos(q[i])
        w_parent = w
        w = _rot_to_child(c, s, link, (w[0], w[1], add(w[2], qd[i])))
        wd = _rot_to_child(c, s, link, (add(wd[0], mul(w_parent[1], qd[i])),
                                        add(wd[1], _negate(mul(w_parent[0], qd[i]))),
                                        add(wd[2], qdd[i])))
        a = _point_acceleration(w, wd, _rot_to_child(c, s, link, a), link.p_m)
        force = _scale(_point_acceleration(w, wd, a, link.s_m), link.mass_kg)
        moment = _vadd(_mat_vec(link.inertia_kgm2, wd),
                       _cross(w, _mat_vec(link.inertia_kgm2, w)))
        lever = tuple(p + r for p, r in zip(link.p_m, link.s_m))
        moment = _vadd(moment, _cross((lever[0], lever[1], lever[2]), force))
        frames.append((c, s, force, moment))
    if payload_kg > 0.0:
        c, s, force, moment = frames[-1]
        link = LINKS[-1]
        pay = _scale(_point_acceleration(w, wd, a, payload_p_TP_m), payload_kg)
        lever = tuple(p + r for p, r in zip(link.p_m, payload_p_TP_m))
        frames[-1] = (c, s, _vadd(force, pay),
                      _vadd(moment, _cross((lever[0], lever[1], lever[2]), pay)))
    tau: list[Scalar] = [0.0] * NUM_JOINTS
    f: Vector = (0.0, 0.0, 0.0)
    n: Vector = (0.0, 0.0, 0.0)
    child: tuple[Jet, Jet, Link] | None = None
    for i in range(NUM_JOINTS - 1, -1, -1):
        c, s, force, moment = frames[i]
        link = LINKS[i]
        if child is None:
            f_in, n_in = f, n
        else:
            f_in = _rot_to_parent(child[0], child[1], child[2], f)
            n_in = _rot_to_parent(child[0], child[1], child[2], n)
        p: Vector = (link.p_m[0], link.p_m[1], link.p_m[2])
        n = _vadd(n_in, _cross(p, f_in), moment)
        f = _vadd(f_in, force)
        tau[i] = add(mul(n[1], link.sin_alpha), mul(n[2], link.cos_alpha))
        child = (c, s, link)
    return tau


__all__ = ["LINKS", "Link", "torque_jets"]
