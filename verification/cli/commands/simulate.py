"""``ctc simulate``: the online planner in closed loop with a 500 Hz Drake simulation."""

from __future__ import annotations

import argparse
import sys

from verification.cli.commands._common import non_negative_int, payload_kg, positive_int, seed_int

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
    from ctc.online.config import ReplanMode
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
        step_latency_cycles=args.step_cycles)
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
    out.write(f"  replan latency: {result.replan_latency}\n")
    out.write(f"  step latency:   {result.step_latency}\n")
    if peers is not None:
        out.write(f"  ruckig replan:  {peers.ruckig}\n")
        out.write(f"  toppra plan:    {peers.toppra}\n")
    ekf = result.ekf
    if "tracking_delay_s" in ekf:
        out.write(f"  EKF: within 3 std of the dropped limit after "
                  f"{_seconds(ekf['tracking_delay_s'])}; final mean "
                  f"{max(ekf['final_mean_rad_s2']):.3f} rad/s^2 (true "
                  f"{max(ekf['final_true_rad_s2']):.3f})\n")


def _seconds(value: float | None) -> str:
    return "never" if value is None else f"{value:.3f} s"


__all__ = ["HELP", "ORDER", "add_arguments", "run"]
