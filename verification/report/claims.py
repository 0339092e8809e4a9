"""The seed's numeric claims (its Sec. 3), each beside what this run measured, with a verdict.

The paper's own numbers are constants here (they are what is being checked); every measured
figure comes from the runs passed in. A verdict is one of :class:`Verdict`: the claim holds
for our implementation, does not hold, or cannot be compared (with the reason).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from types import MappingProxyType

import numpy as np

from ctc.core.spec import BuiltinSpec
from ctc.planners.base import PlannerKind
from verification.analysis.compare import ComparisonRow
from verification.analysis.lower_bound import LowerBound
from verification.checks.base import jsonable_dict
from verification.report.equal_pace import EQUAL_DURATION, EQUAL_JERK
from verification.report.measures import boundary_acceleration_steps_rad_s2
from verification.report.scenarios import ScenarioRun
from verification.report.tracking import TrackingRun

# The seed's numbers (Sec. 3.1-3.2, Figs. 5, 7, 8), quoted, not measured.
PAPER_PEAK_VELOCITY_RAD_S = 2.95
PAPER_PEAK_VELOCITY_JOINT = 3
PAPER_PEAK_ACCELERATION_RAD_S2 = 5.95
PAPER_PEAK_ACCELERATION_JOINT = 3
PAPER_Z_ERROR_OPTIMIZED_MM = -1.32
PAPER_Z_ERROR_UNOPTIMIZED_MM = -2.5
PAPER_TIME_AXIS_S = 300.0
# The project's reading of "time-optimal": within 1% of the lower bound on Table 1.
TIME_OPTIMAL_RATIO = 1.01
# An acceleration change below this [rad/s^2] is rounding, not a jump.
JUMP_FLOOR_RAD_S2 = 1e-6
# "Touching" a limit: at least 99% of it used.
TOUCH_FRACTION = 0.99


class Verdict(Enum):
    """How a claim of the seed fares against this run."""

    HOLDS = "holds"
    DOES_NOT_HOLD = "does not hold"
    NOT_COMPARABLE = "not comparable"


@dataclass(frozen=True)
class Claim:
    """One claim: the paper's statement and value, ours, the verdict and why.

    ``figures`` the measured numbers behind ``measured`` (for summary.json), by name with
    its unit in the name.
    """

    key: str
    topic: str
    paper: str
    measured: str
    verdict: Verdict
    why: str
    figures: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "figures", MappingProxyType(dict(self.figures)))

    def to_dict(self) -> dict[str, object]:
        return jsonable_dict({"key": self.key, "topic": self.topic, "paper": self.paper,
                              "measured": self.measured, "verdict": self.verdict.value,
                              "why": self.why, "figures": dict(self.figures)})


def _row(run: ScenarioRun | None, kind: PlannerKind) -> ComparisonRow | None:
    if run is None:
        return None
    row = run.primary_row(kind)
    return row if row is not None and row.succeeded else None


def _peak(row: ComparisonRow, check: str) -> tuple[float, int, float, float]:
    """|worst value|, joint (1-based), time [s] and limit of ``check`` over the joints."""
    results = [(r, r.joint) for r in row.planned.report.results_for(check)
               if r.joint is not None]
    worst, joint = max(results, key=lambda pair: abs(pair[0].worst_value))
    return abs(worst.worst_value), joint + 1, worst.time_s or 0.0, worst.limit


def _missing(key: str, topic: str, paper: str, what: str) -> Claim:
    return Claim(key, topic, paper, "-", Verdict.NOT_COMPARABLE, what)


def _why_missing(run: ScenarioRun | None, planners: str) -> str:
    if run is None:
        return "table2 was not part of this run (see --scenario)"
    return f"the {planners} produced no trajectory on table2 in this run"


def _moving_in_step_note(run: ScenarioRun) -> str:
    """Which joints move furthest, when the waypoints are collinear (then a path that moves
    the joints in step peaks on them); empty otherwise."""
    q = run.problem.waypoints.positions_rad
    steps = np.diff(q, axis=0)
    if q.shape[0] < 2 or np.linalg.matrix_rank(steps, tol=1e-3 * np.abs(steps).max()) > 1:
        return ""
    distance = np.abs(q[-1] - q[0])
    furthest = np.flatnonzero(distance >= distance.max() - 1e-9) + 1
    paper_joint = PAPER_PEAK_VELOCITY_JOINT
    return (f"The waypoints are collinear in joint space, so on a path that moves the joints "
            f"in step the peak is on the joints that move furthest: joint(s) "
            f"{', '.join(map(str, furthest))} ({distance.max():.4f} rad); joint "
            f"{paper_joint}, where the paper puts its peak, moves "
            f"{distance[paper_joint - 1]:.4f} rad.")


def peak_velocity_claim(run: ScenarioRun | None) -> Claim:
    """Fig. 8: peak joint speed 2.95 rad/s (joint 3), within Table 2's 3.14 rad/s."""
    topic = "Peak joint velocity (Fig. 8)"
    paper = (f"max angular velocity {PAPER_PEAK_VELOCITY_RAD_S} rad/s (joint "
             f"{PAPER_PEAK_VELOCITY_JOINT}), within the 3.14 rad/s of Table 2")
    row = _row(run, PlannerKind.IMPROVED)
    if run is None or row is None:
        return _missing("peak_velocity", topic, paper, _why_missing(run, "improved CTC"))
    value, joint, time_s, limit = _peak(row, "velocity")
    keeps = all(r.passed for r in row.planned.report.results_for("velocity"))
    used = value / limit
    verdict = Verdict.HOLDS if keeps else Verdict.DOES_NOT_HOLD
    paper_used = 100 * PAPER_PEAK_VELOCITY_RAD_S / limit
    if not keeps:
        why = f"Ours exceeds the limit by {100 * (used - 1):.3g}%. "
    elif used >= TOUCH_FRACTION:
        why = (f"Ours keeps the limit and uses {100 * used:.2f}% of it (a time-optimal plan "
               f"touches its binding limit; the paper's {PAPER_PEAK_VELOCITY_RAD_S} rad/s is "
               f"{paper_used:.1f}% and leaves the rest unused). ")
    else:
        why = (f"Ours keeps the limit and uses {100 * used:.2f}% of it (the paper's "
               f"{paper_used:.1f}%); another limit binds first. ")
    why += _moving_in_step_note(run)
    return Claim("peak_velocity", topic, paper,
                 f"improved CTC on table2: {value:.4f} rad/s on joint {joint} at "
                 f"t = {time_s:.3f} s (limit {limit:g} rad/s)", verdict, why,
                 {"peak_velocity_rad_s": value, "joint": joint, "time_s": time_s,
                  "limit_rad_s": limit, "utilisation": used})


