"""The RTDE reader's fast path (numpy's C parser) against its careful path (every row split
in Python): the same samples, or the same error, on seeded random logs with irregular
cells, separators and lines."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.errors import InputFileError
from tests.helpers.rtde_fixture import write_rtde_log
from verification.inputs import readers
from verification.inputs.readers import RtdeSignal, rtde_from_text

# Cells that Python's float() and numpy's parser may read differently, or not at all.
ODD_CELLS = ("1_0", "0x10", "1e", "+.5", "-0", "1e400", "nan", "inf", "", " 1.5", "1.5 ",
             "1,5", '"1.5"', "#1", "\u0661", "1.5d3", "Infinity", "5.", ".5e-3", "\t2",
             "1.5\x00", "\x012", "1.5\x7f")
# Separators and line breaks that split a line otherwise in str.split, csv and numpy.
ODD_SEPARATORS = ("  ", "\t", " \t", "\x0c", "\r", "\u2028", "\xa0")


def smooth_motion(t: np.ndarray, order: int) -> np.ndarray:
    """q_i = 0.2 (i+1) sin(t) (and its derivatives) on every joint."""
    funcs = (np.sin, np.cos, lambda x: -np.sin(x))
    return 0.2 * np.arange(1, 7)[None, :] * funcs[order](t)[:, None]


def outcome(text: str, signal: RtdeSignal) -> tuple[str, object]:
    """The samples' arrays, or the error's message."""
    try:
        s = rtde_from_text(text, "log.csv", signal)
    except InputFileError as exc:
        return "error", str(exc)
    return "samples", (s.time_s, s.position_rad, s.velocity_rad_s, s.acceleration_rad_s2)


def careful_outcome(text: str, signal: RtdeSignal, monkeypatch) -> tuple[str, object]:
    """The same read with the fast path turned off."""
    with monkeypatch.context() as patch:
        patch.setattr(readers, "_plain_table", lambda *args: None)
        return outcome(text, signal)


def assert_same(a: tuple[str, object], b: tuple[str, object]) -> None:
    assert a[0] == b[0], (a, b)
    if a[0] == "error":
        assert a[1] == b[1]
        return
    for x, y in zip(a[1], b[1]):  # type: ignore[arg-type]
        np.testing.assert_array_equal(x, y)


def mutate(text: str, rng: np.random.Generator) -> str:
    """One to three random edits: an odd cell, an odd separator, a blank or ragged line."""
    lines = text.split("\n")
    for _ in range(int(rng.integers(1, 4))):
        row = int(rng.integers(1, len(lines) - 1))
        kind = int(rng.integers(4))
        cells = lines[row].split(" " if " " in lines[row] else ",")
        if kind == 0:
            cells[int(rng.integers(len(cells)))] = str(rng.choice(ODD_CELLS))
            lines[row] = (" " if " " in lines[row] else ",").join(cells)
        elif kind == 1:
            at = int(rng.integers(len(cells) - 1))
            sep = " " if " " in lines[row] else ","
            lines[row] = sep.join(cells[:at + 1]) + str(rng.choice(ODD_SEPARATORS)) \
                + sep.join(cells[at + 1:])
        elif kind == 2:
            lines.insert(row, str(rng.choice(["", " ", "\t"])))
        else:
            lines[row] = lines[row].rsplit(" " if " " in lines[row] else ",", 1)[0]
    return "\n".join(lines)


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> dict[str, str]:
    folder = tmp_path_factory.mktemp("rtde")
    texts = {}
    for name, delimiter in (("spaces", " "), ("commas", ",")):
        path = folder / f"{name}.csv"
        write_rtde_log(path, smooth_motion, 0.1, still_s=0.01, delimiter=delimiter)
        texts[name] = path.read_text()
    return texts


@pytest.mark.parametrize("name", ["spaces", "commas"])
@pytest.mark.parametrize("signal", list(RtdeSignal))
def test_fast_path_reads_a_plain_log_as_the_careful_path(logs, name, signal, monkeypatch):
    """On a log as UR's recorder writes it the fast path runs and gives the same samples."""
    text = logs[name]
    lines = text.splitlines()
    assert readers._plain_table(lines[1:], name == "commas", len(lines[0].split(
        "," if name == "commas" else None)), [0, 1]) is not None
    assert_same(outcome(text, signal), careful_outcome(text, signal, monkeypatch))


@pytest.mark.parametrize("seed", range(40))
def test_fast_path_matches_careful_path_on_irregular_logs(logs, seed, monkeypatch):
    """Seeded random edits (odd cells, separators, blank and ragged lines): the same samples
    or the same error, with or without the fast path."""
    rng = np.random.default_rng(seed)
    text = mutate(logs[str(rng.choice(["spaces", "commas"]))], rng)
    signal = RtdeSignal.TARGET if seed % 2 == 0 else RtdeSignal.ACTUAL
    assert_same(outcome(text, signal), careful_outcome(text, signal, monkeypatch))
