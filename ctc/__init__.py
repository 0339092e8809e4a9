"""Planning: problems, the shared trajectory type, constraint specs and the planners.

May use ``ur5e``; knows nothing of ``verification``.
"""

from ctc.errors import (
    InputFileError,
    ProblemError,
    SpecError,
    TrajectoryError,
    WaypointError,
)
from ctc.path import JointPath, SplineBoundary, path_from_hermite, spline_path
from ctc.planner import (
    Planner,
    PlannerKind,
    PlanningError,
    PlanOutput,
    PlanResult,
    PlanStatus,
)
from ctc.problem import PlanningProblem
from ctc.samples import TrajectorySamples, read_samples_csv
from ctc.spec import (
    BuiltinSpec,
    ConstraintSpec,
    Tolerance,
    builtin_spec,
    load_spec,
    spec_from_toml,
)
from ctc.trajectory import JointTrajectory
from ctc.waypoints import TABLE1, Waypoints, load_waypoints, read_waypoints_csv
from ur5e.errors import ToolkitError

__all__ = [
    "TABLE1",
    "BuiltinSpec",
    "ConstraintSpec",
    "InputFileError",
    "JointPath",
    "JointTrajectory",
    "PlanOutput",
    "PlanResult",
    "PlanStatus",
    "Planner",
    "PlannerKind",
    "PlanningError",
    "PlanningProblem",
    "ProblemError",
    "SpecError",
    "SplineBoundary",
    "Tolerance",
    "ToolkitError",
    "TrajectoryError",
    "TrajectorySamples",
    "WaypointError",
    "Waypoints",
    "builtin_spec",
    "load_spec",
    "load_waypoints",
    "path_from_hermite",
    "read_samples_csv",
    "read_waypoints_csv",
    "spec_from_toml",
    "spline_path",
]