def peak_acceleration_claim(run: ScenarioRun | None) -> Claim:
    """Fig. 8: peak joint acceleration ±5.95 rad/s² (joint 3), within ±6.28 rad/s²."""
    topic = "Peak joint acceleration (Fig. 8)"
    paper = (f"max angular acceleration ±{PAPER_PEAK_ACCELERATION_RAD_S2} rad/s² (joint "
             f"{PAPER_PEAK_ACCELERATION_JOINT}), within ±6.28 rad/s²")
    row = _row(run, PlannerKind.IMPROVED)
    if row is None:
        return _missing("peak_acceleration", topic, paper, _why_missing(run, "improved CTC"))
    value, joint, time_s, limit = _peak(row, "acceleration")
    keeps = all(r.passed for r in row.planned.report.results_for("acceleration"))
    used = value / limit
    touches = used >= TOUCH_FRACTION
    paper_used = 100 * PAPER_PEAK_ACCELERATION_RAD_S2 / limit
    if touches:
        why = (f"Ours keeps the limit and touches it ({100 * used:.4f}% used), as a "
               f"time-optimal planner must; the paper's {PAPER_PEAK_ACCELERATION_RAD_S2} "
               f"rad/s² ({paper_used:.1f}%) means its motion is slower than the limits allow.")
    else:
        why = (f"Ours keeps the limit but uses only {100 * used:.4f}% of it, where a "
               f"time-optimal plan would touch it (the paper's uses {paper_used:.1f}%).")
    if not keeps:
        why = f"Ours exceeds the limit by {100 * (used - 1):.3g}%."
    return Claim("peak_acceleration", topic, paper,
                 f"improved CTC on table2: {value:.4f} rad/s² on joint {joint} at "
                 f"t = {time_s:.3f} s (limit {limit:g} rad/s²)",
                 Verdict.HOLDS if keeps else Verdict.DOES_NOT_HOLD, why,
                 {"peak_acceleration_rad_s2": value, "joint": joint, "time_s": time_s,
                  "limit_rad_s2": limit, "utilisation": used})


