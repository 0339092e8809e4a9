"""The toppra package as a baseline: TOPP-RA (Pham & Pham 2018) on the stated path.

toppra solves the same time-optimal path parameterization as
:mod:`ctc.planners.baselines.drake_socp` by reachability analysis (one small LP per grid
point) instead of one convex program. The path is handed to toppra as an exact adapter of
the :class:`JointPath` (by default the not-a-knot cubic spline through the waypoints, which
is what toppra's own SplineInterpolator builds); limits are toppra's
``JointVelocityConstraint``, ``JointAccelerationConstraint`` and ``JointTorqueConstraint``
(fed by the UR5e inverse dynamics with the spec's payload), all with the discretisation
chosen in the config (default: toppra's "interpolation" scheme, which imposes each limit at
both ends of every grid interval). toppra's output with ``ParametrizeConstAccel`` has
piecewise constant path acceleration on its grid, so it is converted exactly with
:func:`ctc.topp.timelaw.compose_exact`.

toppra cannot express the velocity-derated acceleration bound of Eq. 9
(``a_i0 - k_i ||q'|| sqrt(b)`` is not linear in b). It is handled conservatively, as in the
Drake baseline: a canonical linear toppra constraint with sqrt(b) replaced by its tangent
at bbar, ``(b + bbar) / (2 sqrt(bbar))``, which lies above sqrt(b) for every b, so the bound
is tightened, never loosened; bbar is iterated at toppra's previous solution (first pass
without derating) until the duration changes by less than ``derating_tolerance``.

toppra returns None (or NaN) on failure; that becomes :class:`PlanningError` saying which
stage failed and toppra's return code.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING

import numpy as np

from ctc.core.path import JointPath
from ctc.core.problem import PlanningProblem
from ctc.core.spec import ConstraintSpec
from ctc.core.validate import Rule, check_fields, check_range, check_type
from ctc.errors import PlanningError
from ctc.planners.base import Planner, PlannerKind, PlanOutput, PlanStatus
from ctc.planners.baselines.common import baseline_output, baseline_setup, explain_baseline_failure
from ctc.topp.timelaw import GridTimeLaw, time_law_from_sdot
from ur5e.model import ModelCache, UR5eModel

if TYPE_CHECKING:
    from toppra.algorithm import TOPPRA
    from toppra.interpolator import AbstractGeometricPath

PLANNER = PlannerKind.TOPPRA.value
# Relative step inside toppra's controllable/reachable set for a free end speed (b = sdot^2).
FREE_SPEED_BACKOFF = 1e-9


class ToppraDiscretization(Enum):
    """toppra's discretisation of every constraint."""

    INTERPOLATION = "interpolation"  # at both ends of each grid interval
    COLLOCATION = "collocation"      # at the start of each grid interval only


class ToppraSolverWrapper(Enum):
    """toppra's LP solver wrappers that ship with the package."""

    SEIDEL = "seidel"


@dataclass(frozen=True)
class ToppraConfig:
    """Settings of :class:`ToppraPlanner`.

    ``grid_intervals``: uniform intervals over the path (the path's breaks are added, so
    the grid is the Drake baseline's); ``discretization``; ``solver_wrapper``;
    ``derating_max_iterations``, ``derating_tolerance`` (relative change of the duration)
    and ``derating_floor_rel`` (tangent points below this fraction of max(b) are raised to
    it) of the Eq. 9 linearisation loop.
    """

    grid_intervals: int = 100
    discretization: ToppraDiscretization = ToppraDiscretization.INTERPOLATION
    solver_wrapper: ToppraSolverWrapper = ToppraSolverWrapper.SEIDEL
    derating_max_iterations: int = 20
    derating_tolerance: float = 1e-6
    derating_floor_rel: float = 1e-6

    def __post_init__(self) -> None:
        check_fields(self, Rule.INTEGER_AT_LEAST, "grid_intervals", "derating_max_iterations",
                     minimum=1)
        check_type(self, "discretization", ToppraDiscretization)
        check_type(self, "solver_wrapper", ToppraSolverWrapper)
        for name in ("derating_tolerance", "derating_floor_rel"):
            check_range(self, name, 0.0, 1.0, low_open=True, high_open=True)


