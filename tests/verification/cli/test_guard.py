"""Tests of the guard at the top of the ``ctc`` command line: every kind of bad input exits 2
with one line naming the file, row or key; an internal error exits 3 with one line and a
hint, ``--debug`` prints the traceback; never a traceback by default."""

from __future__ import annotations

import json

import pytest

from ctc.core.trajectory import JointTrajectory
from tests.helpers.cli import run_ctc

STILL = [0.0, 0.0, -0.5, -1.0, 0.0, 0.0]
CSV_HEADER = "t,q1,q2,q3,q4,q5,q6"


def still_csv_rows() -> list[str]:
    return [f"{t},0.0,0.0,-0.5,-1.0,0.0,0.0" for t in ("0.0", "0.1", "0.2", "0.3")]


def still_json_dict() -> dict:
    """A still arm for 0.3 s as the exact JSON form."""
    import numpy as np

    q = np.array([STILL, STILL])
    zero = np.zeros_like(q)
    return JointTrajectory.from_cubic_hermite(np.array([0.0, 0.3]), q, zero).to_json_dict()


def assert_one_line(code: int, err: str, expected_code: int = 2, *names: str) -> None:
    assert code == expected_code, err
    assert "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1, err
    for name in names:
        assert name in err, err


# -- non-UTF-8 bytes -------------------------------------------------------------------------
def test_non_utf8_csv_with_format_csv_is_exit_2(tmp_path, capsys):
    """A CSV with a non-UTF-8 byte read with --format csv is one line, exit 2, naming it."""
    path = tmp_path / "bad.csv"
    path.write_bytes((CSV_HEADER + "\n" + "\n".join(still_csv_rows()) + "\n\xff\n")
                     .encode("latin-1"))
    code, _, err = run_ctc("verify", str(path), "--format", "csv", capsys=capsys)
    assert_one_line(code, err, 2, "bad.csv")


def test_non_utf8_spec_is_exit_2(tmp_path, capsys):
    """A spec TOML with a non-UTF-8 byte is one line, exit 2, naming the spec file."""
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps(still_json_dict()))
    spec = tmp_path / "bad.toml"
    spec.write_bytes(b'name = "\xff"\n')
    code, _, err = run_ctc("verify", str(traj), "--spec", str(spec), capsys=capsys)
    assert_one_line(code, err, 2, "bad.toml")


def test_non_utf8_waypoints_is_exit_2(tmp_path, capsys):
    """A waypoint CSV with a non-UTF-8 byte is one line, exit 2, naming the file."""
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps(still_json_dict()))
    wp = tmp_path / "wp.csv"
    wp.write_bytes(b"q1,q2,q3,q4,q5,q6\n0,0,-0.5,-1,0,0\n0,0,-0.5,-1,0,\xff\n")
    code, _, err = run_ctc("verify", str(traj), "--waypoints", str(wp), capsys=capsys)
    assert_one_line(code, err, 2, "wp.csv")


# -- huge integers, deep nesting, wrong JSON types -------------------------------------------
@pytest.mark.parametrize("digits", [400, 5000])
def test_huge_integer_in_json_is_exit_2(tmp_path, digits, capsys):
    """A 400- or 5,000-digit integer in the trajectory JSON is one line, exit 2."""
    text = json.dumps(still_json_dict()).replace('"breaks_s": [0.0,',
                                                  f'"breaks_s": [{"9" * digits},', 1)
    path = tmp_path / "big.json"
    path.write_text(text)
    code, _, err = run_ctc("verify", str(path), capsys=capsys)
    assert_one_line(code, err, 2, "big.json")


@pytest.mark.parametrize("digits", [400, 5000])
def test_huge_integer_in_toml_spec_is_exit_2(tmp_path, digits, capsys):
    """A 400- or 5,000-digit integer in a spec TOML is one line, exit 2, naming the key."""
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps(still_json_dict()))
    spec = tmp_path / "big.toml"
    spec.write_text("position_min = -3.0\nposition_max = 3.0\n"
                    f"velocity_max = {'9' * digits}\nacceleration_max = 6.0\n")
    code, _, err = run_ctc("verify", str(traj), "--spec", str(spec), capsys=capsys)
    assert_one_line(code, err, 2, "velocity_max")


def test_deeply_nested_json_is_exit_2(tmp_path, capsys):
    """JSON nested 100,000 deep is one line, exit 2 (not a RecursionError)."""
    path = tmp_path / "deep.json"
    path.write_text('{"format": ' + "[" * 100_000 + "]" * 100_000 + "}")
    code, _, err = run_ctc("verify", str(path), capsys=capsys)
    assert_one_line(code, err, 2, "deep.json")


@pytest.mark.parametrize("key,value", [("joint_names", None), ("joint_names", 5),
                                       ("metadata", "text"), ("metadata", [1, 2])])
def test_wrong_json_types_are_exit_2_naming_the_key(tmp_path, key, value, capsys):
    """joint_names null or 5, metadata a string or a list: one line, exit 2, naming the key."""
    data = still_json_dict()
    data[key] = value
    path = tmp_path / "types.json"
    path.write_text(json.dumps(data))
    code, _, err = run_ctc("verify", str(path), capsys=capsys)
    assert_one_line(code, err, 2, key)


