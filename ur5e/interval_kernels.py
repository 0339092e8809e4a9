"""Compiled value-only interval Newton-Euler: a bound on |tau| over boxes of (q, qd, qdd).

:func:`torque_magnitude_bound` evaluates the recursion of :func:`ur5e.interval_dynamics.
torque_jets` on values only (:class:`ur5e.intervals.Value`) one box at a time in a compiled
loop, instead of as thousands of small numpy operations over all boxes. It performs the same
floating-point operations in the same order: exact constants stay exact (a zero constant
makes a product vanish, a zero constant added is no operation, two constants combine
unrounded), interval sums and products move each end one ulp outward (``nextafter``), sine
and cosine two, so its bounds equal those of :func:`torque_magnitude_bound_reference` (the
numpy form, kept as the plain reference) bit for bit wherever libm's sin/cos return what
numpy's do; the tests check that equality. A scalar here is a tuple ``(lo, hi, exact)``:
``exact`` marks a constant (``lo == hi``), which the reference holds as a Python float.
"""

from __future__ import annotations

import math

import numpy as np

from ur5e.interval_dynamics import torque_jets
from ur5e.intervals import Interval, Jet, Value
from ur5e.jit import kernel
from ur5e.newton_euler import LINKS
from ur5e.parameters import GRAVITY_M_S2, NUM_JOINTS

# one scalar: (lo, hi, exact); exact marks a constant (lo == hi), a float in the reference
Bounds = tuple[float, float, bool]
Vector = tuple[Bounds, Bounds, Bounds]

_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi


@kernel
def _down(x: float) -> float:
    return np.nextafter(x, -np.inf)


@kernel
def _up(x: float) -> float:
    return np.nextafter(x, np.inf)


@kernel
def _const(x: float) -> tuple[float, float, bool]:
    return (x, x, True)


@kernel
def _plus_const(x: Bounds, k: float) -> Bounds:
    """Interval ``x`` plus exact ``k`` (``Interval.__add__`` with a float)."""
    if k == 0.0:
        return x
    return (_down(x[0] + k), _up(x[1] + k), False)


@kernel
def _add(a: Bounds, b: Bounds) -> Bounds:
    """``ur5e.intervals.add`` on (lo, hi, exact) scalars."""
    if a[2] and b[2]:
        return _const(a[0] + b[0])
    if b[2]:
        return _plus_const(a, b[0])
    if a[2]:
        return _plus_const(b, a[0])
    return (_down(a[0] + b[0]), _up(a[1] + b[1]), False)


@kernel
def _neg(a: Bounds) -> Bounds:
    return (-a[1], -a[0], a[2])


@kernel
def _times_const(x: Bounds, k: float) -> Bounds:
    """Interval ``x`` times exact nonzero ``k`` (``Interval.__mul__`` with a float)."""
    if k >= 0.0:
        return (_down(x[0] * k), _up(x[1] * k), False)
    return (_down(x[1] * k), _up(x[0] * k), False)


@kernel
def _mul(a: Bounds, b: Bounds) -> Bounds:
    """``ur5e.intervals.mul`` on (lo, hi, exact) scalars."""
    if (a[2] and a[0] == 0.0) or (b[2] and b[0] == 0.0):
        return _const(0.0)
    if a[2] and b[2]:
        return _const(a[0] * b[0])
    if b[2]:
        return _times_const(a, b[0])
    if a[2]:
        return _times_const(b, a[0])
    p0, p1, p2, p3 = a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]
    return (_down(min(min(p0, p1), min(p2, p3))), _up(max(max(p0, p1), max(p2, p3))), False)


@kernel
def _contains_phase(lo: float, hi: float, phase: float) -> bool:
    k = math.ceil((lo - phase) / _TWO_PI)
    return phase + _TWO_PI * k <= hi


@kernel
def _clip_unit(lo: float, hi: float, whole: bool) -> Bounds:
    if whole:
        return (-1.0, 1.0, False)
    return (max(lo, -1.0), min(hi, 1.0), False)


