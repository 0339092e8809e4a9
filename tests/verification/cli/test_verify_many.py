"""Tests of ``ctc verify PATH...`` on several files and directories: one line per file, a
summary, --json and --junit per file, exit 1 on a violation and 2 on an unreadable file,
the same with --jobs 2."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from tests.helpers.cli import run_ctc
from tests.helpers.rtde_fixture import write_rtde_log
from tests.helpers.toppra_reference import toppra_samples

STILL = [0.0, 0.0, -0.5, -1.0, 0.0, 0.0]


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    """A folder of logs: a passing CSV, and below it a 3% too fast CSV, a still RTDE log,
    a broken JSON and a text file that is no trajectory (not picked up)."""
    root = tmp_path_factory.mktemp("fleet")
    (root / "cell2" / "day1").mkdir(parents=True)
    toppra_samples(500.0).save_csv(root / "ok.csv")
    toppra_samples(500.0, speedup=1.03).save_csv(root / "cell2" / "fast.csv")
    write_rtde_log(root / "cell2" / "day1" / "robot_data.csv",
                   lambda t, order: np.tile(STILL, (t.size, 1)) * (order == 0), 0.05)
    (root / "cell2" / "broken.json").write_text("{not json")
    (root / "cell2" / "notes.txt").write_text("not a trajectory\n")
    return root


def _names(root) -> dict[str, str]:
    return {"ok": str(root / "ok.csv"), "fast": str(root / "cell2" / "fast.csv"),
            "rtde": str(root / "cell2" / "day1" / "robot_data.csv"),
            "broken": str(root / "cell2" / "broken.json")}


def test_directory_is_searched_recursively_one_line_per_file(fleet, capsys):
    """A folder: every trajectory file below it, in name order, one line each (PASS, FAIL
    naming the violations, ERROR with the reason), then the summary; exit 2 (unreadable
    beats violating), and a .txt file is not picked up."""
    names = _names(fleet)
    code, out, err = run_ctc("verify", str(fleet), capsys=capsys)
    lines = out.strip().splitlines()
    assert code == 2, out + err
    assert [line.split()[1].rstrip(":") for line in lines[:-1]] == sorted(
        [names["broken"], names["rtde"], names["fast"], names["ok"]])
    by_file = {line.split()[1].rstrip(":"): line for line in lines[:-1]}
    assert by_file[names["ok"]].startswith("PASS") and "worst margin" in by_file[names["ok"]]
    assert by_file[names["fast"]].startswith("FAIL") and "velocity" in by_file[names["fast"]]
    assert by_file[names["rtde"]].startswith("PASS") and "(rtde)" in by_file[names["rtde"]]
    assert by_file[names["broken"]].startswith("ERROR") and "unreadable" in by_file[
        names["broken"]]
    assert lines[-1] == "4 files against spec 'table2': 2 pass, 1 fail, 1 unreadable, 0 crashed"
    assert "notes.txt" not in out


def test_violation_without_unreadable_exits_1(fleet, capsys):
    """Readable files only, one of them too fast: exit 1."""
    names = _names(fleet)
    code, out, _ = run_ctc("verify", names["ok"], names["fast"], capsys=capsys)
    assert code == 1 and out.strip().splitlines()[-1].endswith("1 fail, 0 unreadable, 0 crashed")
    code, _, _ = run_ctc("verify", names["ok"], names["rtde"], capsys=capsys)
    assert code == 0


def test_json_has_one_entry_per_file_as_a_single_verify_writes_it(fleet, tmp_path, capsys):
    """--json: one entry per file in order, a readable one with the same fields a single
    ``ctc verify FILE --json`` writes (plus its status), an unreadable one with its error."""
    names = _names(fleet)
    many, one = tmp_path / "many.json", tmp_path / "one.json"
    run_ctc("verify", names["ok"], names["broken"], "--json", str(many), capsys=capsys)
    run_ctc("verify", names["ok"], "--json", str(one), capsys=capsys)
    document = json.loads(many.read_text())
    single = json.loads(one.read_text())
    assert document["passed"] is False and document["summary"]["unreadable"] == 1
    first, second = document["files"]
    assert first["status"] == "pass"
    assert {k: v for k, v in first.items() if k != "status"} == single
    assert second == {"file": names["broken"], "status": "unreadable",
                      "error": second["error"]} and "broken.json" in second["error"]


def test_junit_has_one_testsuite_per_file_named_by_its_path(fleet, tmp_path, capsys):
    """--junit: one testsuite per file named by its path; the fast file's failures and the
    broken file's error are counted in the totals."""
    names = _names(fleet)
    out = tmp_path / "junit.xml"
    run_ctc("verify", str(fleet), "--junit", str(out), capsys=capsys)
    root = ET.parse(out).getroot()
    suites = {s.get("name"): s for s in root.findall("testsuite")}
    assert set(suites) == {f"ctc verify {p}" for p in names.values()}
    assert int(suites[f"ctc verify {names['fast']}"].get("failures")) >= 1
    assert suites[f"ctc verify {names['broken']}"].get("errors") == "1"
    assert int(root.get("failures")) == sum(int(s.get("failures")) for s in suites.values())
    assert root.get("errors") == "1"


def test_two_jobs_print_and_write_the_same(fleet, tmp_path, capsys):
    """--jobs 2 prints the same lines and writes the same JSON and JUnit as one job."""
    outputs = []
    for jobs in ("1", "2"):
        path, junit = tmp_path / f"j{jobs}.json", tmp_path / f"j{jobs}.xml"
        code, out, _ = run_ctc("verify", str(fleet), "--jobs", jobs, "--json", str(path),
                               "--junit", str(junit), capsys=capsys)
        outputs.append((code, out, json.loads(path.read_text()), junit.read_text()))
    assert outputs[0] == outputs[1]


def test_missing_path_is_reported_unreadable_and_others_still_verified(fleet, tmp_path,
                                                                       capsys):
    """A path that does not exist is one ERROR line; the other file is still verified."""
    names = _names(fleet)
    code, out, _ = run_ctc("verify", names["ok"], str(tmp_path / "gone.csv"), capsys=capsys)
    assert code == 2
    assert out.splitlines()[0].startswith("PASS") and "file not found" in out.splitlines()[1]


def test_empty_directory_exits_2_with_one_line(tmp_path, capsys):
    """A folder with no trajectory file in it: exit 2, one line naming it."""
    (tmp_path / "empty").mkdir()
    code, _, err = run_ctc("verify", str(tmp_path / "empty"), str(tmp_path), capsys=capsys)
    assert code == 2 and "no trajectory files" in err and len(err.strip().splitlines()) == 1
