"""Property-based fuzzing of every reader and the spec loader: random bytes, random JSON and
TOML structures and mutated valid files either read or raise the toolkit's own error,
never anything else (a traceback at the command line).

Each property runs briefly in the normal suite and long in the slow one (``make
test-slow``)."""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ctc.core.samples import samples_from_csv_text
from ctc.core.spec import builtin_spec, load_spec, spec_from_toml
from ctc.core.trajectory import JSON_FORMAT, JointTrajectory
from ctc.core.waypoints import TABLE1, load_waypoints
from tests.helpers.ros_bags import BagKind, bag_path, write_joint_state_bag
from tests.helpers.rtde_fixture import write_rtde_log
from ur5e.errors import ToolkitError
from ur5e.parameters import JOINT_NAMES
from verification.inputs.readers import TrajectoryFormat, load_parts
from verification.outputs.ros_yaml import joint_trajectory_yaml
from verification.outputs.urscript import write_urscript

# max_examples of the short run in the normal suite, and of the long one (slow; the
# environment's CTC_FUZZ_EXAMPLES overrides it)
LONG_EXAMPLES = int(os.environ.get("CTC_FUZZ_EXAMPLES", "1500"))
RUNS = [pytest.param(10, id="short"),
        pytest.param(LONG_EXAMPLES, id="long", marks=pytest.mark.slow)]
TEXT_FORMATS = [f for f in TrajectoryFormat if f is not TrajectoryFormat.ROSBAG]


def _run(examples: int, strategy: st.SearchStrategy, prop: Callable[[object], None]) -> None:
    """Check ``prop`` on ``examples`` draws of ``strategy`` (hypothesis, no deadline)."""
    @settings(max_examples=examples, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(strategy)
    def check(value: object) -> None:
        prop(value)

    check()


def _only_toolkit_errors(action: Callable[[], object]) -> None:
    try:
        action()
    except ToolkitError:
        pass


def _in_file(data: bytes, suffix: str, action: Callable[[str], object]) -> None:
    """``action(path)`` on a temporary file holding ``data``."""
    fd, path = tempfile.mkstemp(suffix=suffix)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        _only_toolkit_errors(lambda: action(path))
    finally:
        os.unlink(path)


# -- valid files to mutate -------------------------------------------------------------------
def _valid_files() -> dict[str, tuple[str, bytes]]:
    """One small valid file of every format: name -> (suffix, bytes)."""
    q0 = np.array([0.0, 0.0, -0.5, -1.0, 0.0, 0.0])
    q = np.vstack([q0, q0 + 0.05])
    zero = np.zeros_like(q)
    trajectory = JointTrajectory.from_quintic_hermite(np.array([0.0, 0.2]), q, zero, zero,
                                                      JOINT_NAMES)
    samples = trajectory.sample(50.0)
    out: dict[str, tuple[str, bytes]] = {
        "json": (".json", json.dumps(trajectory.to_json_dict()).encode()),
        "csv": (".csv", samples.to_csv_text().encode()),
        "yaml": (".yaml", joint_trajectory_yaml(samples).encode()),
        "toml": (".toml", builtin_spec("table2").to_toml().encode()),
        "waypoints": (".csv", TABLE1.to_csv_text().encode()),
    }
    with tempfile.TemporaryDirectory() as d:
        script = Path(d) / "p.script"
        write_urscript(script, trajectory)
        out["urscript"] = (".script", script.read_bytes())

        def motion(t: np.ndarray, order: int) -> np.ndarray:
            return np.asarray(trajectory.evaluate(np.clip(t, 0.0, 0.2), order))

        log = Path(d) / "log.csv"
        write_rtde_log(log, motion, 0.2, still_s=0.01)
        out["rtde"] = (".csv", b"\n".join(log.read_bytes().splitlines()[:40]) + b"\n")
        bag = bag_path(Path(d), "b", BagKind.ROS1)  # ROS 1: one file (ROS 2: a folder)
        write_joint_state_bag(bag, samples, BagKind.ROS1)
        out["rosbag"] = (".bag", bag.read_bytes())
    return out


VALID = _valid_files()


@st.composite
def mutated(draw: st.DrawFn, data: bytes) -> bytes:
    """``data`` with a few random edits: bytes replaced, inserted, deleted, lines repeated."""
    buf = bytearray(data)
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["replace", "insert", "delete", "repeat", "digits"]))
        at = draw(st.integers(0, max(len(buf) - 1, 0)))
        if kind == "replace" and buf:
            buf[at] = draw(st.integers(0, 255))
        elif kind == "insert":
            buf[at:at] = draw(st.binary(min_size=1, max_size=8))
        elif kind == "delete":
            del buf[at:at + draw(st.integers(1, 64))]
        elif kind == "digits":
            buf[at:at] = draw(st.sampled_from([b"9" * 400, b"1e308", b"-1e308", b"nan",
                                               b"inf", b"[" * 50, b"\xff\xfe", b"\x00"]))
        else:
            end = bytes(buf).find(b"\n", at)
            line = bytes(buf[at:end + 1]) if end >= 0 else bytes(buf[at:])
            buf[at:at] = line * draw(st.integers(1, 3))
    return bytes(buf)