@kernel
def _sin_cos(x: Bounds) -> tuple[Bounds, Bounds]:
    """``interval_sin``, ``interval_cos`` of interval ``x`` (ends, peaks inside, 2 ulps)."""
    lo, hi = x[0], x[1]
    whole = (hi - lo) >= _TWO_PI
    a, b = np.sin(lo), np.sin(hi)
    s_lo = -1.0 if _contains_phase(lo, hi, -_HALF_PI) else _down(_down(min(a, b)))
    s_hi = 1.0 if _contains_phase(lo, hi, _HALF_PI) else _up(_up(max(a, b)))
    a, b = np.cos(lo), np.cos(hi)
    c_lo = -1.0 if _contains_phase(lo, hi, math.pi) else _down(_down(min(a, b)))
    c_hi = 1.0 if _contains_phase(lo, hi, 0.0) else _up(_up(max(a, b)))
    return _clip_unit(s_lo, s_hi, whole), _clip_unit(c_lo, c_hi, whole)


@kernel
def _vadd(u: Vector, v: Vector) -> Vector:
    return (_add(u[0], v[0]), _add(u[1], v[1]), _add(u[2], v[2]))


@kernel
def _scale(v: Vector, k: float) -> Vector:
    c = _const(k)
    return (_mul(v[0], c), _mul(v[1], c), _mul(v[2], c))


@kernel
def _cross(a: Vector, b: Vector) -> Vector:
    return (_add(_mul(a[1], b[2]), _neg(_mul(a[2], b[1]))),
            _add(_mul(a[2], b[0]), _neg(_mul(a[0], b[2]))),
            _add(_mul(a[0], b[1]), _neg(_mul(a[1], b[0]))))


@kernel
def _const_vector(r: np.ndarray) -> Vector:
    return (_const(r[0]), _const(r[1]), _const(r[2]))


@kernel
def _dot_const(r: np.ndarray, v: Vector) -> Bounds:
    """``v . r`` for an exact row ``r`` (3,), summed left to right."""
    return _add(_add(_mul(v[0], _const(r[0])), _mul(v[1], _const(r[1]))),
                _mul(v[2], _const(r[2])))


@kernel
def _mat_vec(m: np.ndarray, v: Vector) -> Vector:
    return (_dot_const(m[0], v), _dot_const(m[1], v), _dot_const(m[2], v))


@kernel
def _rot_to_child(c: Bounds, s: Bounds, ca: float, sa: float, v: Vector) -> Vector:
    """``R_i^T v = Rx(alpha)^T Rz(q)^T v``: a vector of frame i-1 in frame i."""
    kc, ks = _const(ca), _const(sa)
    u0 = _add(_mul(c, v[0]), _mul(s, v[1]))
    u1 = _add(_mul(c, v[1]), _neg(_mul(s, v[0])))
    return (u0, _add(_mul(v[2], ks), _mul(u1, kc)), _add(_mul(v[2], kc), _neg(_mul(u1, ks))))


@kernel
def _rot_to_parent(c: Bounds, s: Bounds, ca: float, sa: float, v: Vector) -> Vector:
    """``R_i v = Rz(q) Rx(alpha) v``: a vector of frame i in frame i-1."""
    kc, ks = _const(ca), _const(sa)
    u1 = _add(_mul(v[1], kc), _neg(_mul(v[2], ks)))
    u2 = _add(_mul(v[1], ks), _mul(v[2], kc))
    return (_add(_mul(c, v[0]), _neg(_mul(s, u1))), _add(_mul(s, v[0]), _mul(c, u1)), u2)


@kernel
def _point_acceleration(w: Vector, wd: Vector, a: Vector, r: np.ndarray) -> Vector:
    """``wd x r + w x (w x r) + a`` for the point at ``r`` (frame i) on link i."""
    rv = _const_vector(r)
    return _vadd(_vadd(_cross(wd, rv), _cross(w, _cross(w, rv))), a)