def _jumps(row: ComparisonRow) -> tuple[float, float]:
    """Largest interior acceleration jump and start/stop step over the joints [rad/s^2]."""
    planned = row.planned
    interior = float(np.max(planned.report.impact.max_acceleration_jump_rad_s2))
    ends = float(np.max(boundary_acceleration_steps_rad_s2(planned.trajectory)))
    return interior, ends


def _jump_words(interior: float, ends: float) -> str:
    """How a motion's acceleration changes suddenly, in words, from its figures [rad/s^2]."""
    if max(interior, ends) <= JUMP_FLOOR_RAD_S2:
        return (f"has a continuous acceleration from standstill to standstill (largest "
                f"change {max(interior, ends):.2g} rad/s², rounding)")
    parts = []
    if ends > JUMP_FLOOR_RAD_S2:
        parts.append(f"steps its acceleration by up to {ends:.3g} rad/s² when it starts or "
                     "stops")
    if interior > JUMP_FLOOR_RAD_S2:
        parts.append(f"jumps by up to {interior:.3g} rad/s² at interior breaks")
    return " and ".join(parts)


def impact_jumps_claim(run: ScenarioRun | None) -> Claim:
    """Fig. 4: the improved CTC suppresses joint impact at the start and the end."""
    topic = "Joint impact: sudden changes of acceleration (Fig. 4)"
    paper = ("the improved CTC suppresses joint impact in the initial and final motion "
             "stages (traditional: large impact at the start, rising at the end)")
    traditional, improved = _row(run, PlannerKind.TRADITIONAL), _row(run, PlannerKind.IMPROVED)
    if traditional is None or improved is None:
        return _missing("impact_jumps", topic, paper,
                        _why_missing(run, "traditional or the improved CTC"))
    t_inner, t_ends = _jumps(traditional)
    i_inner, i_ends = _jumps(improved)
    reduced = max(i_inner, i_ends) < max(t_inner, t_ends) or \
        max(t_inner, t_ends, i_inner, i_ends) <= JUMP_FLOOR_RAD_S2
    why = ("Measured exactly on the piecewise polynomials (table2): the traditional CTC "
           + _jump_words(t_inner, t_ends) + "; the improved CTC " + _jump_words(i_inner, i_ends)
           + ".")
    return Claim("impact_jumps", topic, paper,
                 f"largest acceleration step at start/stop: traditional {t_ends:.3g}, improved "
                 f"{i_ends:.3g} rad/s²; largest jump at an interior break: traditional "
                 f"{t_inner:.3g}, improved {i_inner:.3g} rad/s²",
                 Verdict.HOLDS if reduced else Verdict.DOES_NOT_HOLD, why,
                 {"traditional_start_stop_step_rad_s2": t_ends,
                  "improved_start_stop_step_rad_s2": i_ends,
                  "traditional_interior_jump_rad_s2": t_inner,
                  "improved_interior_jump_rad_s2": i_inner})


