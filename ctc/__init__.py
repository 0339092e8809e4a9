"""Planning: problems, the shared trajectory type, constraint specs and the planners.

May use ``ur5e``; knows nothing of ``verification``.
"""

from ctc.adaptive_filter import AdaptiveScalingFilter, FilterConfig, FilterOutput, FilterStatus
from ctc.drake_topp import (
    DrakeSolver,
    DrakeToppConfig,
    DrakeToppPlanner,
    DrakeToppraConfig,
    DrakeToppraPlanner,
)
from ctc.ekf import AccelerationLimitEstimator, EkfConfig, LimitEstimate
from ctc.errors import (
    InputFileError,
    ProblemError,
    SpecError,
    TrajectoryError,
    WaypointError,
)
from ctc.improved import ImprovedCtcConfig, ImprovedCtcPlanner, ReferenceObjective
from ctc.online import (
    MeasuredState,
    OnlineConfig,
    OnlinePlanner,
    OnlineStatus,
    ReplanMode,
    Setpoint,
)
from ctc.path import ArcLength, JointPath, SplineBoundary, path_from_hermite, spline_path
from ctc.planner import (
    Planner,
    PlannerKind,
    PlanningError,
    PlanOutput,
    PlanResult,
    PlanStatus,
)
from ctc.problem import PlanningProblem
from ctc.qpso import SwarmConfig, SwarmResult, SwarmUpdate
from ctc.registry import UnknownPlannerError, make_planner, planner_class
from ctc.samples import TrajectorySamples, read_samples_csv
from ctc.spec import (
    BuiltinSpec,
    ConstraintSpec,
    Tolerance,
    builtin_spec,
    load_spec,
    spec_from_toml,
)
from ctc.toppra_planner import ToppraConfig, ToppraDiscretization, ToppraPlanner
from ctc.traditional import TraditionalCtcConfig, TraditionalCtcPlanner
from ctc.trajectory import JointTrajectory, concatenate
from ctc.waypoints import TABLE1, Waypoints, load_waypoints, read_waypoints_csv
from ur5e.errors import ToolkitError

__all__ = [
    "TABLE1",
    "AccelerationLimitEstimator",
    "AdaptiveScalingFilter",
    "ArcLength",
    "BuiltinSpec",
    "ConstraintSpec",
    "DrakeSolver",
    "DrakeToppConfig",
    "DrakeToppPlanner",
    "DrakeToppraConfig",
    "DrakeToppraPlanner",
    "EkfConfig",
    "FilterConfig",
    "FilterOutput",
    "FilterStatus",
    "ImprovedCtcConfig",
    "ImprovedCtcPlanner",
    "InputFileError",
    "JointPath",
    "JointTrajectory",
    "LimitEstimate",
    "MeasuredState",
    "OnlineConfig",
    "OnlinePlanner",
    "OnlineStatus",
    "PlanOutput",
    "PlanResult",
    "PlanStatus",
    "Planner",
    "PlannerKind",
    "PlanningError",
    "PlanningProblem",
    "ProblemError",
    "ReferenceObjective",
    "ReplanMode",
    "Setpoint",
    "SpecError",
    "SplineBoundary",
    "SwarmConfig",
    "SwarmResult",
    "SwarmUpdate",
    "Tolerance",
    "ToolkitError",
    "ToppraConfig",
    "ToppraDiscretization",
    "ToppraPlanner",
    "TraditionalCtcConfig",
    "TraditionalCtcPlanner",
    "TrajectoryError",
    "TrajectorySamples",
    "UnknownPlannerError",
    "WaypointError",
    "Waypoints",
    "builtin_spec",
    "concatenate",
    "load_spec",
    "load_waypoints",
    "make_planner",
    "path_from_hermite",
    "planner_class",
    "read_samples_csv",
    "read_waypoints_csv",
    "spec_from_toml",
    "spline_path",
]
