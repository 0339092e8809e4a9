"""``ctc simulate``: the printed figures, the JSON and CSV outputs, bad output paths."""

from __future__ import annotations

import json

from verification.cli.app import main


def test_cli_writes_the_summary(tmp_path, capsys):
    """``ctc simulate`` runs a scenario, prints the figures and writes JSON and CSV."""
    out, csv = tmp_path / "sim.json", tmp_path / "sim.csv"
    code = main(["simulate", "--scenario", "table1", "--planner", "traditional",
                 "--latency-samples", "2", "--step-cycles", "0", "--peer-repeat", "2",
                 "--json", str(out), "--series", str(csv)])
    assert code == 0
    text = capsys.readouterr().out
    assert "end-effector error" in text and "ruckig replan" in text
    data = json.loads(out.read_text())
    assert data["scenario"] == "table1" and "series" in data and "peer_latency_s" in data
    assert "warm-up:" in text and data["warm_up_s"]["total"] >= 0.0
    assert data["cpu_latency_s"]["step"]["count"] == data["step_latency_s"]["count"]
    assert csv.read_text().startswith("t_s,ee_err_x_mm")


def test_cli_rejects_a_missing_output_directory(tmp_path):
    """A --json path in a missing directory is bad input (exit 2) before any work."""
    code = main(["simulate", "--scenario", "table1", "--json",
                 str(tmp_path / "missing" / "out.json")])
    assert code == 2


def test_a_retimed_plan_without_a_played_time_prints_n_a_with_why():
    """The plan-in-use line of a retime that is not the last plan says n/a and why."""
    from verification.cli.commands.simulate import _gap

    gap = {"time_s": 0.3, "plan_in_use": "retimed", "duration_s": None, "played_s": None,
           "offline_improved_s": 1.2, "gap_rel": None, "played_gap_rel": None,
           "error": None}
    text = _gap(gap)
    assert text.startswith("n/a (a retime keeps the running reference")
    assert "not the run's last plan" in text and text.endswith("1.2000 s")
