"""Settings of the improved CTC, and what its reference search minimises."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from ctc.core.validate import Rule, check_fields, check_range, check_type
from ctc.planners.improved.qpso import SwarmConfig
from ctc.topp.torque_rows import PathDynamicsSource


class ReferenceObjective(Enum):
    """What the swarm minimises for a candidate reference (durations, waypoint velocities).

    CRITICAL_DURATION is the paper's literal reading: the candidate's duration times the
    largest factor its dynamic critical function (Eq. 12) asks for. PATH_TIME applies the
    same dynamic limits along the candidate's path as a critical time law (max speed curve
    and acceleration budget), which ranks paths by how fast they can really be traversed.
    """

    CRITICAL_DURATION = "critical_duration"
    PATH_TIME = "path_time"


@dataclass(frozen=True)
class ImprovedCtcConfig:
    """Settings of the improved CTC; every figure has its unit in its name.

    ``smoothing_window_s`` is the averaging window when the spec has no jerk limit (two
    500 Hz control periods by default: the acceleration ramps over at least two setpoints).
    ``torque_utilisation`` plans torque slightly inside the limit because torque is
    enforced at grid points, not between them. ``local_repair_rounds`` bounds the local
    tightenings of a piece between rests where its smoothing overshoots
    (:mod:`ctc.planners.improved.local_repair`; 0 leaves every overshoot to the time scale);
    before them, up to ``grid_refinement_rounds`` refine the grid where the composed law
    overshoots, while its critical scale exceeds 1 + ``grid_refinement_from``
    (:mod:`ctc.planners.improved.grid_refinement`). The reference candidates within
    ``finalist_slack`` (a fraction) of the best on the ``selection_grid_intervals`` grid are
    judged again on the planning grid (0, the default: the coarse best is taken; 0.02 takes
    the bench's random tasks' median ratio to toppra from 1.0014 to 1.0009 at ~1.3x more
    planning time); never for waypoints on one line, where the straight line is the path.
    ``path_dynamics`` says where the retiming's torque rows come from (the compiled
    Newton-Euler recursion by default, or Drake); the critical scales and every final check
    of the finished trajectory use Drake either way.
    """

    swarm: SwarmConfig = field(default_factory=SwarmConfig)
    objective: ReferenceObjective = ReferenceObjective.PATH_TIME
    grid_intervals: int = 200
    selection_grid_intervals: int = 40
    finalist_slack: float = 0.0
    grid_turn_rad: float = 0.02
    jerk_curvature_share: float = 0.5
    samples_per_segment: int = 16
    smoothing_window_s: float = 0.004
    knot_spacing_s: float = 0.004
    torque_utilisation: float = 0.995
    repair_rounds: int = 3
    grid_refinement_rounds: int = 1
    grid_refinement_from: float = 5e-3
    local_repair_rounds: int = 2
    torque_dense_from: float = 0.8
    path_dynamics: PathDynamicsSource = PathDynamicsSource.NEWTON_EULER

    @classmethod
    def replanning(cls) -> ImprovedCtcConfig:
        """The configuration for replanning inside the control loop: a small swarm, coarse grids.

        The swarm is 6 particles for 4 iterations (default 20 x 40), the retiming grid 60
        intervals (default 200) and the selection grid 16 (default 40), with quintic knots
        every 8 ms (default 4 ms) and no local repair (an overshoot is left to the time
        scale). It plans the same way and is checked the same way (the planner never returns
        a trajectory that breaks a limit); its plans are a little longer.
        """
        return cls(swarm=SwarmConfig(particles=6, iterations=4), grid_intervals=60,
                   selection_grid_intervals=16, knot_spacing_s=0.008, local_repair_rounds=0,
                   grid_refinement_rounds=0, finalist_slack=0.0)

    def __post_init__(self) -> None:
        check_type(self, "swarm", SwarmConfig)
        check_type(self, "objective", ReferenceObjective)
        check_type(self, "path_dynamics", PathDynamicsSource)
        check_fields(self, Rule.INTEGER_AT_LEAST, "grid_intervals", minimum=10)
        check_range(self, "finalist_slack", 0.0, 1.0)
        check_fields(self, Rule.INTEGER_AT_LEAST, "local_repair_rounds",
                     "grid_refinement_rounds", minimum=0)
        check_range(self, "torque_utilisation", 0.0, 1.0, low_open=True)
        check_fields(self, Rule.POSITIVE, "smoothing_window_s", "knot_spacing_s",
                     "grid_refinement_from")
