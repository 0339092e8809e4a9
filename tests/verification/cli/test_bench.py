"""``ctc bench``: a --quick smoke run writes strict JSON and a plot; bad output paths exit 2."""

from __future__ import annotations

import json

import pytest

from verification.bench.config import BenchConfig
from verification.cli.app import main


def _reject_constant(name: str) -> None:
    raise ValueError(f"non-JSON constant {name}")


def _run_quick(tmp_path, capsys) -> tuple[dict, str, bytes]:
    out, png = tmp_path / "bench.json", tmp_path / "bench.png"
    code = main(["bench", "--quick", "--quiet", "--json", str(out), "--plot", str(png)])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "targets (measured in this run)" in printed
    return json.loads(out.read_text(), parse_constant=_reject_constant), printed, \
        png.read_bytes()


def _check_bench_json(data: dict, label: str) -> None:
    assert data["schema"] == "ctc-bench/1"
    assert data["config"]["label"] == label
    assert {"cpu_model", "cpu_count", "versions", "python"} <= set(data["environment"])
    assert {"start", "end"} <= set(data["load_average"])
    for p in data["problems"]:
        planners = [r["planner"] for r in p["runs"]]
        assert planners[:4] == ["traditional", "improved", "drake", "toppra"], p["name"]
        assert p["lower_bound"]["duration_s"] > 0.0
        for r in p["runs"]:
            if r["status"] == "success":
                # the user-spline chooser is verified but deliberately untimed
                untimed = r["planner"] == "toppra-user-1000"
                assert untimed or r["timing"]["repeats"] >= 1, r["planner"]
                assert r["verification"] is not None, r["planner"]
    t1 = next(p for p in data["problems"] if p["name"] == "table1/table2")
    assert t1["lower_bound"]["duration_s"] == pytest.approx(1.000255, abs=1e-6)
    variables = {(s["planner"], s["variable"]) for s in data["scaling"]}
    assert {("improved", "waypoints"), ("improved", "grid_intervals")} <= variables
    assert data["verification_speed"] and data["targets"] and data["comparisons"]


@pytest.mark.slow
def test_quick_bench_with_tiny_counts_writes_valid_json_and_a_plot(tmp_path, capsys,
                                                                   monkeypatch):
    """``ctc bench --quick`` (its preset shrunk to tiny counts to keep CI short) exits 0,
    prints the targets, writes strict JSON (no NaN) with every planner on every problem,
    the scaling fits and the environment, and a PNG."""
    tiny = BenchConfig(label="quick", table1_repeats=1, random_tasks=0, random_repeats=1,
                       single_moves=1, single_repeats=1, ruckig_repeats=5,
                       waypoint_counts=(2, 3), grid_intervals=(20, 40), scaling_repeats=1,
                       verify_samples=2000, verify_segments=200, verify_repeats=1,
                           campaign_tasks=0)
    monkeypatch.setattr(BenchConfig, "quick", classmethod(lambda cls: tiny))
    data, _, png = _run_quick(tmp_path, capsys)
    _check_bench_json(data, "quick")
    assert {p["group"] for p in data["problems"]} == {"table1", "single_move"}
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_quick_bench_preset_writes_valid_json(tmp_path, capsys):
    """The real ``--quick`` preset (about half a minute idle) covers every problem group."""
    data, _, png = _run_quick(tmp_path, capsys)
    _check_bench_json(data, "quick")
    assert {p["group"] for p in data["problems"]} == {"table1", "random", "single_move"}
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_bench_refuses_a_missing_output_directory(tmp_path, capsys):
    """An output in a directory that does not exist exits 2 before any work."""
    code = main(["bench", "--quick", "--json", str(tmp_path / "missing" / "b.json")])
    assert code == 2
    assert "output directory does not exist" in capsys.readouterr().err
