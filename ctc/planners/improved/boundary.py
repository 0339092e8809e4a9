"""The boundary motion of a path: path speed and acceleration at its ends.

The problem states joint velocities and accelerations at both ends; a path-following time
law needs them as path speed and path acceleration, first in the path's own coordinate,
then in arc length (the coordinate the improved CTC retimes in).
"""

from __future__ import annotations

import numpy as np

from ctc.core.path import JointPath
from ctc.core.problem import PlanningProblem
from ctc.errors import PlanningError
from ctc.planners.base import PlannerKind, PlanStatus
from ctc.topp.smoothing import BoundaryMotion

# How far a stated boundary acceleration may be from a motion along the path, relative to
# max(1, its norm) [-]: what the chain rule leaves after rounding, not a modelling slack.
ACCELERATION_ALONG_PATH_REL = 1e-6


def boundary_on_stated_path(path: JointPath, problem: PlanningProblem) -> dict[str, float]:
    """Path speed and acceleration at both ends of a stated path from the boundary states.

    Along q(s): qd = q' sdot and qdd = q'' sdot^2 + q' sddot, so sdot = qd.q'/|q'|^2 and
    sddot = (qdd - q'' sdot^2).q'/|q'|^2; a boundary state that no motion along the path
    has (velocity off the tangent, or acceleration off q'' sdot^2 + q' sddot) is refused.
    """
    out = {}
    for end, s_value, v, a in (("start", path.breaks[0], problem.start_velocity_rad_s,
                                problem.start_acceleration_rad_s2),
                               ("end", path.s_end, problem.end_velocity_rad_s,
                                problem.end_acceleration_rad_s2)):
        tangent = path.evaluate(np.array([s_value]), 1)[0]
        curvature = path.evaluate(np.array([s_value]), 2)[0]
        tt = float(tangent @ tangent)
        if tt <= 1e-24:
            raise PlanningError(f"the stated path's tangent vanishes at its {end}",
                                planner=PlannerKind.IMPROVED.value,
                                status=PlanStatus.INVALID_INPUT)
        speed = float(v @ tangent) / tt
        if np.linalg.norm(v - tangent * speed) > 1e-9 * max(1.0, float(np.linalg.norm(v))):
            raise PlanningError(f"the {end} velocity is not along the stated path",
                                planner=PlannerKind.IMPROVED.value,
                                status=PlanStatus.INVALID_INPUT)
        tangential = a - curvature * speed**2
        acceleration = float(tangential @ tangent) / tt
        residual = float(np.linalg.norm(tangential - tangent * acceleration))
        if residual > ACCELERATION_ALONG_PATH_REL * max(1.0, float(np.linalg.norm(a))):
            raise PlanningError(
                f"the {end} acceleration is not a motion along the stated path (off it by "
                f"{residual:.3g} rad/s^2)", planner=PlannerKind.IMPROVED.value,
                status=PlanStatus.INVALID_INPUT,
                details={"end": end, "residual_rad_s2": residual,
                         "limit_rel": ACCELERATION_ALONG_PATH_REL})
        out[f"{end}_speed"] = speed
        out[f"{end}_acceleration"] = acceleration
    return out


def arc_boundary(path: JointPath, boundary: dict[str, float]
                 ) -> tuple[BoundaryMotion, BoundaryMotion]:
    """Boundary path speed/acceleration converted from the path coordinate to arc length.

    sigma_dot = L sdot and sigma_ddot = L sddot + L' sdot^2 with L = ||q'||, L' = q'.q''/L.
    """
    out = []
    ends = np.array([path.breaks[0], path.s_end])
    first, second = path.evaluate(ends, 1), path.evaluate(ends, 2)  # both ends at once
    for end, d1, d2 in (("start", first[0], second[0]), ("end", first[1], second[1])):
        L = float(np.linalg.norm(d1))
        dL = float(d1 @ d2) / L
        speed, accel = boundary[f"{end}_speed"], boundary[f"{end}_acceleration"]
        out.append(BoundaryMotion(L * speed, L * accel + dL * speed**2))
    return out[0], out[1]
