"""Verification: checks of trajectories against a spec, reports, visualisation, the CLI.

May use ``ctc`` and ``ur5e``; nothing imports it.
"""

from verification.bench import BenchConfig, BenchResult, fit_power_law, run_bench
from verification.checks import CheckMethod, CheckResult
from verification.compare import Comparison, ComparisonRow, compare, format_comparison
from verification.impact import JointImpact
from verification.latency import LatencyStats, peer_latencies
from verification.lower_bound import LowerBound, kinematic_lower_bound, problem_lower_bound
from verification.meshcat_viz import (
    AnimationSettings,
    make_local_meshcat,
    record_trajectory,
    write_animation_html,
)
from verification.readers import RtdeSignal, TrajectoryFormat, load_trajectory
from verification.simulation import (
    ControllerGains,
    Scenario,
    SimulationConfig,
    SimulationResult,
    simulate,
)
from verification.suite import VerificationError, VerificationReport, verify

__all__: list[str] = [
    "AnimationSettings",
    "BenchConfig",
    "BenchResult",
    "CheckMethod",
    "CheckResult",
    "Comparison",
    "ComparisonRow",
    "ControllerGains",
    "JointImpact",
    "LatencyStats",
    "LowerBound",
    "RtdeSignal",
    "Scenario",
    "SimulationConfig",
    "SimulationResult",
    "TrajectoryFormat",
    "VerificationError",
    "VerificationReport",
    "compare",
    "fit_power_law",
    "format_comparison",
    "kinematic_lower_bound",
    "load_trajectory",
    "make_local_meshcat",
    "peer_latencies",
    "problem_lower_bound",
    "record_trajectory",
    "run_bench",
    "simulate",
    "verify",
    "write_animation_html",
]
