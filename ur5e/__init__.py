"""The UR5e robot: parameters, a Drake MultibodyPlant model, kinematics and dynamics.

This package knows nothing of planning; ``ctc`` and ``verification`` build on it.
"""

from ur5e.errors import InverseKinematicsError, JointVectorError, ModelError, ToolkitError
from ur5e.model import (
    TOOL_FRAME_NAME,
    ModelCache,
    UR5eHandles,
    UR5eModel,
    add_ur5e,
    build_ur5e,
    dh_transform,
    load_model,
)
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
