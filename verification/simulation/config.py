"""What one closed-loop run is: its scenario, the controller's gains and every setting.

**Scenarios**: ``table1`` (each planner's offline plan of Table 1, played through the
online loop), ``target-change`` (at 0.4 s the goal moves to another waypoint set; the
planner replans from the commanded state), ``limit-drop`` (at 0.3 s the rated acceleration
drops by 30% and the payload grows; the EKF tracks it; the filter and a retime follow).
Only ``limit-drop`` plans with the EKF's estimate; the others record it and plan with the
spec's limits.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from ctc.core.spec import ConstraintSpec, load_spec
from ctc.core.validate import Rule, check_fields, check_range, require
from ctc.online.config import ReplanMode, WorkerMode
from ctc.online.ekf import EkfConfig
from ctc.planners.base import PlannerKind
from ur5e.parameters import EFFORT_LIMITS_NM, NUM_JOINTS

# The goal the target-change scenario switches to: two waypoints inside Table 2's ranges,
# reachable from anywhere on Table 1's motion at 0.4 s (every joint can stop inside its
# range from there).
TARGET_CHANGE_WAYPOINTS_RAD = (
    (1.2, 0.4, -1.0, -1.8, 0.3, -0.2),
    (0.4, -0.3, -1.3, -2.4, -0.5, 0.2),
)


class Scenario(Enum):
    """The closed-loop scenarios: Table 1 played online, a goal that moves, a limit that
    drops (see the module docstring)."""

    TABLE1 = "table1"
    TARGET_CHANGE = "target-change"
    LIMIT_DROP = "limit-drop"


@dataclass(frozen=True)
class ControllerGains:
    """Computed-torque gains, every joint alike, from one natural frequency w [rad/s].

    With ``integral`` (default) the error dynamics e''' + Kd e'' + Kp e' + Ki e = 0 get a
    triple pole at -w: Kp = 3 w^2 [1/s^2], Kd = 3 w [1/s], Ki = w^3 [1/s^3] (the integral
    removes the static error of the payload the controller does not know); it does not
    integrate on a joint whose torque saturates (anti-windup) and its contribution is
    clamped at +-``integral_clamp_rad_s2``. Without, PD with Kp = w^2, Kd = 2 zeta w.
    """

    natural_frequency_rad_s: float = 40.0
    damping_ratio: float = 1.0
    integral: bool = True
    integral_clamp_rad_s2: float = 2000.0

    def __post_init__(self) -> None:
        check_fields(self, Rule.POSITIVE, "natural_frequency_rad_s", "damping_ratio",
                     "integral_clamp_rad_s2")

    @property
    def kp_per_s2(self) -> float:
        w = self.natural_frequency_rad_s
        return 3.0 * w * w if self.integral else w * w

    @property
    def kd_per_s(self) -> float:
        w = self.natural_frequency_rad_s
        return 3.0 * w if self.integral else 2.0 * self.damping_ratio * w

    @property
    def ki_per_s3(self) -> float:
        return self.natural_frequency_rad_s ** 3 if self.integral else 0.0

    def summary(self) -> dict:
        """The controller's kind and gains, JSON-able."""
        return {"kind": ("computed torque + PID" if self.integral else "computed torque + PD")
                + ", controller model without payload, error against the setpoint as old as "
                  "the measurement",
                "natural_frequency_rad_s": self.natural_frequency_rad_s,
                "kp_per_s2": self.kp_per_s2, "kd_per_s": self.kd_per_s,
                "ki_per_s3": self.ki_per_s3,
                "integral_clamp_rad_s2": self.integral_clamp_rad_s2,
                "torque_saturation_Nm": EFFORT_LIMITS_NM.tolist()}


def _default_spec() -> ConstraintSpec:
    return load_spec("table2")


def _default_ekf() -> EkfConfig:
    # process noise sized for a limit that can move by ~0.05 rad/s^2 a cycle, measurement
    # noise equal to the observation noise below
    return EkfConfig(initial_std=0.05, process_std=0.05, measurement_std=0.3, sigma_margin=3.0)


@dataclass(frozen=True)
class SimulationConfig:
    """One closed-loop run; every figure has its unit in its name (the plant, sensing and
    observation model are in :mod:`verification.simulation.plant` and
    :mod:`verification.simulation.loop`).

    ``latency_samples`` replans are timed from commanded states of the run (without
    changing it) for the replan latency figures; 0 skips that. The step latency is taken
    over at least ``step_latency_cycles`` cycles: the run's, then replays of the online
    planner on the run's own inputs (measured states, targets, estimates) until enough.
    """

    scenario: Scenario = Scenario.TABLE1
    planner: PlannerKind = PlannerKind.IMPROVED
    spec: ConstraintSpec = field(default_factory=_default_spec)
    period_s: float = 0.002
    replan_mode: ReplanMode = ReplanMode.PLANNER
    plant_payload_kg: float = 1.0
    gains: ControllerGains = field(default_factory=ControllerGains)
    position_noise_std_rad: float = 2e-5
    velocity_noise_std_rad_s: float = 2e-3
    delay_cycles: int = 1
    seed: int = 0
    settle_s: float = 0.2
    max_time_s: float = 6.0
    target_change_time_s: float = 0.4
    target_change_waypoints_rad: tuple[tuple[float, ...], ...] = TARGET_CHANGE_WAYPOINTS_RAD
    limit_drop_time_s: float = 0.3
    limit_drop_fraction: float = 0.3
    pickup_payload_kg: float = 1.0
    ekf: EkfConfig = field(default_factory=_default_ekf)
    observation_noise_std_rad_s2: float = 0.3
    latency_samples: int = 1000
    step_latency_cycles: int = 1000
    record_series: bool = True
    worker: WorkerMode = WorkerMode.SIMULATED
    planner_budget_s: float | None = 0.02
    gil_switch_interval_s: float | None = 2e-4

    def __post_init__(self) -> None:
        check_fields(self, Rule.POSITIVE, "period_s", "max_time_s")
        check_fields(self, Rule.NON_NEGATIVE, "plant_payload_kg", "position_noise_std_rad",
                     "velocity_noise_std_rad_s", "settle_s", "target_change_time_s",
                     "limit_drop_time_s", "pickup_payload_kg", "observation_noise_std_rad_s2")
        check_range(self, "limit_drop_fraction", 0.0, 1.0, high_open=True)
        # the measurement reaching the controller is at least one cycle old
        check_fields(self, Rule.INTEGER_AT_LEAST, "delay_cycles", minimum=1)
        check_fields(self, Rule.INTEGER_AT_LEAST, "step_latency_cycles", "latency_samples",
                     minimum=0)
        require(self.spec.num_joints == NUM_JOINTS, self, "spec",
                f"a spec of the UR5e's {NUM_JOINTS} joints")

    def summary(self) -> dict:
        """The settings that shape the run, JSON-able."""
        ekf = self.ekf
        return {
            "scenario": self.scenario.value, "planner": self.planner.value,
            "spec": self.spec.name, "period_s": self.period_s,
            "replan_mode": self.replan_mode.value, "worker": self.worker.value,
            "planner_budget_s": self.planner_budget_s,
            "gil_switch_interval_s": self.gil_switch_interval_s,
            "plant_payload_kg": self.plant_payload_kg,
            "controller": self.gains.summary(),
            "position_noise_std_rad": self.position_noise_std_rad,
            "velocity_noise_std_rad_s": self.velocity_noise_std_rad_s,
            "delay_cycles": self.delay_cycles, "seed": self.seed,
            "target_change_time_s": self.target_change_time_s,
            "target_change_waypoints_rad": [list(w) for w in self.target_change_waypoints_rad],
            "limit_drop_time_s": self.limit_drop_time_s,
            "limit_drop_fraction": self.limit_drop_fraction,
            "pickup_payload_kg": self.pickup_payload_kg,
            "ekf": {"initial_std": ekf.initial_std, "process_std": ekf.process_std,
                    "measurement_std": ekf.measurement_std, "sigma_margin": ekf.sigma_margin},
            "observation_noise_std_rad_s2": self.observation_noise_std_rad_s2,
            "observation_model": "z_i = min(a_i0_true - k_i*||qd||, a_i_torque(q, qd; true "
                                 "plant, effort limits)) + N(0, sigma_z^2)",
        }


__all__ = ["TARGET_CHANGE_WAYPOINTS_RAD", "ControllerGains", "Scenario", "SimulationConfig"]