@kernel
def _store(out: np.ndarray, x: Bounds) -> None:
    """One scalar into ``out`` (3,): lo, hi, 1.0 if exact."""
    out[0], out[1], out[2] = x[0], x[1], 1.0 if x[2] else 0.0


@kernel
def _load(row: np.ndarray) -> Bounds:
    return (row[0], row[1], row[2] > 0.0)


@kernel
def _store_vector(out: np.ndarray, v: Vector) -> None:
    for k in range(3):
        _store(out[k], v[k])


@kernel
def _load_vector(rows: np.ndarray) -> Vector:
    return (_load(rows[0]), _load(rows[1]), _load(rows[2]))


@kernel
def _box_bound(lo: np.ndarray, hi: np.ndarray, twist: np.ndarray, p: np.ndarray,
               s_com: np.ndarray, lever: np.ndarray, mass: np.ndarray, inertia: np.ndarray,
               payload: np.ndarray, out: np.ndarray, frames: np.ndarray) -> None:
    """Bound on |tau_i| (6,) into ``out`` for one box: ``lo``, ``hi`` (3, 6) of q, qd, qdd;
    ``frames`` (6, 8, 3) is scratch for each link's cos, sin, force and moment."""
    zero = _const(0.0)
    w = (zero, zero, zero)
    wd = (zero, zero, zero)
    a = (zero, zero, _const(GRAVITY_M_S2))
    for i in range(NUM_JOINTS):
        s, c = _sin_cos((lo[0, i], hi[0, i], False))
        qd = (lo[1, i], hi[1, i], False)
        qdd = (lo[2, i], hi[2, i], False)
        ca, sa = twist[i, 0], twist[i, 1]
        w_parent = w
        w = _rot_to_child(c, s, ca, sa, (w[0], w[1], _add(w[2], qd)))
        wd = _rot_to_child(c, s, ca, sa, (_add(wd[0], _mul(w_parent[1], qd)),
                                          _add(wd[1], _neg(_mul(w_parent[0], qd))),
                                          _add(wd[2], qdd)))
        a = _point_acceleration(w, wd, _rot_to_child(c, s, ca, sa, a), p[i])
        force = _scale(_point_acceleration(w, wd, a, s_com[i]), mass[i])
        moment = _vadd(_mat_vec(inertia[i], wd), _cross(w, _mat_vec(inertia[i], w)))
        moment = _vadd(moment, _cross(_const_vector(lever[i]), force))
        if i == NUM_JOINTS - 1 and payload[0] > 0.0:
            pay = _scale(_point_acceleration(w, wd, a, payload[1:4]), payload[0])
            force = _vadd(force, pay)
            moment = _vadd(moment, _cross(_const_vector(payload[4:7]), pay))
        _store(frames[i, 0], c)
        _store(frames[i, 1], s)
        _store_vector(frames[i, 2:5], force)
        _store_vector(frames[i, 5:8], moment)
    f = (zero, zero, zero)
    n = (zero, zero, zero)
    for i in range(NUM_JOINTS - 1, -1, -1):
        if i < NUM_JOINTS - 1:
            c, s = _load(frames[i + 1, 0]), _load(frames[i + 1, 1])
            ca, sa = twist[i + 1, 0], twist[i + 1, 1]
            f_child, n_child = f, n
            f = _rot_to_parent(c, s, ca, sa, f_child)
            n = _rot_to_parent(c, s, ca, sa, n_child)
        n = _vadd(_vadd(n, _cross(_const_vector(p[i]), f)), _load_vector(frames[i, 5:8]))
        f = _vadd(f, _load_vector(frames[i, 2:5]))
        tau = _add(_mul(n[1], _const(twist[i, 1])), _mul(n[2], _const(twist[i, 0])))
        out[i] = max(abs(tau[0]), abs(tau[1]))


