"""The UR5e robot: parameters, a Drake MultibodyPlant model, kinematics and dynamics.

This package knows nothing of planning; ``ctc`` and ``verification`` build on it. The
Drake model (``ur5e.model``) is imported on first use of one of its names, so what needs
only the errors or the parameters never loads Drake.
"""

import importlib

from ur5e.errors import InverseKinematicsError, JointVectorError, ModelError, ToolkitError
from ur5e.parameters import (
    DH_TABLE,
    EFFORT_LIMITS_NM,
    JOINT_NAMES,
    LINK_INERTIALS,
    LINK_NAMES,
    NUM_JOINTS,
    RATED_PAYLOAD_KG,
    SPEED_LIMITS_RAD_S,
    DhRow,
    LinkInertial,
)

__all__ = [
    "DH_TABLE",
    "EFFORT_LIMITS_NM",
    "JOINT_NAMES",
    "LINK_INERTIALS",
    "LINK_NAMES",
    "NUM_JOINTS",
    "RATED_PAYLOAD_KG",
    "SPEED_LIMITS_RAD_S",
    "TOOL_FRAME_NAME",
    "DhRow",
    "InverseKinematicsError",
    "JointVectorError",
    "LinkInertial",
    "ModelCache",
    "ModelError",
    "ToolkitError",
    "UR5eHandles",
    "UR5eModel",
    "add_ur5e",
    "build_ur5e",
    "dh_transform",
    "load_model",
]

# Names of ur5e.model, imported on first use (PEP 562): Drake costs ~0.5 s CPU to import.
_MODEL_NAMES = frozenset({"TOOL_FRAME_NAME", "ModelCache", "UR5eHandles", "UR5eModel",
                          "add_ur5e", "build_ur5e", "dh_transform", "load_model"})


def __getattr__(name: str) -> object:
    if name in _MODEL_NAMES:
        return getattr(importlib.import_module("ur5e.model"), name)
    raise AttributeError(f"module 'ur5e' has no attribute {name!r}")