def impact_jerk_claim(run: ScenarioRun | None) -> Claim:
    """Fig. 4 / Fig. 6: smoother joint motion, read as lower jerk."""
    topic = "Joint impact: jerk (Fig. 4, 'smoother joint motion')"
    paper = "the improved CTC gives smoother joint motion with relatively low impact values"
    traditional, improved = _row(run, PlannerKind.TRADITIONAL), _row(run, PlannerKind.IMPROVED)
    if run is None or traditional is None or improved is None:
        return _missing("impact_jerk", topic, paper,
                        _why_missing(run, "traditional or the improved CTC"))
    trad, impr = traditional.planned, improved.planned
    t_peak, i_peak = trad.peak_jerk_rad_s3, impr.peak_jerk_rad_s3
    t_rms = float(np.max(trad.report.impact.rms_jerk_rad_s3))
    i_rms = float(np.max(impr.report.impact.rms_jerk_rad_s3))
    lower = i_peak <= t_peak
    figures = {"traditional_peak_jerk_rad_s3": t_peak, "improved_peak_jerk_rad_s3": i_peak,
               "traditional_rms_jerk_rad_s3": t_rms, "improved_rms_jerk_rad_s3": i_rms,
               "traditional_duration_s": traditional.duration_s,
               "improved_duration_s": improved.duration_s}
    slower = trad.duration_s / impr.duration_s
    if lower:
        why = (f"The improved CTC's peak jerk is {i_peak / t_peak:.3g}x the traditional "
               f"CTC's, which is {slower:.3g}x slower.")
    else:
        unlimited = "Without a jerk limit" if run.problem.spec.jerk_max_rad_s3 is None \
            else "Under the spec's jerk limit"
        why = (f"{unlimited} the improved CTC is near bang-bang: its acceleration reverses "
               f"within its smoothing window, so its peak jerk is {i_peak / t_peak:.3g}x the "
               f"traditional CTC's, which is {slower:.3g}x slower.")
    matched = run.jerk_matched
    if matched is not None and matched.succeeded:
        m_inner, m_ends = _jumps(matched)
        faster = matched.planned.duration_s < trad.duration_s
        smooth = max(m_inner, m_ends) <= JUMP_FLOOR_RAD_S2
        change = abs(1 - matched.planned.duration_s / trad.duration_s)
        why += (f" Given the traditional CTC's own peak jerk ({run.jerk_matched_limit_rad_s3:.4g} "
                f"rad/s³) as a jerk limit, the improved CTC takes {matched.duration_s:.4f} s "
                f"against the traditional's {traditional.duration_s:.4f} s "
                f"({100 * change:.1f}% {'faster' if faster else 'slower'}) with peak jerk "
                f"{matched.peak_jerk_rad_s3:.4g} rad/s³ and "
                + ("no acceleration jumps" if smooth else "acceleration jumps")
                + f" (largest {max(m_inner, m_ends):.2g} rad/s²)"
                + (", passing verification" if matched.passed else
                   f", but it fails verification ({len(matched.violations)} violations)")
                + (": at equal peak jerk it is smoother and faster."
                   if faster and smooth and matched.passed else "."))
        figures.update({"jerk_matched_limit_rad_s3": run.jerk_matched_limit_rad_s3,
                        "jerk_matched_duration_s": matched.duration_s,
                        "jerk_matched_peak_jerk_rad_s3": matched.peak_jerk_rad_s3,
                        "jerk_matched_passed": matched.passed})
    return Claim("impact_jerk", topic, paper,
                 f"peak jerk: traditional {t_peak:.4g}, improved {i_peak:.4g} rad/s³; RMS jerk: "
                 f"traditional {t_rms:.4g}, improved {i_rms:.4g} rad/s³ (table2, no jerk limit)",
                 Verdict.HOLDS if lower else Verdict.DOES_NOT_HOLD, why, figures)


@dataclass(frozen=True)
class BindingProfile:
    """The joint(s) that set the lower bound (0-based), their distance [rad], limits and
    whether their fastest profile cruises at the speed limit."""

    joints: tuple[int, ...]
    distance_rad: float
    velocity_rad_s: float
    acceleration_rad_s2: float
    bang_bang_peak_rad_s: float
    cruises: bool