def _read_any(path: str, fmt: TrajectoryFormat = TrajectoryFormat.AUTO) -> object:
    return load_parts(path, fmt)


# -- random bytes ----------------------------------------------------------------------------
@pytest.mark.parametrize("examples", RUNS)
@pytest.mark.parametrize("fmt", TEXT_FORMATS, ids=lambda f: f.value)
def test_random_bytes_raise_only_toolkit_errors(fmt, examples):
    """Random bytes read as each text format (and auto) raise only toolkit errors."""
    _run(examples, st.binary(max_size=400),
         lambda data: _in_file(data, ".txt", lambda p: _read_any(p, fmt)))


@pytest.mark.parametrize("examples", RUNS)
@pytest.mark.parametrize("suffix", [".bag", ".db3", ".mcap"])
def test_random_bytes_as_a_bag_raise_only_toolkit_errors(suffix, examples):
    """Random bytes in a file named as a ROS bag raise only toolkit errors."""
    _run(examples, st.binary(max_size=400),
         lambda data: _in_file(data, suffix, _read_any))


@pytest.mark.parametrize("examples", RUNS)
def test_random_bytes_as_spec_and_waypoints_raise_only_toolkit_errors(examples):
    """Random bytes as a spec TOML or a waypoint CSV raise only toolkit errors."""
    def prop(data: bytes) -> None:
        _in_file(data, ".toml", load_spec)
        _in_file(data, ".csv", load_waypoints)

    _run(examples, st.binary(max_size=400), prop)


# -- random structures -----------------------------------------------------------------------
JSON_SCALARS = (st.none() | st.booleans() | st.integers() | st.integers(-10**400, 10**400)
                | st.floats(allow_nan=False, allow_infinity=False) | st.text(max_size=8))
def _containers(inner: st.SearchStrategy) -> st.SearchStrategy:
    return st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4)


def _lists(inner: st.SearchStrategy) -> st.SearchStrategy:
    return st.lists(inner, max_size=4)


JSON_VALUES = st.recursive(JSON_SCALARS, _containers, max_leaves=20)
NUMBER_ARRAYS = st.recursive(st.floats(allow_nan=False) | st.integers(-10**400, 10**400),
                             _lists, max_leaves=40)
TRAJECTORY_LIKE = st.fixed_dictionaries(
    {"format": st.just(JSON_FORMAT) | JSON_VALUES, "breaks_s": NUMBER_ARRAYS | JSON_VALUES,
     "coefficients": NUMBER_ARRAYS | JSON_VALUES},
    optional={"joint_names": JSON_VALUES, "metadata": JSON_VALUES, "version": JSON_VALUES})


@pytest.mark.parametrize("examples", RUNS)
def test_random_json_structures_raise_only_toolkit_errors(examples):
    """Random JSON values, and objects shaped like a trajectory with random contents,
    read as a trajectory raise only toolkit errors."""
    def prop(value: object) -> None:
        text = json.dumps(value)
        _only_toolkit_errors(lambda: JointTrajectory.from_json_text(text, "fuzz.json"))

    _run(examples, JSON_VALUES | TRAJECTORY_LIKE, prop)


