"""Visual geometry of the UR5e from primitives, in each link's DH frame.

Drake's UR meshes live in a model archive that cannot be downloaded here, so the arm is
drawn with cylinders and spheres sized after the real one: a grey tube for each of the
upper arm and forearm, a blue-capped housing along every joint axis, a dark flange.
Geometry only; nothing here affects the dynamics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ur5e.parameters import DH_TABLE

SILVER = (0.78, 0.80, 0.82, 1.0)
UR_BLUE = (0.33, 0.62, 0.82, 1.0)
DARK = (0.20, 0.21, 0.23, 1.0)
PAYLOAD_ORANGE = (0.95, 0.55, 0.15, 1.0)


@dataclass(frozen=True)
class VisualCylinder:
    """A cylinder on a body: centre and axis in the body's DH frame [m]."""

    name: str
    center_m: tuple[float, float, float]
    axis: tuple[float, float, float]
    radius_m: float
    length_m: float
    rgba: tuple[float, float, float, float]


def _rotation_z_to(axis: np.ndarray) -> np.ndarray:
    """A rotation matrix whose third column is the unit vector ``axis``."""
    z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def cylinder_pose(cylinder: VisualCylinder) -> tuple[np.ndarray, np.ndarray]:
    """The rotation (3, 3) and translation (3,) [m] placing a z-aligned cylinder."""
    return _rotation_z_to(np.array(cylinder.axis)), np.array(cylinder.center_m)


def base_visuals() -> tuple[VisualCylinder, ...]:
    """The mounting base and the lower half of the joint-1 housing, in the base frame."""
    d1 = DH_TABLE[0].d_m
    return (
        VisualCylinder("base_plate", (0, 0, 0.0225), (0, 0, 1), 0.075, 0.045, DARK),
        VisualCylinder("base_column", (0, 0, 0.5 * (0.045 + d1)), (0, 0, 1), 0.06,
                       d1 - 0.045, SILVER),
    )


def link_visuals(link_index: int) -> tuple[VisualCylinder, ...]:
    """Cylinders of link ``link_index`` (0-based) in its own DH frame."""
    a2, a3 = DH_TABLE[1].a_m, DH_TABLE[2].a_m
    d4, d5, d6 = DH_TABLE[3].d_m, DH_TABLE[4].d_m, DH_TABLE[5].d_m
    shoulder_offset = 0.138
    elbow_offset = 0.131
    if link_index == 0:
        # Joint-1 cap (axis along y1, which is the base's vertical) and joint-2 housing.
        return (
            VisualCylinder("shoulder_cap", (0, -0.03, 0), (0, 1, 0), 0.062, 0.06, UR_BLUE),
            VisualCylinder("shoulder_housing", (0, 0, 0.5 * shoulder_offset), (0, 0, 1),
                           0.062, shoulder_offset + 0.02, SILVER),
        )
    if link_index == 1:
        length = -a2
        return (
            VisualCylinder("upper_arm_tube", (0.5 * length, 0, shoulder_offset), (1, 0, 0),
                           0.045, length, SILVER),
            VisualCylinder("shoulder_lift_cap", (length, 0, shoulder_offset + 0.01),
                           (0, 0, 1), 0.064, 0.04, UR_BLUE),
            VisualCylinder("elbow_housing", (0, 0, 0.5 * shoulder_offset), (0, 0, 1), 0.055,
                           shoulder_offset, SILVER),
        )
    if link_index == 2:
        length = -a3
        z_tube = shoulder_offset - elbow_offset
        return (
            VisualCylinder("forearm_tube", (0.5 * length, 0, z_tube), (1, 0, 0), 0.038,
                           length, SILVER),
            VisualCylinder("elbow_cap", (length, 0, shoulder_offset + 0.005), (0, 0, 1),
                           0.056, 0.03, UR_BLUE),
            VisualCylinder("wrist_1_housing", (0, 0, 0.5 * d4), (0, 0, 1), 0.045, d4 + 0.02,
                           SILVER),
        )
    if link_index == 3:
        return (
            VisualCylinder("wrist_1_cap", (0, 0.5 * 0.02 - 0.02, 0), (0, 1, 0), 0.046, 0.02,
                           UR_BLUE),
            VisualCylinder("wrist_2_housing", (0, 0, 0.5 * d5), (0, 0, 1), 0.045, d5 + 0.02,
                           SILVER),
        )
    if link_index == 4:
        return (
            VisualCylinder("wrist_2_cap", (0, 0.01, 0), (0, 1, 0), 0.046, 0.02, UR_BLUE),
            VisualCylinder("wrist_3_housing", (0, 0, 0.5 * d6 - 0.01), (0, 0, 1), 0.045,
                           d6 - 0.02, SILVER),
        )
    if link_index == 5:
        return (
            VisualCylinder("flange", (0, 0, -0.006), (0, 0, 1), 0.032, 0.012, DARK),
        )
    raise IndexError(f"link index {link_index} outside 0..5")