def _binding_profile(run: ScenarioRun, bound: LowerBound) -> BindingProfile:
    spec = run.problem.spec
    joints = tuple(int(j) for j in np.flatnonzero(
        bound.joint_times_s >= bound.duration_s - 1e-12))
    j = bound.binding_joint
    distance = float(np.sum(bound.run_distances_rad[j]))
    v, a = float(spec.velocity_max_rad_s[j]), float(spec.acceleration_max_rad_s2[j])
    longest = float(np.max(bound.run_distances_rad[j], initial=0.0))
    peak = float(np.sqrt(longest * a))
    return BindingProfile(joints, distance, v, a, peak, peak > v)


def time_optimality_claim(runs: Mapping[BuiltinSpec, ScenarioRun]) -> Claim:
    """The title's 'time-optimal': Table 1 under Table 2 against the rest-to-rest bound."""
    topic = "Time optimality (title, Sec. 3)"
    paper = ("the improved CTC achieves time-optimal planning while keeping the constraints "
             "(no duration is given)")
    run = runs.get(BuiltinSpec.TABLE2)
    improved = _row(run, PlannerKind.IMPROVED)
    if run is None or improved is None or run.bound is None:
        return _missing("time_optimal", topic, paper, _why_missing(run, "improved CTC"))
    bound = run.bound
    ratio = improved.planned.duration_s / bound.duration_s
    traditional = _row(run, PlannerKind.TRADITIONAL)
    profile = _binding_profile(run, bound)
    joints = " and ".join(str(j + 1) for j in profile.joints)
    shape = (f"a trapezoid that just reaches {profile.velocity_rad_s:g} rad/s (√(D·a) = "
             f"{profile.bang_bang_peak_rad_s:.5f} rad/s exceeds it)" if profile.cruises
             else f"a bang-bang peaking at {profile.bang_bang_peak_rad_s:.4f} rad/s")
    why = (f"Lower bound: joint(s) {joints} move {profile.distance_rad:.4f} rad from rest to "
           f"rest; at {profile.acceleration_rad_s2:g} rad/s² the fastest profile is {shape}: "
           f"{bound.duration_s:.6f} s ({bound.duration_s:.3f} s to three decimals). The project's "
           f"criterion is within {100 * (TIME_OPTIMAL_RATIO - 1):.0f}% of it, with zero "
           "violations.")
    if traditional is not None:
        slower = traditional.planned.duration_s / bound.duration_s
        why += (f" The traditional CTC (the paper's baseline) takes "
                f"{traditional.duration_s:.4f} s (×{slower:.4f}).")
    others = []
    for scenario in (BuiltinSpec.TABLE2_DERATED, BuiltinSpec.PAYLOAD5):
        other = runs.get(scenario)
        row = _row(other, PlannerKind.IMPROVED)
        if other is not None and row is not None and row.ratio_to_best is not None:
            others.append(f"{scenario.value}: ×{row.ratio_to_best:.4f} of the best verified "
                          f"row ({other.comparison.best_label})")
    if others:
        why += " Elsewhere, against the shortest trajectory that passes verification: " \
               + "; ".join(others) + "."
    holds = ratio <= TIME_OPTIMAL_RATIO and improved.passed
    return Claim("time_optimal", topic, paper,
                 f"improved CTC on table2: {improved.duration_s:.6f} s = ×{ratio:.5f} of the "
                 f"{bound.duration_s:.6f} s lower bound"
                 + ("" if improved.passed else f", {len(improved.violations)} violations"),
                 Verdict.HOLDS if holds else Verdict.DOES_NOT_HOLD, why,
                 {"improved_duration_s": improved.duration_s,
                  "lower_bound_s": bound.duration_s, "ratio": ratio,
                  "traditional_duration_s": None if traditional is None
                  else traditional.duration_s})


