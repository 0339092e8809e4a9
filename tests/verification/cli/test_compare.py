"""``ctc compare``: --json rows, exit codes 0/1/2, every planner by default."""

from __future__ import annotations

import dataclasses
import json

import pytest

from ctc.core.path import spline_path
from ctc.core.spec import builtin_spec
from ctc.core.waypoints import TABLE1
from ctc.planners.base import PlannerKind
from ctc.topp.timelaw import path_grid
from verification.analysis.compare import ALL_PLANNERS
from verification.cli.app import build_parser, main


def test_json_rows_carry_the_required_fields(tmp_path):
    """ctc compare --json: rows with planner, duration_s, solve_time_s, violations; exit 0."""
    out = tmp_path / "compare.json"
    code = main(["compare", "--planners", "drake,toppra", "--spec", "payload5",
                 "--json", str(out)])
    assert code == 0
    data = json.loads(out.read_text())
    assert [r["planner"] for r in data["rows"]] == ["drake", "toppra"]
    for row in data["rows"]:
        assert row["duration_s"] > 0 and row["solve_time_s"] > 0
        # the peers impose torque at grid points only: an overshoot between them is a
        # violation the row must count and name, not hide (on the chosen spline, measured
        # up to 3.3e-4 past the limit)
        assert isinstance(row["violations"], int) and row["violations"] >= 0
        assert (row["violations"] > 0) == (row["worst_violation"] is not None)
        assert row["utilisation"]["torque"] == pytest.approx(1.0, abs=1e-3)
        assert row["details"]["spline_choice"]["in_range"] is True


def test_cli_exit_codes(tmp_path, capsys):
    """A failed planner exits 1; a missing output directory or unknown spec exits 2."""
    spec_file = tmp_path / "weak.toml"
    spec = dataclasses.replace(builtin_spec("table2"), torque_max_Nm=[150, 20, 150, 28, 28, 28])
    spec_file.write_text(spec.to_toml())
    assert main(["compare", "--planners", "toppra", "--spec", str(spec_file)]) == 1
    assert main(["compare", "--planners", "toppra", "--json",
                 str(tmp_path / "missing" / "x.json")]) == 2
    assert main(["compare", "--spec", "no-such-spec"]) == 2
    assert not (tmp_path / "missing").exists()


def test_cli_default_runs_all_four_planners():
    """Without --planners, ctc compare asks for all four planners."""
    args = build_parser().parse_args(["compare"])
    assert tuple(PlannerKind(x) for x in args.planners) == ALL_PLANNERS


def test_compare_drake_toppra_row_on_the_given_grid(tmp_path):
    """``ctc compare --drake-toppra --grid N`` adds Drake's Toppra rows, on N intervals."""
    out = tmp_path / "compare.json"
    code = main(["compare", "--planners", "drake", "--grid", "40", "--drake-toppra",
                 "--json", str(out)])
    rows = {r["label"]: r for r in json.loads(out.read_text())["rows"]}
    intervals = path_grid(spline_path(TABLE1.positions_rad), 40).size - 1
    assert code == 0
    assert set(rows) == {"drake [spline]", "drake-toppra [spline]"}
    assert rows["drake-toppra [spline]"]["details"]["grid_intervals"] == intervals
    assert rows["drake [spline]"]["details"]["grid_intervals"] == intervals
