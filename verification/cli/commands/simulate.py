"""``ctc simulate``: the online planner in closed loop with a 500 Hz Drake simulation."""

from __future__ import annotations

import argparse
import sys

from verification.cli.commands._common import (
    non_negative_float,
    non_negative_int,
    payload_kg,
    positive_int,
    seed_int,
)

HELP = "run the online planner in closed loop with a Drake simulation of the UR5e"
ORDER = 40
PLANNERS = ("traditional", "improved", "drake", "toppra")
SCENARIOS = ("table1", "target-change", "limit-drop")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", required=True, choices=SCENARIOS,
                        help="table1: each planner's offline plan executed; target-change: "
                             "the goal moves at 0.4 s; limit-drop: the rated acceleration "
                             "drops 30%% at 0.3 s (a payload is picked up), tracked by the EKF")
    parser.add_argument("--planner", choices=PLANNERS, default="improved",
                        help="the planner of the offline plan and of the replans "
                             "(default: improved)")
    parser.add_argument("--replan", choices=("planner", "reference"), default="planner",
                        help="how a new target is replanned: the planner itself, or the "
                             "critical quintic reference timed online by the filter "
                             "(default: planner)")
    parser.add_argument("--worker", choices=("simulated", "thread"), default="simulated",
                        help="where replans are computed: between cycles, switched in at "
                             "their instant in simulated time (reproducible), or on a "
                             "worker thread beside a loop paced at 500 Hz (default: "
                             "simulated)")
    parser.add_argument("--planner-budget", type=non_negative_float, default=0.02,
                        metavar="S", help="wall-time budget of the planner's swarm in a "
                                          "replan, seconds; 0: none (default: 0.02)")
    parser.add_argument("--gil-switch", type=non_negative_float, default=2e-4, metavar="S",
                        help="with --worker thread: the interpreter's thread switch "
                             "interval during the run, seconds; 0: Python's own (5 ms) "
                             "(default: 0.0002)")
    parser.add_argument("--spec", default="table2",
                        help="built-in spec or .toml file (default: table2)")
    parser.add_argument("--seed", type=seed_int, default=0,
                        help="seed of the encoder and EKF observation noise (default: 0)")
    parser.add_argument("--payload", type=payload_kg, metavar="KG", default=1.0,
                        help="payload the simulated arm carries, unknown to the planner and "
                             "the controller (default: 1.0)")
    parser.add_argument("--latency-samples", type=non_negative_int, default=1000, metavar="N",
                        help="replans timed from commanded states of the run (default: "
                             "1000; 0 skips)")
    parser.add_argument("--step-cycles", type=non_negative_int, default=1000, metavar="N",
                        help="cycles the step latency is taken over, replaying the run's "
                             "inputs when the motion is shorter (default: 1000)")
    parser.add_argument("--peer-repeat", type=positive_int, default=200, metavar="N",
                        help="toppra plans timed for the peer latencies (ruckig: 10x N; "
                             "default: 200)")
    parser.add_argument("--no-peers", action="store_true",
                        help="do not time ruckig and toppra")
    parser.add_argument("--json", metavar="OUT",
                        help="write the figures and the per-cycle series (key 'series') as "
                             "JSON")
    parser.add_argument("--series", metavar="OUT.csv",
                        help="also write the per-cycle series as CSV")


def run(args: argparse.Namespace) -> int:
    import json

    from ctc.core.spec import load_spec
    from ctc.online.config import ReplanMode, WorkerMode
    from ctc.planners.base import PlannerKind
    from verification.cli.commands._common import require_safe_outputs
    from verification.simulation.config import Scenario, SimulationConfig
    from verification.simulation.latency import peer_latencies
    from verification.simulation.loop import simulate

    require_safe_outputs({"--json": args.json, "--series": args.series}, {"--spec": args.spec})
    config = SimulationConfig(
        scenario=Scenario(args.scenario), planner=PlannerKind(args.planner),
        spec=load_spec(args.spec), replan_mode=ReplanMode(args.replan), seed=args.seed,
        plant_payload_kg=args.payload, latency_samples=args.latency_samples,
        step_latency_cycles=args.step_cycles, worker=WorkerMode(args.worker),
        planner_budget_s=args.planner_budget or None,
        gil_switch_interval_s=args.gil_switch or None)
    result = simulate(config)
    summary = result.to_dict(series=args.json is not None)
    peers = None
    if not args.no_peers:
        peers = peer_latencies(10 * args.peer_repeat, args.peer_repeat)
        summary["peer_latency_s"] = peers.to_dict()
    if args.json:
        from ctc.core.files import write_text_atomic

        write_text_atomic(args.json, json.dumps(summary) + "\n")
    if args.series and result.series is not None:
        from ctc.core.files import write_text_atomic

        write_text_atomic(args.series, result.series.to_csv_text())
    _print_summary(result, peers)
    return 0 if result.commanded_violations == 0 else 1


