"""Tests of ``ctc verify``: the table, exit codes 0/1/2, --json, --junit, and every bad
input (unreadable or malformed file, non-finite value, wrong joints, bad option) as a
one-line exit 2."""

from __future__ import annotations

import json
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from ctc.core.trajectory import JointTrajectory
from tests.helpers.rtde_fixture import write_rtde_log
from tests.helpers.toppra_reference import toppra_motion, toppra_samples
from verification.cli.app import main

STILL = [0.0, 0.0, -0.5, -1.0, 0.0, 0.0]


def ctc(*args: str, capsys) -> tuple[int, str, str]:
    try:
        code = main(list(args))
    except SystemExit as exc:  # argparse usage errors
        code = int(exc.code)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def toppra_csvs(tmp_path_factory):
    d = tmp_path_factory.mktemp("toppra")
    ok, fast = d / "toppra_500hz.csv", d / "toppra_fast.csv"
    toppra_samples(500.0).save_csv(ok)
    toppra_samples(500.0, speedup=1.03).save_csv(fast)
    return ok, fast


def good_csv_text() -> str:
    """Four samples of a still arm at t = 0, 0.1, 0.2, 0.3 s (valid under table2)."""
    rows = [f"{t},0.0,0.0,-0.5,-1.0,0.0,0.0" for t in ("0.0", "0.1", "0.2", "0.3")]
    return "\n".join(["t,q1,q2,q3,q4,q5,q6", *rows]) + "\n"


# -- must show -----------------------------------------------------------------------------
def test_toppra_csv_passes_table2(toppra_csvs, capsys):
    """toppra's Table 1 trajectory as a 500 Hz CSV exits 0 under table2 and says PASS."""
    code, out, err = ctc("verify", str(toppra_csvs[0]), "--spec", "table2", capsys=capsys)
    print(out)
    assert code == 0, out + err
    assert out.strip().splitlines()[-1].startswith("PASS")


def test_toppra_csv_three_percent_faster_fails_naming_checks_joints_times(toppra_csvs,
                                                                         capsys):
    """3% faster exits 1; the table names velocity and acceleration with joints and times."""
    code, out, _ = ctc("verify", str(toppra_csvs[1]), capsys=capsys)
    print(out)
    assert code == 1
    fails = [line.split() for line in out.splitlines() if " FAIL " in line]
    named = {(cells[0], cells[1]) for cells in fails}
    assert named == {("velocity", "shoulder_pan_joint"), ("velocity", "wrist_1_joint"),
                     ("velocity_from_position", "shoulder_pan_joint"),
                     ("velocity_from_position", "wrist_1_joint"),
                     ("acceleration", "shoulder_pan_joint"),
                     ("acceleration", "wrist_1_joint")}
    for cells in fails:
        assert float(cells[7]) > 0.0  # the time column
    verdict = out.strip().splitlines()[-1]
    assert verdict.startswith("FAIL: 6 violations") and "t=" in verdict


def test_json_and_junit_outputs_hold_every_result(toppra_csvs, tmp_path, capsys):
    """--json writes every result; --junit one testcase per check and joint, failures
    marked, skipped checks skipped."""
    out_json, out_xml = tmp_path / "r.json", tmp_path / "r.xml"
    code, _, _ = ctc("verify", str(toppra_csvs[1]), "--json", str(out_json), "--junit",
                     str(out_xml), capsys=capsys)
    assert code == 1
    data = json.loads(out_json.read_text())
    assert data["file"] == str(toppra_csvs[1]) and data["format"] == "csv"
    # 7 checks of 6 joints: position, velocity, velocity_from_position, acceleration,
    # torque and the two consistency checks of the recorded qd and qdd
    assert len(data["results"]) == 42 and data["violations"] == 6
    suite = ET.parse(out_xml).getroot().find("testsuite")
    cases = suite.findall("testcase")
    assert len(cases) == 42 + len(data["skipped"])
    failed = [c.get("name") for c in cases if c.find("failure") is not None]
    assert sorted(failed) == ["acceleration[shoulder_pan_joint]", "acceleration[wrist_1_joint]",
                              "velocity[shoulder_pan_joint]", "velocity[wrist_1_joint]",
                              "velocity_from_position[shoulder_pan_joint]",
                              "velocity_from_position[wrist_1_joint]"]
    assert suite.get("failures") == "6"
    assert sum(c.find("skipped") is not None for c in cases) == len(data["skipped"])