def toppra_path(path: JointPath) -> object:
    """An exact toppra geometric path over ``path`` (same polynomials, same s)."""
    from toppra.interpolator import AbstractGeometricPath

    class JointPathAdapter(AbstractGeometricPath):
        """toppra view of a :class:`JointPath`: q, q', q'' at path positions."""

        def __call__(self, path_positions: object, order: int = 0) -> np.ndarray:
            s = np.asarray(path_positions, dtype=float)
            values = path.evaluate(np.atleast_1d(s), order)
            return values[0] if s.ndim == 0 else values

        @property
        def dof(self) -> int:
            return path.num_joints

        @property
        def path_interval(self) -> np.ndarray:
            return np.array([path.breaks[0], path.s_end])

        @property
        def waypoints(self) -> tuple[np.ndarray, np.ndarray]:
            return path.waypoint_s, path.evaluate(path.waypoint_s)

    return JointPathAdapter()


def _derating_constraint(spec: ConstraintSpec, tangent_b: np.ndarray,
                         discretization: object) -> object:
    """toppra canonical linear constraint: Eq. 9 with sqrt(b) by its tangent at tangent_b.

    Rows ``+-(q' u + q'' x) + kappa x + rho <= a_0`` with kappa = k||q'||/(2 sqrt(bbar)),
    rho = k||q'|| sqrt(bbar)/2, per gridpoint (toppra: ``a u + b x + c = v, F v <= g``).
    """
    from toppra.constraint import DiscretizationType, LinearConstraint
    from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

    a0 = np.asarray(spec.acceleration_max_rad_s2, dtype=float)
    k = np.asarray(spec.velocity_derating_per_s, dtype=float)

    class LinearisedDeratedAcceleration(LinearConstraint):
        """Eq. 9 derated joint acceleration, linearised conservatively at given b."""

        def __init__(self) -> None:
            super().__init__()
            self.set_discretization_type(discretization)
            self.identical = True
            self._format_string = "    Linearised derated acceleration (Eq. 9)\n"

        def compute_constraint_params(self, path: AbstractGeometricPath,
                                      gridpoints: np.ndarray,
                                      *args: object, **kwargs: object) -> tuple:
            dq = path(gridpoints, 1)
            ddq = path(gridpoints, 2)
            root = np.sqrt(tangent_b)[:, None]
            slope = k[None, :] * np.linalg.norm(dq, axis=1)[:, None]
            kappa = slope / (2.0 * root)
            rho = slope * root / 2.0
            a = np.hstack([dq, -dq])
            b = np.hstack([ddq + kappa, -ddq + kappa])
            c = np.hstack([rho, rho])
            n2 = a.shape[1]
            F = np.eye(n2)
            g = np.concatenate([a0, a0])
            if self.discretization_type == DiscretizationType.Interpolation:
                return canlinear_colloc_to_interpolate(a, b, c, F, g, None, None, gridpoints,
                                                       identical=True)
            return a, b, c, F, g, None, None

    return LinearisedDeratedAcceleration()