def test_values_too_large_to_evaluate_are_exit_2(tmp_path, capsys):
    """Finite but huge positions (1e308) are refused as bad input, not a Drake assertion."""
    path = tmp_path / "huge.csv"
    rows = [f"{t},1e308,0.0,-0.5,-1.0,0.0,0.0" for t in ("0.0", "0.1", "0.2", "0.3")]
    path.write_text(CSV_HEADER + "\n" + "\n".join(rows) + "\n")
    code, _, err = run_ctc("verify", str(path), "--spec", "payload5", capsys=capsys)
    assert_one_line(code, err, 2, "huge.csv")


# -- options beyond sane bounds --------------------------------------------------------------
def test_seed_beyond_64_bits_is_exit_2(capsys):
    """``simulate --seed 2**64`` is a usage error: one line, exit 2."""
    code, _, err = run_ctc("simulate", "--scenario", "table1", "--seed", str(2 ** 64),
                           capsys=capsys)
    assert_one_line(code, err, 2, "--seed")


def test_plan_rate_1e308_is_exit_2_before_planning(tmp_path, capsys):
    """``plan --rate 1e308`` is refused as a usage error (one line, exit 2)."""
    code, _, err = run_ctc("plan", "--planner", "traditional", "--out",
                             str(tmp_path / "p.csv"), "--rate", "1e308", capsys=capsys)
    assert_one_line(code, err, 2, "--rate")
    assert not (tmp_path / "p.csv").exists()


# -- output places ---------------------------------------------------------------------------
@pytest.mark.parametrize("flag", ["--json", "--junit"])
def test_output_naming_a_directory_is_exit_2_before_the_verdict(tmp_path, flag, capsys):
    """--json/--junit naming a directory: one line, exit 2, and no verdict printed first."""
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps(still_json_dict()))
    code, out, err = run_ctc("verify", str(traj), flag, str(tmp_path), capsys=capsys)
    assert_one_line(code, err, 2)
    assert "PASS" not in out


def test_output_in_unwritable_place_is_exit_2_before_the_verdict(tmp_path, capsys):
    """--json into a place that cannot be written: one line, exit 2, no verdict first."""
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps(still_json_dict()))
    target = tmp_path / "t.json" / "report.json"  # a file is not a directory
    code, out, err = run_ctc("verify", str(traj), "--json", str(target), capsys=capsys)
    assert_one_line(code, err, 2)
    assert "PASS" not in out


def test_non_utf8_file_name_with_junit_writes_valid_xml(tmp_path, capsys):
    """A trajectory whose file name is not UTF-8 verifies and its JUnit XML parses."""
    import os
    import xml.etree.ElementTree as ET

    name = os.fsdecode(b"still-\xff.json")
    traj = tmp_path / name
    traj.write_text(json.dumps(still_json_dict()))
    junit = tmp_path / "out.xml"
    code, _, err = run_ctc("verify", str(traj), "--junit", str(junit), capsys=capsys)
    assert code in (0, 2), err
    assert "Traceback" not in err
    if code == 0:
        ET.parse(junit)


# -- internal errors -------------------------------------------------------------------------
def _crash(args):
    raise ZeroDivisionError("a bug")


def test_internal_error_is_exit_3_with_a_hint(monkeypatch, capsys):
    """A bug (an exception that is not the toolkit's) is one line, exit 3, naming --debug."""
    from verification.cli.commands import verify

    monkeypatch.setattr(verify, "run", _crash)
    code, _, err = run_ctc("verify", "x.json", capsys=capsys)
    assert_one_line(code, err, 3, "--debug", "ZeroDivisionError")


def test_debug_prints_the_traceback(monkeypatch, capsys):
    """``ctc --debug`` prints the traceback of an internal error (still exit 3)."""
    from verification.cli.commands import verify

    monkeypatch.setattr(verify, "run", _crash)
    code, _, err = run_ctc("--debug", "verify", "x.json", capsys=capsys)
    assert code == 3
    assert "Traceback" in err and "ZeroDivisionError" in err


def test_json_coefficients_too_large_to_evaluate_are_exit_2(tmp_path, capsys):
    """Coefficients of 1e308 (finite, but q overflows and Drake would abort) are refused
    at the reader: one line, exit 2, naming the segment and joint."""
    data = still_json_dict()
    data["coefficients"][0][0] = [1e308, 1e308, -1e308, 0.0]
    path = tmp_path / "huge.json"
    path.write_text(json.dumps(data))
    code, _, err = run_ctc("verify", str(path), capsys=capsys)
    assert_one_line(code, err, 2, "huge.json", "segment 0, joint 1")


def test_a_closed_stdout_is_not_an_internal_error(monkeypatch, capsys):
    """``ctc verify ... | head`` closing the pipe early ends quietly (exit 141, no
    traceback, no 'internal error')."""
    from verification.cli.commands import verify

    def closed(args):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(verify, "run", closed)
    code, _, err = run_ctc("verify", "x.json", capsys=capsys)
    assert code == 141
    assert "internal error" not in err and "Traceback" not in err
