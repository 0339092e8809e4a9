"""Tests of campaign records and their JSON-lines file: round trip, a partial last line."""

from __future__ import annotations

import pytest

from ctc.errors import InputFileError
from verification.batch.records import (
    TaskRecord,
    TaskStatus,
    Verdict,
    iter_records,
    repair_tail,
)


def _record(seed: int) -> TaskRecord:
    return TaskRecord(seed, seed, False, "table2", "improved", [[0.0] * 6, [0.1] * 6],
                      TaskStatus.PLANNED, {"campaign_seed": 0}, 1.5, 1.0, 0.01, Verdict.PASS,
                      0.02, "velocity elbow_joint")


def test_record_round_trips_through_json():
    """A record written as a line reads back equal; solve_time_s is the only timing field."""
    import json

    record = _record(4)
    back = TaskRecord.from_dict(json.loads(record.to_json_line()))
    assert back == record
    assert set(record.to_dict()) - set(record.deterministic_fields()) == {"solve_time_s"}


def test_repair_tail_drops_only_a_partial_last_line(tmp_path):
    """A file cut mid-line loses that line and keeps the whole ones; a whole file is kept."""
    path = tmp_path / "c.jsonl"
    lines = [_record(s).to_json_line() for s in range(3)]
    path.write_text("".join(lines))
    assert repair_tail(path) is False and path.read_text() == "".join(lines)
    path.write_text("".join(lines) + lines[0][:17])
    assert repair_tail(path) is True
    assert [r["seed"] for r in iter_records(path)] == [0, 1, 2]
    path.write_text(lines[0][:9])
    assert repair_tail(path) is True and path.read_text() == ""


def test_a_corrupt_line_inside_the_file_names_its_row(tmp_path):
    """A line that is not a record (not at the end) is an error naming the row."""
    path = tmp_path / "c.jsonl"
    path.write_text(_record(0).to_json_line() + "garbage\n" + _record(1).to_json_line())
    with pytest.raises(InputFileError, match="row 2"):
        list(iter_records(path))