def _constraints(spec: ConstraintSpec, model: UR5eModel | None, discretization: object,
                 tangent_b: np.ndarray | None) -> list:
    import toppra.constraint as tc

    vmax = np.asarray(spec.velocity_max_rad_s, dtype=float)
    amax = np.asarray(spec.acceleration_max_rad_s2, dtype=float)
    out = [tc.JointVelocityConstraint(np.column_stack([-vmax, vmax]))]
    if tangent_b is None or not spec.has_derating:
        out.append(tc.JointAccelerationConstraint(np.column_stack([-amax, amax]),
                                                  discretization_scheme=discretization))
    else:
        out.append(_derating_constraint(spec, tangent_b, discretization))
    if spec.torque_max_Nm is not None and model is not None:
        tau = np.asarray(spec.torque_max_Nm, dtype=float)
        out.append(tc.JointTorqueConstraint(model.inverse_dynamics,
                                            np.column_stack([-tau, tau]),
                                            np.zeros(spec.num_joints),
                                            discretization_scheme=discretization))
    return out


def _resolve_free_speeds(instance: TOPPRA, sdot_start: float | None,
                         sdot_end: float | None) -> tuple[float, float]:
    """Boundary path speeds for toppra, which takes them fixed; None ends are free.

    A free start takes the top of toppra's controllable set at s_0 (towards the end's
    speed range); a free end the top of the set reachable from the start. The time-optimal
    profile is the pointwise largest feasible one, so fixing a free end at its largest
    reachable speed loses nothing. Both are taken a relative ``FREE_SPEED_BACKOFF`` inside
    the set: at its exact edge toppra's one-step LPs fail by rounding (seen on a clamped
    two-waypoint spline under payload5: "controllable set at step [99 / 101] can't be
    computed").
    """
    if sdot_start is not None and sdot_end is not None:
        return sdot_start, sdot_end
    N = len(instance.gridpoints) - 1
    if sdot_end is None:
        feasible = instance.compute_feasible_sets()
        end_range = np.sqrt(np.maximum(feasible[N], 0.0))
    else:
        feasible = None
        end_range = np.array([sdot_end, sdot_end])
    if sdot_start is None:
        K = instance.compute_controllable_sets(*end_range)
        sdot_start = float(np.sqrt(max(K[0, 1], 0.0) * (1.0 - FREE_SPEED_BACKOFF))) \
            if np.all(np.isfinite(K[0])) \
            else float("nan")
    if sdot_end is None:
        L = instance.compute_reachable_sets(sdot_start, sdot_start)
        top = min(L[N, 1], feasible[N, 1]) if np.all(np.isfinite(L[N])) else float("nan")
        sdot_end = float(np.sqrt(max(top, 0.0) * (1.0 - FREE_SPEED_BACKOFF)))
    if not (np.isfinite(sdot_start) and np.isfinite(sdot_end)):
        raise PlanningError(
            "toppra found no controllable/reachable path speed at a free end",
            planner=PLANNER, status=PlanStatus.INFEASIBLE,
            details={"sdot_start": sdot_start, "sdot_end": sdot_end})
    return sdot_start, sdot_end


def run_toppra(path: JointPath, grid: np.ndarray, spec: ConstraintSpec,
               model: UR5eModel | None, sdot_start: float | None,
               sdot_end: float | None, config: ToppraConfig, tangent_b: np.ndarray | None = None
               ) -> tuple[GridTimeLaw, dict[str, object]]:
    """One toppra solve: TOPPRA with ``ParametrizeConstAccel``; its law and its report."""
    import toppra.algorithm as ta
    import toppra.constraint as tc

    discretization = (tc.DiscretizationType.Interpolation
                      if config.discretization is ToppraDiscretization.INTERPOLATION
                      else tc.DiscretizationType.Collocation)
    constraints = _constraints(spec, model, discretization, tangent_b)
    instance = ta.TOPPRA(constraints, toppra_path(path), gridpoints=grid,
                         solver_wrapper=config.solver_wrapper.value,
                         parametrizer="ParametrizeConstAccel")
    try:
        sd_start, sd_end = _resolve_free_speeds(instance, sdot_start, sdot_end)
    except AssertionError as exc:  # toppra asserts sdmin <= sdmax on an empty set
        raise PlanningError(
            "toppra found no controllable path speed (its set computation failed: "
            f"{exc!r})", planner=PLANNER, status=PlanStatus.INFEASIBLE,
            details={"sdot_start": sdot_start, "sdot_end": sdot_end}) from exc
    # toppra logs a warning and returns None on failure; we raise instead.
    output = instance.compute_trajectory(sd_start, sd_end)
    data = instance.problem_data
    code = getattr(data.return_code, "name", str(data.return_code))
    if output is None or data.sd_vec is None or np.any(~np.isfinite(data.sd_vec)):
        controllable = data.K
        reason = str(data.return_code.value) if hasattr(data.return_code, "value") else code
        raise PlanningError(
            f"toppra found no parameterization: {reason}", planner=PLANNER,
            status=PlanStatus.INFEASIBLE, details={
                "toppra_return_code": code,
                "controllable_set_nan": bool(controllable is not None
                                             and np.isnan(controllable).any()),
                "sdot_start": sd_start, "sdot_end": sd_end})
    sd = np.maximum(np.asarray(data.sd_vec, dtype=float).reshape(-1), 0.0)
    law = time_law_from_sdot(np.asarray(data.gridpoints, dtype=float), sd)
    return law, {"toppra_return_code": code, "toppra_duration_s": float(output.duration),
                 "sdot_start_used": sd_start, "sdot_end_used": sd_end}


