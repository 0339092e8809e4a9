"""Published UR5e parameters, in Universal Robots' standard DH convention.

Sources (see ``shared/reference/facts.md``): Universal Robots' support article "DH
parameters for calculations of kinematics and dynamics" (DH table, link masses, centres of
mass in the DH frames) and Universal_Robots_ROS2_Description ``config/ur5e/*.yaml``
(release 2.4.5) for the rotational inertias.

The inertia tensors are NOT published by Universal Robots (they call them negligible). The
values below are the ROS description's diagonal cylinder approximations, taken about each
link's centre of mass, with the cylinder's symmetry axis laid along the link's physical axis
expressed in the DH frame (the upper arm and forearm along their DH x axes, the shoulder and
wrist housings along the axis of the joint they carry). They are approximations; torques
computed with them are dominated by the published masses and centres of mass.

Standard DH: ``X_{i-1,i} = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

NUM_JOINTS = 6

JOINT_NAMES: tuple[str, ...] = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)

LINK_NAMES: tuple[str, ...] = (
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
)


@dataclass(frozen=True)
class DhRow:
    """One row of the standard DH table: lengths in metres, twist in radians."""

    d_m: float
    a_m: float
    alpha_rad: float


@dataclass(frozen=True)
class LinkInertial:
    """Mass [kg], centre of mass in the link's DH frame [m], central inertia [kg m^2].

    ``inertia_diag_kgm2`` are the principal moments about the centre of mass, along the
    axes of the link's DH frame (an approximation, see the module docstring).
    """

    mass_kg: float
    p_LCm_m: tuple[float, float, float]
    inertia_diag_kgm2: tuple[float, float, float]


DH_TABLE: tuple[DhRow, ...] = (
    DhRow(d_m=0.1625, a_m=0.0, alpha_rad=math.pi / 2),
    DhRow(d_m=0.0, a_m=-0.425, alpha_rad=0.0),
    DhRow(d_m=0.0, a_m=-0.3922, alpha_rad=0.0),
    DhRow(d_m=0.1333, a_m=0.0, alpha_rad=math.pi / 2),
    DhRow(d_m=0.0997, a_m=0.0, alpha_rad=-math.pi / 2),
    DhRow(d_m=0.0996, a_m=0.0, alpha_rad=0.0),
)

# ROS moments (ixx, iyy, izz of the cylinder, izz about its axis) mapped onto DH axes:
# shoulder and wrists carry their joint's axis, which is y of DH frames 1, 4 and 5 and z of
# frame 6; the upper arm and forearm lie along x of DH frames 2 and 3.
LINK_INERTIALS: tuple[LinkInertial, ...] = (
    LinkInertial(3.761, (0.0, -0.02561, 0.00193), (0.0102675, 0.00666, 0.0102675)),
    LinkInertial(8.058, (0.2125, 0.0, 0.11336), (0.0151074, 0.133886, 0.133886)),
    LinkInertial(2.846, (0.15, 0.0, 0.0265), (0.004095, 0.0312094, 0.0312094)),
    LinkInertial(1.37, (0.0, -0.0018, 0.01634), (0.0025599, 0.0021942, 0.0025599)),
    LinkInertial(1.3, (0.0, 0.0018, 0.01634), (0.0025599, 0.0021942, 0.0025599)),
    LinkInertial(0.365, (0.0, 0.0, -0.001159), (9.89e-5, 9.89e-5, 1.321e-4)),
)

EFFORT_LIMITS_NM = np.array([150.0, 150.0, 150.0, 28.0, 28.0, 28.0])
SPEED_LIMITS_RAD_S = np.full(NUM_JOINTS, math.pi)
# The hardware's joint range is +-360 degrees on every joint.
POSITION_LIMITS_RAD = np.full(NUM_JOINTS, 2.0 * math.pi)
RATED_PAYLOAD_KG = 5.0
GRAVITY_M_S2 = 9.81
