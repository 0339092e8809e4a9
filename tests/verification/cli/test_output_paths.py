"""Tests that no ``ctc`` output destroys an input: an output path that is an input path (also
through a link) is refused before anything is written, leaving the file as it was."""

from __future__ import annotations

import json

from ctc.core.waypoints import TABLE1
from tests.helpers.cli import run_ctc
from tests.verification.cli.test_guard import still_json_dict


def test_verify_json_onto_its_input_is_refused(tmp_path, capsys):
    """``ctc verify X --json X`` exits 2 naming X and leaves the trajectory unchanged."""
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps(still_json_dict()))
    before = traj.read_bytes()
    code, out, err = run_ctc("verify", str(traj), "--json", str(traj), capsys=capsys)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "t.json" in err
    assert traj.read_bytes() == before
    assert "PASS" not in out


def test_verify_junit_onto_its_input_through_a_link_is_refused(tmp_path, capsys):
    """A --junit path that is a link to the input is the input: exit 2, file unchanged."""
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps(still_json_dict()))
    link = tmp_path / "link.xml"
    link.symlink_to(traj)
    before = traj.read_bytes()
    code, _, err = run_ctc("verify", str(traj), "--junit", str(link), capsys=capsys)
    assert code == 2, err
    assert traj.read_bytes() == before


def test_verify_json_and_junit_on_the_same_path_is_refused(tmp_path, capsys):
    """--json and --junit naming one file: exit 2 before anything is written."""
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps(still_json_dict()))
    out = tmp_path / "r.out"
    code, _, err = run_ctc("verify", str(traj), "--json", str(out), "--junit", str(out),
                           capsys=capsys)
    assert code == 2, err
    assert not out.exists()


def test_plan_out_and_json_on_the_same_path_is_refused(tmp_path, capsys):
    """``ctc plan --out X --json X`` exits 2 before planning; nothing is written."""
    out = tmp_path / "p.json"
    code, stdout, err = run_ctc("plan", "--planner", "traditional", "--out", str(out),
                                "--json", str(out), capsys=capsys)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()
    assert stdout == ""


def test_plan_out_onto_its_waypoints_is_refused(tmp_path, capsys):
    """``ctc plan --waypoints W.csv --out W.csv`` exits 2 and leaves the waypoints as they
    were."""
    wp = tmp_path / "W.csv"
    TABLE1.save_csv(wp)
    before = wp.read_bytes()
    code, _, err = run_ctc("plan", "--planner", "traditional", "--waypoints", str(wp),
                           "--out", str(wp), capsys=capsys)
    assert code == 2, err
    assert "W.csv" in err
    assert wp.read_bytes() == before


def test_plan_json_onto_its_spec_is_refused(tmp_path, capsys):
    """``ctc plan --spec S.toml --json S.toml`` exits 2 and leaves the spec unchanged."""
    from ctc.core.spec import builtin_spec

    spec = tmp_path / "S.toml"
    spec.write_text(builtin_spec("table2").to_toml())
    before = spec.read_bytes()
    code, _, err = run_ctc("plan", "--planner", "traditional", "--spec", str(spec),
                           "--out", str(tmp_path / "p.json"), "--json", str(spec),
                           capsys=capsys)
    assert code == 2, err
    assert spec.read_bytes() == before