def solve_with_derating(path: JointPath, grid: np.ndarray, spec: ConstraintSpec,
                        model: UR5eModel | None, sdot_start: float | None,
                        sdot_end: float | None, config: ToppraConfig
                        ) -> tuple[GridTimeLaw, dict[str, object]]:
    """toppra once, then the Eq. 9 tangent-linearisation loop when the spec derates."""
    law, info = run_toppra(path, grid, spec, model, sdot_start, sdot_end, config)
    details: dict[str, object] = {"solves": 1, **info}
    if not spec.has_derating:
        return law, details
    history = [law.duration_s]
    converged = False
    for _ in range(config.derating_max_iterations):
        floor = config.derating_floor_rel * max(float(np.max(law.sdot_sq)), 1e-300)
        law, info = run_toppra(path, grid, spec, model, sdot_start, sdot_end, config,
                               np.maximum(law.sdot_sq, floor))
        history.append(law.duration_s)
        if len(history) > 2 and abs(history[-1] - history[-2]) \
                <= config.derating_tolerance * history[-1]:
            converged = True
            break
    details.update(info)
    details.update(
        solves=len(history),
        derating_handling="conservative tangent linearisation sqrt(b) <= (b + bbar) / "
                          "(2 sqrt(bbar)), iterated at toppra's previous solution",
        derating_durations_s=history, derating_converged=converged)
    return law, details


class ToppraPlanner(Planner):
    """The toppra package on the stated path (the ``toppra`` baseline).

    Same path, grid and boundary handling as
    :class:`ctc.planners.baselines.drake_socp.DrakeToppPlanner`; boundary accelerations,
    jerk and the position range are not imposed.
    """

    kind = PlannerKind.TOPPRA

    def __init__(self, config: ToppraConfig | None = None) -> None:
        self.config = config or ToppraConfig()
        check_type(self, "config", ToppraConfig)
        self._models = ModelCache()

    def _solve(self, problem: PlanningProblem) -> PlanOutput:
        setup = baseline_setup(problem, self.config.grid_intervals, self._models)
        try:
            law, details = solve_with_derating(setup.path, setup.grid_s, problem.spec,
                                               setup.model, setup.sdot_start, setup.sdot_end,
                                               self.config)
        except PlanningError as exc:
            raise explain_baseline_failure(exc, problem, setup) from exc
        details.update(discretization=self.config.discretization.value)
        interpolated = self.config.discretization is ToppraDiscretization.INTERPOLATION
        return baseline_output(
            problem, setup, law, details,
            ("both ends of every grid interval" if interpolated
             else "start of every grid interval") + "; not imposed between grid points")