def test_rtde_log_is_verified(tmp_path, capsys):
    """An RTDE recorder log of the toppra motion at 80% speed passes (both signals), with
    --require-rest and the Table 1 waypoints."""
    motion, duration = toppra_motion(slowdown=1.25)
    log = tmp_path / "robot_data.csv"
    write_rtde_log(log, motion, duration, seed=11)
    code, out, err = ctc("verify", str(log), "--require-rest", "--waypoints", "table1",
                         capsys=capsys)
    assert code == 0, out + err
    assert "(rtde, signal target)" in out.splitlines()[0]
    code, out_actual, err = ctc("verify", str(log), "--signal", "actual", capsys=capsys)
    assert code == 0, out_actual + err
    assert "acceleration: estimate" in out_actual.splitlines()[1]
    print(out + out_actual)


def test_exact_json_reports_exact_method(tmp_path, capsys):
    """A JSON trajectory is verified exactly (method column 'exact')."""
    c = np.zeros((1, 2, 6))
    c[0, 0, :] = STILL
    c[0, 1, 0] = 0.5
    path = tmp_path / "t.json"
    JointTrajectory(np.array([0.0, 1.0]), c).save_json(path)
    code, out, _ = ctc("verify", str(path), "--all", capsys=capsys)
    assert code == 0
    velocity_rows = [line for line in out.splitlines() if line.startswith("velocity ")]
    assert len(velocity_rows) == 6 and all(line.rstrip().endswith("exact")
                                           for line in velocity_rows)


def test_one_subprocess_run_exits_1_with_table(toppra_csvs):
    """The installed entry point (python -m verification.cli.app) exits 1 on a violation."""
    result = subprocess.run([sys.executable, "-m", "verification.cli.app", "verify",
                             str(toppra_csvs[1])], capture_output=True, text=True, timeout=120)
    assert result.returncode == 1 and result.stderr == ""
    assert "velocity" in result.stdout


# -- bad input: each its own case, exit 2 and one line on stderr ----------------------------
def _write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text)
    return path


def _rtde(tmp_path, name: str, edit):
    path = tmp_path / name
    write_rtde_log(path, lambda t, order: np.tile(STILL, (t.size, 1)) * (order == 0), 0.05)
    lines = path.read_text().splitlines()
    path.write_text("\n".join(edit(lines)) + "\n")
    return path


def _cells(line: str, index: int, text: str) -> str:
    cells = line.split(" ")
    cells[index] = text
    return " ".join(cells)


BAD_INPUTS = {
    "missing file": (lambda d: d / "nope.csv", [], ["nope.csv", "file not found"]),
    "empty file": (lambda d: _write(d, "empty.csv", ""), [], ["empty.csv", "file is empty"]),
    "header only": (lambda d: _write(d, "header.csv", "t,q1,q2,q3,q4,q5,q6\n"), [],
                    ["header.csv", "need at least two data rows"]),
    "nan": (lambda d: _write(d, "nan.csv", good_csv_text().replace("-0.5", "nan", 1)), [],
            ["nan.csv", "row 2", "column 'q3'", "must be finite"]),
    "inf": (lambda d: _write(d, "inf.csv", good_csv_text().replace("-1.0", "-inf", 1)), [],
            ["inf.csv", "row 2", "column 'q4'", "must be finite"]),
    "decreasing time": (lambda d: _write(d, "dec.csv",
                                         good_csv_text().replace("\n0.2,", "\n0.05,")),
                        [], ["dec.csv", "row 4", "column 't'", "decreasing time stamp"]),
    "repeated time": (lambda d: _write(d, "rep.csv",
                                       good_csv_text().replace("\n0.2,", "\n0.1,")),
                      [], ["rep.csv", "row 4", "column 't'", "repeated time stamp"]),
    "wrong number of joints": (
        lambda d: _write(d, "five.csv", "t,q1,q2,q3,q4,q5\n0,0,0,0,0,0\n1,0,0,0,0,0\n"), [],
        ["five.csv", "trajectory has 5 joints", "table2"]),
    "ragged row": (lambda d: _write(d, "ragged.csv", good_csv_text() + "0.4,0,0\n"), [],
                   ["ragged.csv", "row 6", "expected 7 values, got 3"]),
    "text in a numeric column": (
        lambda d: _write(d, "text.csv", good_csv_text().replace("\n0.1,", "\nzero,")), [],
        ["text.csv", "row 3", "column 't'", "not a number: 'zero'"]),
    "unknown format": (lambda d: _write(d, "odd.dat", "alpha;beta\n1;2\n"), [],
                       ["odd.dat", "row 1", "unknown format"]),
    "invalid json": (lambda d: _write(d, "bad.json", '{"format": '), [],
                     ["bad.json", "invalid JSON"]),
    "json joint names mismatch": (
        lambda d: _named_json(d), [],
        ["named.json", "joint 1 of the trajectory is 'j1'", "'shoulder_pan_joint'"]),
    "spec with other joints": (
        lambda d: _write(d, "ok.csv", good_csv_text()), ["--spec", "SEVEN"],
        ["ok.csv", "trajectory has 6 joints", "has 7"]),
    "rtde missing joint column": (
        lambda d: _rtde(d, "r1.csv", lambda ls: [ls[0].replace("target_q_3", "target_x_3"),
                                                 *ls[1:]]),
        [], ["r1.csv", "row 1", "column 'target_q_3'"]),
    "rtde text in a numeric column": (
        lambda d: _rtde(d, "r2.csv", lambda ls: [ls[0], ls[1], _cells(ls[2], 4, "n/a"),
                                                 *ls[3:]]),
        [], ["r2.csv", "row 3", "column 'target_q_3'", "not a number: 'n/a'"]),
    "rtde repeated time stamp": (
        lambda d: _rtde(d, "r3.csv", lambda ls: [ls[0], ls[1], ls[1], *ls[2:]]),
        [], ["r3.csv", "row 3", "column 'timestamp'", "repeated time stamp"]),
    "signal on a csv": (lambda d: _write(d, "ok2.csv", good_csv_text()),
                        ["--signal", "actual"], ["ok2.csv", "--signal applies to RTDE"]),
    "unknown spec": (lambda d: _write(d, "ok3.csv", good_csv_text()),
                     ["--spec", "table9"], ["table9", "not a built-in spec"]),
    "unknown --format value": (lambda d: _write(d, "ok4.csv", good_csv_text()),
                               ["--format", "xml"], ["invalid choice: 'xml'"]),
    "csv read as rtde": (lambda d: _write(d, "ok5.csv", good_csv_text()),
                         ["--format", "rtde"], ["ok5.csv", "no 'timestamp' column"]),
    "output directory missing": (lambda d: _write(d, "ok6.csv", good_csv_text()),
                                 ["--junit", "/nonexistent/dir/x.xml"],
                                 ["/nonexistent/dir/x.xml", "output directory does not exist"]),
}


