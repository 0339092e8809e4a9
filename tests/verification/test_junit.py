"""Tests of the JUnit XML of a verification."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from ctc.core.spec import load_spec
from ctc.core.trajectory import JointTrajectory
from verification.junit import report_to_junit_xml
from verification.suite import verify


def test_junit_has_one_testcase_per_result_and_marks_failures():
    """Every result is a testcase (check[joint]); failures carry worst, limit and time."""
    c = np.zeros((1, 3, 6))
    c[0, 0, :] = [0.0, 0.0, -0.5, -1.0, 0.0, 0.0]
    c[0, 1, 3] = -3.3
    report = verify(JointTrajectory(np.array([0.0, 0.1]), c), load_spec("table2"))
    root = ET.fromstring(report_to_junit_xml(report, "x.json"))
    suite = root.find("testsuite")
    cases = suite.findall("testcase")
    assert len(cases) == len(report.results) + len(report.skipped)
    failures = [c for c in cases if c.find("failure") is not None]
    assert [c.get("name") for c in failures] == ["velocity[wrist_1_joint]"]
    message = failures[0].find("failure").get("message")
    assert "-3.3 rad/s exceeds limit 3.14 rad/s" in message and "t=0.0000 s" in message
    assert suite.get("failures") == "1" and root.get("failures") == "1"
    names = {c.get("name") for c in cases}
    assert "position[shoulder_pan_joint]" in names and "jerk" in names


def test_control_characters_in_a_spec_name_give_parseable_xml(tmp_path, capsys):
    """A spec named with control characters (TOML escapes) still gives JUnit XML that
    parses, the characters escaped or removed as XML 1.0 allows."""
    import json
    import xml.etree.ElementTree as ET

    from ctc.core.spec import builtin_spec
    from tests.helpers.cli import run_ctc
    from tests.verification.cli.test_guard import still_json_dict

    spec_text = builtin_spec("table2").to_toml()
    spec_text = "\n".join(line for line in spec_text.splitlines()
                          if not line.startswith("name ="))
    spec = tmp_path / "s.toml"
    spec.write_text('name = "bad\\u0001name\\u001b[31m"\n' + spec_text + "\n")
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps(still_json_dict()))
    junit = tmp_path / "out.xml"
    code, _, err = run_ctc("verify", str(traj), "--spec", str(spec), "--junit", str(junit),
                           capsys=capsys)
    assert code == 0, err
    root = ET.parse(junit).getroot()
    spec_name = root.find("testsuite/properties/property[@name='spec']").get("value")
    assert spec_name.startswith("bad") and "name" in spec_name
    assert not any(ord(c) < 0x20 for c in spec_name)