@kernel
def _boxes_bound(lo: np.ndarray, hi: np.ndarray, twist: np.ndarray, p: np.ndarray,
                 s_com: np.ndarray, lever: np.ndarray, mass: np.ndarray,
                 inertia: np.ndarray, payload: np.ndarray) -> np.ndarray:
    """(G, 6) bounds for boxes ``lo``, ``hi`` (G, 3, 6)."""
    out = np.zeros((lo.shape[0], NUM_JOINTS))
    frames = np.zeros((NUM_JOINTS, 8, 3))
    for g in range(lo.shape[0]):
        _box_bound(lo[g], hi[g], twist, p, s_com, lever, mass, inertia, payload, out[g], frames)
    return out


def _payload_row(payload_kg: float, payload_p_TP_m: tuple[float, float, float]) -> np.ndarray:
    """(7,) mass [kg], position on the flange [m] and lever from origin 5 [m] (p_6 + r)."""
    p6 = LINKS[-1].p_m
    lever = tuple(a + r for a, r in zip(p6, payload_p_TP_m))
    return np.array([payload_kg, *payload_p_TP_m, *lever], dtype=float)


def _link_arrays() -> tuple[np.ndarray, ...]:
    """The links' constants as arrays: twist (cos, sin), p_i, s_i, p_i + s_i, m_i, I_i."""
    twist = np.array([(k.cos_alpha, k.sin_alpha) for k in LINKS])
    p = np.array([k.p_m for k in LINKS])
    s = np.array([k.s_m for k in LINKS])
    # the lever summed as the reference sums it (Python floats: the same IEEE sums)
    lever = np.array([tuple(a + r for a, r in zip(k.p_m, k.s_m)) for k in LINKS])
    mass = np.array([k.mass_kg for k in LINKS])
    inertia = np.array([k.inertia_kgm2 for k in LINKS])
    arrays = (twist, p, s, lever, mass, inertia)
    for x in arrays:
        x.flags.writeable = False
    return arrays


def torque_magnitude_bound(q: Interval, qd: Interval, qdd: Interval, payload_kg: float = 0.0,
                           payload_p_TP_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
                           ) -> np.ndarray:
    """(G, 6) bound on |tau_i| [N m] over each box: ``q`` [rad], ``qd`` [rad/s], ``qdd``
    [rad/s^2] each (G, 6) intervals; compiled, bit for bit the reference's bound."""
    lo = np.ascontiguousarray(np.stack([q.lo, qd.lo, qdd.lo], axis=1), dtype=float)
    hi = np.ascontiguousarray(np.stack([q.hi, qd.hi, qdd.hi], axis=1), dtype=float)
    twist, p, s, lever, mass, inertia = _LINK_ARRAYS
    return _boxes_bound(lo, hi, twist, p, s, lever, mass, inertia,
                        _payload_row(payload_kg, payload_p_TP_m))


def torque_magnitude_bound_reference(q: Interval, qd: Interval, qdd: Interval,
                                     payload_kg: float = 0.0,
                                     payload_p_TP_m: tuple[float, float, float] = (0.0, 0.0,
                                                                                   0.0),
                                     ) -> np.ndarray:
    """The plain numpy form of :func:`torque_magnitude_bound`: :func:`torque_jets` on
    value-only jets over all boxes at once."""
    n = q.lo.shape[1]
    q_v, qd_v, qdd_v = ([Value(Interval(x.lo[:, i], x.hi[:, i])) for i in range(n)]
                        for x in (q, qd, qdd))
    tau = torque_jets(q_v, qd_v, qdd_v, payload_kg, payload_p_TP_m)
    bound = np.zeros((q.lo.shape[0], n))
    for i, t in enumerate(tau):
        bound[:, i] = t.f.magnitude() if isinstance(t, Jet) else abs(t)
    return bound


def warm_up() -> None:
    """Compile (or load) the kernel on one box, with and without a payload."""
    box = Interval(np.zeros((1, NUM_JOINTS)), np.full((1, NUM_JOINTS), 0.1))
    torque_magnitude_bound(box, box, box)
    torque_magnitude_bound(box, box, box, 1.0, (0.0, 0.0, 0.05))


_LINK_ARRAYS = _link_arrays()

__all__ = ["torque_magnitude_bound", "torque_magnitude_bound_reference", "warm_up"]
