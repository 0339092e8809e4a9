"""Tests of ``ctc verify`` on the formats users exchange: ROS 2 JointTrajectory YAML,
JointState and JointTrajectory bags, URScript; --tolerance-rel; and each bad input as a
one-line exit 2 naming the file."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from ctc.core.trajectory import JointTrajectory
from tests.helpers.cli import run_ctc as ctc
from tests.helpers.ros_bags import (
    UR_DRIVER_ORDER,
    BagKind,
    bag_path,
    write_joint_state_bag,
    write_joint_trajectory_bag,
)
from ur5e.parameters import JOINT_NAMES
from verification.outputs.ros_yaml import write_joint_trajectory_yaml
from verification.outputs.urscript import write_urscript

FAILING = {("velocity", "shoulder_pan_joint"), ("velocity", "wrist_1_joint"),
           ("velocity_from_position", "shoulder_pan_joint"),
           ("velocity_from_position", "wrist_1_joint"),
           ("acceleration", "shoulder_pan_joint"), ("acceleration", "wrist_1_joint")}




def failing_rows(out: str) -> set[tuple[str, str]]:
    return {(c[0], c[1]) for c in (line.split() for line in out.splitlines() if " FAIL " in line)}


@pytest.fixture(scope="module")
def files(tmp_path_factory, improved_table1):
    """The improved Table 1 plan and the same played 3% faster, as YAML (joints in the UR
    driver's order) and as JointState bags of each kind, plus a bag of both as
    JointTrajectory messages."""
    d = tmp_path_factory.mktemp("exchange")
    fast = improved_table1.time_scaled(1.0 / 1.03)
    out = {}
    for name, trajectory in (("ok", improved_table1), ("fast", fast)):
        samples = trajectory.sample(500.0)
        out[f"{name}.yaml"] = d / f"{name}.yaml"
        write_joint_trajectory_yaml(out[f"{name}.yaml"], samples, joint_order=UR_DRIVER_ORDER)
        for kind in BagKind:
            out[f"{name}.{kind.value}"] = bag_path(d, f"{name}_{kind.value}", kind)
            write_joint_state_bag(out[f"{name}.{kind.value}"], samples, kind)
    out["both"] = bag_path(d, "both", BagKind.MCAP)
    write_joint_trajectory_bag(out["both"], [improved_table1.sample(500.0),
                                             fast.sample(500.0)], BagKind.MCAP)
    out["plan.script"] = d / "plan.script"
    write_urscript(out["plan.script"], improved_table1)
    return {k: str(v) for k, v in out.items()}


@pytest.mark.parametrize("name", ["yaml", "db3", "mcap", "bag"])
def test_compliant_plan_passes_and_three_percent_faster_fails(name, files, capsys):
    """In the UR driver's joint order, the plan exits 0; 3% faster exits 1 naming velocity
    and acceleration of the two binding joints, with --format auto."""
    code, out, err = ctc("verify", files[f"ok.{name}"], capsys=capsys)
    assert code == 0, out + err
    assert "joints matched to the spec by name" in out
    code, out, err = ctc("verify", files[f"fast.{name}"], capsys=capsys)
    assert code == 1, out + err
    assert failing_rows(out) == FAILING
    assert out.strip().splitlines()[-1].startswith("FAIL: 6 violations")


def test_joint_trajectory_bag_verifies_every_message(files, tmp_path, capsys):
    """Each JointTrajectory message is verified; the second (3% faster) fails by its
    number and stamps; JSON and JUnit hold one entry per message."""
    out_json, out_xml = tmp_path / "r.json", tmp_path / "r.xml"
    code, out, err = ctc("verify", files["both"], "--format", "rosbag", "--topic",
                         "/scaled_joint_trajectory", "--json", str(out_json), "--junit",
                         str(out_xml), capsys=capsys)
    assert code == 1, out + err
    last = out.strip().splitlines()[-1]
    assert last.startswith("FAIL: 1 of 2 messages violate spec 'table2': message 2 of 2 on "
                           "/scaled_joint_trajectory (header stamp 0.000000000 s, recorded at "
                           "1700000001.123456789 s)")
    data = json.loads(out_json.read_text())
    assert data["topic"] == "/scaled_joint_trajectory" and data["passed"] is False
    assert [m["passed"] for m in data["messages"]] == [True, False]
    assert data["messages"][1]["details"]["message_number"] == 2
    suites = ET.parse(out_xml).getroot().findall("testsuite")
    assert len(suites) == 2 and [s.get("failures") for s in suites] == ["0", "6"]


def test_urscript_program_of_the_plan_passes(files, capsys):
    """The servo program written from the plan reads back and passes with estimated
    derivatives."""
    code, out, err = ctc("verify", files["plan.script"], capsys=capsys)
    assert code == 0, out + err
    assert "(urscript)" in out.splitlines()[0] and "estimated" in out


def test_tolerance_in_force_is_printed_and_written(files, tmp_path, capsys):
    """The tolerance line says strict by default; --tolerance-rel is printed and written to
    the JSON and the JUnit properties."""
    code, out, _ = ctc("verify", files["ok.yaml"], capsys=capsys)
    assert "tolerance: strict (relative 0), on top of the spec's absolute position 5e-05 rad" \
        in out
    out_json, out_xml = tmp_path / "r.json", tmp_path / "r.xml"
    code, out, _ = ctc("verify", files["ok.yaml"], "--tolerance-rel", "1e-6", "--json",
                       str(out_json), "--junit", str(out_xml), capsys=capsys)
    assert code == 0 and "tolerance: relative 1e-06 of each limit" in out
    data = json.loads(out_json.read_text())
    assert data["tolerance"]["relative"] == 1e-6
    assert data["tolerance"]["absolute"]["velocity_rad_s"] == 1e-9
    props = {p.get("name"): p.get("value")
             for p in ET.parse(out_xml).getroot().iter("property")}
    assert props["tolerance_rel"] == "1e-06" and props["tolerance_position_rad"] == "5e-05"


def test_relative_tolerance_accepts_a_deliberate_overshoot(tmp_path, capsys):
    """A motion 5e-7 past the velocity limit fails strict, fails 1e-7 and passes 1e-6."""
    c = np.zeros((1, 2, 6))
    c[0, 0, :] = [0.0, 0.0, -0.5, -1.0, 0.0, 0.0]
    c[0, 1, 0] = 3.14 * (1 + 5e-7)
    path = tmp_path / "over.json"
    JointTrajectory(np.array([0.0, 0.1]), c, JOINT_NAMES).save_json(path)
    assert ctc("verify", str(path), capsys=capsys)[0] == 1
    assert ctc("verify", str(path), "--tolerance-rel", "1e-7", capsys=capsys)[0] == 1
    assert ctc("verify", str(path), "--tolerance-rel", "1e-6", capsys=capsys)[0] == 0


def one_line_exit_2(args, capsys, *needles):
    code, out, err = ctc("verify", *args, capsys=capsys)
    assert code == 2, out + err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    for needle in needles:
        assert needle in err, err
    return err


def test_bad_bag_inputs_exit_2_naming_the_file(files, capsys):
    """A missing topic lists the topics; --topic on a YAML file is refused."""
    one_line_exit_2([files["ok.mcap"], "--topic", "/nope"], capsys, files["ok.mcap"],
                    "no topic '/nope'", "/joint_states (sensor_msgs/msg/JointState)")
    one_line_exit_2([files["ok.yaml"], "--topic", "/x"], capsys, "--topic applies to ROS bags")


def test_wrong_type_names_and_order_exit_2(tmp_path, files, capsys):
    """A message of another type, joint names that differ from the spec's and stamps out
    of order each exit 2 with one line naming the file."""
    pose = tmp_path / "pose.yaml"
    pose.write_text("header: {}\npose:\n  position: {x: 1.0}\n---\n")
    one_line_exit_2([str(pose), "--format", "ros-yaml"], capsys, str(pose),
                    "is not a trajectory_msgs/msg/JointTrajectory")
    text = open(files["ok.yaml"]).read()
    renamed = tmp_path / "renamed.yaml"
    renamed.write_text(text.replace("- elbow_joint", "- elbow"))
    one_line_exit_2([str(renamed)], capsys, str(renamed), "missing ['elbow_joint']",
                    "not in the spec ['elbow']")
    swapped = tmp_path / "swapped.yaml"
    swapped.write_text(text.replace("nanosec: 2000000\n", "nanosec: 9000000\n", 1))
    one_line_exit_2([str(swapped)], capsys, str(swapped), "out of order")


def test_script_without_servoj_and_bad_tolerance_exit_2(tmp_path, capsys):
    """A script without servoj lines, and a negative or non-numeric --tolerance-rel, exit 2
    with one line."""
    script = tmp_path / "empty.script"
    script.write_text("def p():\n  movej([0, 0, 0, 0, 0, 0])\nend\n")
    one_line_exit_2([str(script)], capsys, str(script), "no servoj lines")
    for bad in ("--tolerance-rel=-1e-6", "--tolerance-rel=-0.5", "--tolerance-rel=abc",
                "--tolerance-rel=nan", "--tolerance-rel=1.5"):
        one_line_exit_2([str(script), bad], capsys, "--tolerance-rel",
                        "expected a fraction in [0, 1)")


def test_unknown_text_still_names_every_format(write_file, capsys):
    """A file of no known format exits 2 listing the formats read."""
    path = write_file("x.txt", "hello world\n")
    one_line_exit_2([str(path)], capsys, "unknown format", "ROS bag", "URScript")


def test_spec_joint_names_drive_the_matching(tmp_path, capsys, files):
    """JointTrajectory YAML joints are matched to the names of a custom spec."""
    spec = tmp_path / "spec.toml"
    names = ", ".join(f'"{n}"' for n in JOINT_NAMES)
    spec.write_text(f"joint_names = [{names}]\nposition_min = -6.3\nposition_max = 6.3\n"
                    "velocity_max = 3.14\nacceleration_max = 6.28\n")
    code, out, err = ctc("verify", files["ok.yaml"], "--spec", str(spec), capsys=capsys)
    assert code == 0, out + err
