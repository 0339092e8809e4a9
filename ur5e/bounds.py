"""Configuration-independent bounds on the UR5e's joint torques, from its parameters.

For joint i (axis z_i through o_i) and every body k it moves (mass m_k, centre of mass p_k,
central inertia I_k with largest eigenvalue lambda_k), with R_ik an upper bound on
||p_k - o_i|| over all configurations (the DH offsets sqrt(d^2 + a^2) of the links between
plus the centre of mass offset) and W = sum_j |qd_j|:

- |M_ij(q)| <= sum_(k >= max(i, j)) (m_k R_ik R_jk + lambda_k), as the columns of the
  bodies' Jacobians are bounded by |z_i x (p_k - o_i)| <= R_ik and |z_i| = 1;
- |g_i(q)| <= g sum_(k >= i) m_k R_ik;
- |C(q, qd) qd|_i <= W^2 sum_(k >= i) (3 m_k R_ik R_0k + 2 lambda_k): the velocity-product
  acceleration of a point at distance <= R_0k from every axis before it is at most
  3 W^2 R_0k, the angular one W^2, and the gyroscopic torque lambda_k W^2.

So |tau_i| <= sum_j |M_ij|max |qdd_j| + C_i W^2 + |g_i|max at any state. The bounds are
loose (they hold for every configuration), and are checked against Drake's inverse dynamics
on random states in the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ur5e.parameters import DH_TABLE, GRAVITY_M_S2, LINK_INERTIALS, NUM_JOINTS

SAFETY = 1.0 + 1e-9  # rounding in Drake's sums must not cross a bound that is touched


@dataclass(frozen=True)
class TorqueBounds:
    """|M_ij| (6, 6) [kg m^2], |g_i| (6,) [N m] and the velocity-product factor C_i (6,)
    [kg m^2] with |C(q, qd) qd|_i <= C_i (sum_j |qd_j|)^2, over all configurations."""

    mass_matrix_abs: np.ndarray
    gravity_abs_Nm: np.ndarray
    velocity_product: np.ndarray

    def torque_abs_Nm(self, speed_sum_rad_s: np.ndarray, acceleration_abs_rad_s2: np.ndarray,
                      ) -> np.ndarray:
        """(K, 6) bound on |tau| for W = sum_j |qd_j| (K,) and |qdd| (K, 6) or (6,)."""
        dynamic = self.dynamic_abs_Nm(speed_sum_rad_s, acceleration_abs_rad_s2)
        return dynamic + self.gravity_abs_Nm[None, :]

    def dynamic_abs_Nm(self, speed_sum_rad_s: np.ndarray, acceleration_abs_rad_s2: np.ndarray,
                       ) -> np.ndarray:
        """(K, 6) bound on |tau - g| = |M qdd + C(q, qd) qd| (see :meth:`torque_abs_Nm`)."""
        w = np.atleast_1d(np.asarray(speed_sum_rad_s, dtype=float))
        qdd = np.broadcast_to(np.asarray(acceleration_abs_rad_s2, dtype=float),
                              (w.size, NUM_JOINTS))
        return qdd @ self.mass_matrix_abs.T + (w * w)[:, None] * self.velocity_product[None, :]


def reach_bounds_m(payload_kg: float, payload_p_TP_m: tuple[float, float, float],
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """R (6, B) [m]: ||p_k - o_i|| <= R[i, k] for joint i and body k (links, then the
    payload when it has mass; 0 for bodies joint i does not move), with the bodies' masses
    (B,) [kg] and largest central inertia eigenvalues (B,) [kg m^2]."""
    lengths = np.array([math.hypot(r.d_m, r.a_m) for r in DH_TABLE])
    offsets = [float(np.linalg.norm(li.p_LCm_m)) for li in LINK_INERTIALS]
    masses = [li.mass_kg for li in LINK_INERTIALS]
    inertias = [float(np.max(np.linalg.eigvalsh(li.inertia_matrix()))) for li in LINK_INERTIALS]
    frames = list(range(1, NUM_JOINTS + 1))  # body k sits in DH frame k + 1
    if payload_kg > 0.0:
        offsets.append(float(np.linalg.norm(payload_p_TP_m)))
        masses.append(float(payload_kg))
        inertias.append(0.0)
        frames.append(NUM_JOINTS)
    R = np.zeros((NUM_JOINTS, len(masses)))
    for i in range(NUM_JOINTS):
        for k, frame in enumerate(frames):
            if frame > i:  # joint i (axis through frame i's origin) moves body k
                R[i, k] = float(np.sum(lengths[i:frame])) + offsets[k]
    return R, np.array(masses), np.array(inertias)


def torque_bounds(payload_kg: float = 0.0,
                  payload_p_TP_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
                  ) -> TorqueBounds:
    """The bounds of the module docstring for the arm with a point payload."""
    R, m, lam = reach_bounds_m(payload_kg, payload_p_TP_m)
    moved = R > 0.0
    M = np.zeros((NUM_JOINTS, NUM_JOINTS))
    for i in range(NUM_JOINTS):
        for j in range(NUM_JOINTS):
            both = moved[i] & moved[j]
            M[i, j] = float(np.sum((m * R[i] * R[j] + lam)[both]))
    gravity = GRAVITY_M_S2 * (R @ m)
    reach = R[0]
    product = np.array([float(np.sum((3.0 * m * R[i] * reach + 2.0 * lam)[moved[i]]))
                        for i in range(NUM_JOINTS)])
    return TorqueBounds(SAFETY * M, SAFETY * gravity, SAFETY * product)