def time_axis_claim(run: ScenarioRun | None) -> Claim:
    """Figs. 7-8 span 0-300 s; the Table 1 motion at Table 2's limits lasts about a second."""
    topic = "Time axis of Figs. 7-8"
    paper = (f"joint angles, velocities and accelerations over 0-{PAPER_TIME_AXIS_S:g} s "
             "(30 s ticks), peaks at 60, 90 and 210 s")
    if run is None or run.bound is None:
        return _missing("time_axis", topic, paper, _why_missing(run, "planners"))
    durations = {r.planner: r.planned.duration_s for r in run.primary_rows() if r.succeeded}
    listed = ", ".join(f"{k} {v:.3f} s" for k, v in durations.items())
    bound = run.bound
    profile = _binding_profile(run, bound)
    average = profile.distance_rad / PAPER_TIME_AXIS_S
    span = (f"{min(durations.values()):.3f}-{max(durations.values()):.3f} s across the "
            "planners" if durations else "no planned duration")
    why = (f"At Table 2's limits the Table 1 motion takes {span} (no planner can do it "
           f"under {bound.duration_s:.4f} s). Spread over {PAPER_TIME_AXIS_S:g} s, "
           f"joint {profile.joints[0] + 1}'s {profile.distance_rad:.4f} rad would average "
           f"{average:.5f} rad/s, {PAPER_PEAK_VELOCITY_RAD_S / average:.0f}x below the "
           f"{PAPER_PEAK_VELOCITY_RAD_S} rad/s peak the paper reports, so the paper's axis "
           "cannot be seconds of this motion at these limits. Our figures are in seconds of "
           "the planned motion.")
    return Claim("time_axis", topic, paper, f"durations on table2: {listed}",
                 Verdict.NOT_COMPARABLE, why,
                 {"durations_s": durations, "lower_bound_s": bound.duration_s,
                  "average_speed_over_paper_axis_rad_s": average})


# The Fig. 5 claims again at equal pace: (key suffix, improved run's label, topic note).
Variant = tuple[str, str, str]
EQUAL_PACE: tuple[Variant, ...] = (
    ("equal_duration", EQUAL_DURATION, "at equal duration"),
    ("equal_jerk", EQUAL_JERK, "at equal peak jerk"))


def _tracking_pair(tracking: Sequence[TrackingRun] | None, variant: Variant | None = None,
                   ) -> tuple[TrackingRun | None, TrackingRun | None]:
    by_planner = {t.planner: t for t in tracking or ()}
    return by_planner.get("improved" if variant is None else variant[1]), \
        by_planner.get("traditional")


def _variant_key(key: str, topic: str, variant: Variant | None) -> tuple[str, str]:
    return (key, topic) if variant is None else (f"{key}_{variant[0]}",
                                                 f"{topic}, {variant[2]}")


def _same_controller(improved: TrackingRun, traditional: TrackingRun) -> str:
    return ("Same simulated controller for both (described in the tracking section). "
            "Absolute values depend on the controller, its gains and the disturbances, which "
            f"the paper does not give; what is compared is the ordering. The {improved.planner} "
            f"moves {traditional.duration_s / improved.duration_s:.2f}x faster "
            f"({improved.duration_s:.3f} s against {traditional.duration_s:.3f} s).")