def _named_json(directory):
    path = directory / "named.json"
    c = np.zeros((1, 1, 6)) + np.array(STILL)
    JointTrajectory(np.array([0.0, 1.0]), c, tuple(f"j{i + 1}" for i in range(6))).save_json(
        path)
    return path


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_exits_2_with_one_line(case, tmp_path, capsys):
    """Each bad input: exit 2, one line on stderr saying what and where, nothing on
    stdout, and an existing --json output left as it was."""
    make, extra, expected = BAD_INPUTS[case]
    path = make(tmp_path)
    seven = tmp_path / "seven.toml"
    seven.write_text("position_min = [-1,-1,-1,-1,-1,-1,-1]\nposition_max = 1\n"
                     "velocity_max = 1\nacceleration_max = 1\n")
    extra = [str(seven) if a == "SEVEN" else a for a in extra]
    previous = tmp_path / "previous.json"
    previous.write_text("earlier run\n")
    code, out, err = ctc("verify", str(path), *extra, "--json", str(previous), capsys=capsys)
    assert code == 2, (case, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for fragment in expected:
        assert fragment in lines[0], (case, lines[0])
    assert "Traceback" not in err and out == ""
    assert previous.read_text() == "earlier run\n"
    assert not list(tmp_path.glob(".previous.json.*"))


def test_short_csv_with_a_position_jump_and_a_still_velocity_column_fails(tmp_path, capsys):
    """Four rows 2 ms apart, q1 jumping 0.2 rad while the recorded qd says still: exit 1,
    velocity_consistency and velocity_from_position name shoulder_pan_joint, and the
    tolerance rule is printed."""
    rows = ["0,0,0,-0.5,-1,0,0", "0.002,0.2,0,-0.5,-1,0,0", "0.004,0.2,0,-0.5,-1,0,0",
            "0.006,0.2,0,-0.5,-1,0,0"]
    path = tmp_path / "jump.csv"
    path.write_text("t,q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6\n"
                    + "".join(f"{r},0,0,0,0,0,0\n" for r in rows))
    code, out, _ = ctc("verify", str(path), capsys=capsys)
    assert code == 1, out
    failed = {tuple(line.split()[:2]) for line in out.splitlines() if " FAIL " in line}
    assert ("velocity_consistency", "shoulder_pan_joint") in failed
    assert ("velocity_from_position", "shoulder_pan_joint") in failed
    assert "consistency: velocity_consistency (qd vs q):" in out