def _print_summary(result, peers) -> None:
    cfg = result.config
    out = sys.stdout
    end = f"{result.motion_end_s:.3f} s" if result.motion_end_s is not None \
        else "not finished"
    out.write(f"{cfg.scenario.value}: planner {cfg.planner.value} (replan: "
              f"{cfg.replan_mode.value}), motion {end}, {result.cycles} cycles of "
              f"{cfg.period_s * 1e3:g} ms\n")
    lo, hi = result.ee_error_min_xyz_mm, result.ee_error_max_xyz_mm
    out.write(f"  end-effector error: peak {result.ee_error_max_mm:.3f} mm; X [{lo[0]:.3f}, "
              f"{hi[0]:.3f}] Y [{lo[1]:.3f}, {hi[1]:.3f}] Z [{lo[2]:.3f}, {hi[2]:.3f}] mm\n")
    out.write(f"  commanded violations: {result.commanded_violations} failed checks "
              f"({result.violation_cycles_true_limits} cycles past the limits in force, "
              f"{result.violation_cycles_limits_in_use} past the limits in use)\n")
    methods = sorted({r["method"] for r in result.replans})
    out.write(f"  replans: {result.successful_replans}"
              f"{' (' + ', '.join(methods) + ')' if methods else ''}\n")
    for r in result.replans:
        if r["trigger"] == "initial":
            continue
        timing = "" if r["on_time_in_real_time"] is None else (
            f", ready {1e3 * r['ready_s']:.1f} ms after the event: "
            + ("on time" if r["on_time_in_real_time"] else "late") + " in real time")
        out.write(f"  replan at {r['time_s']:.3f} s for the event at {r['event_time_s']:.3f} s:"
                  f" {r['plan_in_use']} ({'ok' if r['succeeded'] else r['error']}){timing}\n")
    out.write(f"  replan latency: {result.replan_latency} "
              f"({_first_answer(result)})\n")
    if result.optimised_replan_latency is not None:
        out.write(f"  planner replan: {result.optimised_replan_latency} (warm-started from "
                  f"the critical reference, beside the loop)\n")
    if result.exact_set_latency is not None:
        out.write(f"  exact set:      {result.exact_set_latency} (the retime's exact "
                  f"controllable set, computed beside the loop)\n")
    out.write(f"  step latency:   {result.step_latency}\n")
    if result.cpu is not None:
        out.write(f"  CPU time:       replan {result.cpu.replan}; step {result.cpu.step} "
                  f"(the timed thread's own, without waiting for a core)\n")
    out.write(f"  warm-up:        {1e3 * sum(result.warm_up_s.values()):.1f} ms before the "
              f"loop (compiling or loading the numba kernels; in no latency above)\n")
    for gap in result.plan_gaps:
        out.write(f"  plan in use at {gap['time_s']:.3f} s ({gap['plan_in_use']}): "
                  f"{_gap(gap)}\n")
    for response in result.response_gaps:
        out.write(f"  answer to the event at {response['event_time_s']:.3f} s: "
                  f"{_response(response)}\n")
    if peers is not None:
        out.write(f"  ruckig replan:  {peers.ruckig}\n")
        out.write(f"  toppra plan:    {peers.toppra}\n")
    ekf = result.ekf
    if "tracking_delay_s" in ekf:
        out.write(f"  EKF: within 3 std of the dropped limit after "
                  f"{_seconds(ekf['tracking_delay_s'])}; final mean "
                  f"{max(ekf['final_mean_rad_s2']):.3f} rad/s^2 (true "
                  f"{max(ekf['final_true_rad_s2']):.3f})\n")


def _first_answer(result) -> str:
    if result.config.scenario.value == "limit-drop":
        return ("retime of the running reference: the set held scaled into the new limits, "
                "the exact set computed beside the loop")
    return "the first answer: the critical reference, a complete plan to the new target"


def _gap(gap: dict) -> str:
    """The plan's duration against the offline improved plan from the same state."""
    if gap["offline_improved_s"] is None:
        return f"no offline improved plan from that state ({gap['error']})"
    parts = []
    if gap["gap_rel"] is not None:
        parts.append(f"reference {gap['duration_s']:.4f} s, {100 * gap['gap_rel']:+.2f}%")
    if gap["played_gap_rel"] is not None:
        parts.append(f"played {gap['played_s']:.4f} s, {100 * gap['played_gap_rel']:+.2f}%")
    if not parts:
        parts.append(f"n/a ({_no_figure_reason(gap)})")
    return "; ".join(parts) + f" against the offline improved {gap['offline_improved_s']:.4f} s"


def _no_figure_reason(gap: dict) -> str:
    """Why a plan in use has neither a reference nor a played duration to compare."""
    if gap["duration_s"] is None:
        what = "a retime keeps the running reference, so it has no duration of its own" \
            if gap["plan_in_use"] == "retimed" else "the plan records no duration"
    else:
        what = "no reference duration"
    played = "it is not the run's last plan, so no played time" \
        if gap["played_s"] is None else "its played time does not compare"
    return f"{what}; {played}"


def _response(response: dict) -> str:
    if response["gap_rel"] is None:
        return f"no comparison ({response['error'] or 'the motion did not finish'})"
    return (f"{response['taken_s']:.4f} s from the event to the goal, "
            f"{100 * response['gap_rel']:+.2f}% against the offline improved plan from the "
            f"event's state ({response['offline_improved_s']:.4f} s)")


def _seconds(value: float | None) -> str:
    return "never" if value is None else f"{value:.3f} s"


__all__ = ["HELP", "ORDER", "add_arguments", "run"]