def tracking_z_claim(tracking: Sequence[TrackingRun] | None, reason_missing: str,
                     variant: Variant | None = None) -> Claim:
    """Fig. 5: lowest Z error about -1.32 mm optimised against about -2.5 mm unoptimised
    (with ``variant``: the improved CTC's equal-pace run instead of its own)."""
    key, topic = _variant_key("ee_error_z", "End-effector Z error (Fig. 5)", variant)
    paper = (f"lowest Z error about {PAPER_Z_ERROR_OPTIMIZED_MM} mm (optimised: improved CTC) "
             f"against about {PAPER_Z_ERROR_UNOPTIMIZED_MM} mm (unoptimised: traditional)")
    improved, traditional = _tracking_pair(tracking, variant)
    if improved is None or traditional is None:
        return _missing(key, topic, paper, reason_missing)
    i_min, t_min = float(improved.min_error_mm[2]), float(traditional.min_error_mm[2])
    i_z, t_z = float(improved.peak_abs_error_mm[2]), float(traditional.peak_abs_error_mm[2])
    holds = abs(i_min) < abs(t_min)
    paper_ratio = PAPER_Z_ERROR_OPTIMIZED_MM / PAPER_Z_ERROR_UNOPTIMIZED_MM
    ratio = f"{abs(i_min / t_min):.2f}x" if t_min != 0.0 else "(traditional's is 0)"
    why = (f"Ours: the improved CTC's lowest Z error is {ratio} the traditional's (paper: "
           f"{paper_ratio:.2f}x); peak |Z error| improved {i_z:.3f}, traditional {t_z:.3f} mm. "
           + _same_controller(improved, traditional))
    return Claim(key, topic, paper,
                 f"table1 in closed loop: lowest Z error {improved.planner} {i_min:.3f} mm, "
                 f"traditional {t_min:.3f} mm",
                 Verdict.HOLDS if holds else Verdict.DOES_NOT_HOLD, why,
                 {"improved_min_z_mm": i_min, "traditional_min_z_mm": t_min,
                  "improved_peak_abs_z_mm": i_z, "traditional_peak_abs_z_mm": t_z})


def tracking_axes_claim(tracking: Sequence[TrackingRun] | None, reason_missing: str,
                        variant: Variant | None = None) -> Claim:
    """Fig. 5: the optimised arm's error fluctuates less on every axis (``variant``: at
    equal pace)."""
    key, topic = _variant_key("ee_error_axes", "End-effector error on every axis (Fig. 5)",
                              variant)
    paper = ("the optimised arm shows significantly reduced error fluctuations across all "
             "axes (X, Y and Z)")
    improved, traditional = _tracking_pair(tracking, variant)
    if improved is None or traditional is None:
        return _missing(key, topic, paper, reason_missing)
    i_range = improved.max_error_mm - improved.min_error_mm
    t_range = traditional.max_error_mm - traditional.min_error_mm
    smaller = i_range <= t_range
    why = (f"Fluctuation read as the range (max − min) of each axis' error. Peak 3D error: "
           f"improved {improved.peak_error_norm_mm:.3f}, traditional "
           f"{traditional.peak_error_norm_mm:.3f} mm. " + _same_controller(improved, traditional))
    return Claim(key, topic, paper,
                 f"range of the X/Y/Z error: {improved.planner} {_mm3(i_range)}, traditional "
                 f"{_mm3(t_range)} mm (smaller on {int(np.sum(smaller))} of 3 axes)",
                 Verdict.HOLDS if bool(np.all(smaller)) else Verdict.DOES_NOT_HOLD, why,
                 {"improved_range_mm": i_range, "traditional_range_mm": t_range,
                  "improved_peak_error_norm_mm": improved.peak_error_norm_mm,
                  "traditional_peak_error_norm_mm": traditional.peak_error_norm_mm})


def _mm3(values: np.ndarray) -> str:
    return "/".join(f"{v:.3f}" for v in values)


def check_claims(runs: Mapping[BuiltinSpec, ScenarioRun],
                 tracking: Sequence[TrackingRun] | None = None,
                 tracking_missing_reason: str = "the tracking simulation was not run") -> tuple[
                     Claim, ...]:
    """Every claim, in the paper's order of figures, from this run's results."""
    table2 = runs.get(BuiltinSpec.TABLE2)
    return (
        peak_velocity_claim(table2),
        peak_acceleration_claim(table2),
        tracking_z_claim(tracking, tracking_missing_reason),
        tracking_axes_claim(tracking, tracking_missing_reason),
        *(claim(tracking, tracking_missing_reason, variant) for variant in EQUAL_PACE
          for claim in (tracking_z_claim, tracking_axes_claim)),
        impact_jumps_claim(table2),
        impact_jerk_claim(table2),
        time_optimality_claim(runs),
        time_axis_claim(table2),
    )