class Numeral(str):
    """A number written as its digits (a string, so no int conversion limit applies)."""


def _toml_value(value: object) -> str:
    if isinstance(value, Numeral):
        return str.__str__(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") \
            if math.isinf(value) else repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return json.dumps(str(value))


SPEC_KEYS = ["name", "description", "joint_names", "position_min", "position_max",
             "velocity_max", "acceleration_max", "jerk_max", "torque_max",
             "velocity_derating", "payload_kg", "other"]
TOML_SCALARS = (st.booleans() | st.integers(-10**1000, 10**1000) | st.floats()
                | st.text(max_size=6)
                | st.integers(300, 6000).map(lambda n: Numeral("9" * n)))
TOML_VALUES = TOML_SCALARS | st.lists(TOML_SCALARS, max_size=7)
TOLERANCE_KEYS = ["position", "velocity", "acceleration", "jerk", "torque", "waypoint",
                  "relative", "other"]


@st.composite
def toml_specs(draw: st.DrawFn) -> str:
    """A TOML document of spec keys (and a tolerance table) with random values."""
    lines = [f"{key} = {_toml_value(draw(TOML_VALUES))}"
             for key in draw(st.lists(st.sampled_from(SPEC_KEYS), unique=True))]
    if draw(st.booleans()):
        lines.append("[tolerance]")
        lines += [f"{key} = {_toml_value(draw(TOML_VALUES))}"
                  for key in draw(st.lists(st.sampled_from(TOLERANCE_KEYS), unique=True))]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("examples", RUNS)
def test_random_toml_specs_raise_only_toolkit_errors(examples):
    """Spec TOML with random values under the spec's keys raise only toolkit errors."""
    _run(examples, toml_specs(),
         lambda text: _only_toolkit_errors(lambda: spec_from_toml(text, "fuzz.toml")))


CSV_CELLS = st.sampled_from(["0", "1.5", "-2e-3", "1e308", "nan", "inf", "", " ", "x", "\"1\"",
                             "9" * 400, "0x10", "1_0"])


@st.composite
def csv_tables(draw: st.DrawFn) -> str:
    """A CSV of a plausible header and random cells, rows of random width."""
    header = draw(st.sampled_from(["t,q1,q2", "t,q1,qd1,qdd1", "t,q1,q1", "q1,q2", "t",
                                   "t,q1,qd2", "timestamp target_q_0"]))
    rows = draw(st.lists(st.lists(CSV_CELLS, max_size=4), max_size=6))
    return header + "\n" + "\n".join(",".join(r) for r in rows) + "\n"


@pytest.mark.parametrize("examples", RUNS)
def test_random_csv_tables_raise_only_toolkit_errors(examples):
    """CSV text with random cells and widths raises only toolkit errors."""
    _run(examples, csv_tables(),
         lambda text: _only_toolkit_errors(lambda: samples_from_csv_text(text, "fuzz.csv")))


# -- mutated valid files ---------------------------------------------------------------------
@pytest.mark.parametrize("examples", RUNS)
@pytest.mark.parametrize("name", sorted(VALID))
def test_mutated_valid_files_raise_only_toolkit_errors(name, examples):
    """Each valid file with a few random edits reads or raises only toolkit errors."""
    suffix, data = VALID[name]
    if name == "toml":
        action: Callable[[str], object] = load_spec
    elif name == "waypoints":
        action = load_waypoints
    else:
        action = _read_any
    _run(examples, mutated(data), lambda edited: _in_file(edited, suffix, action))


def test_every_valid_file_reads():
    """The unmutated files read without error (so the mutations start from valid input)."""
    for name, (suffix, data) in VALID.items():
        fd, path = tempfile.mkstemp(suffix=suffix)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        try:
            if name == "toml":
                load_spec(path)
            elif name == "waypoints":
                load_waypoints(path)
            else:
                assert load_parts(path), name
        finally:
            os.unlink(path)
