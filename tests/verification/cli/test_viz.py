"""``ctc viz``: one HTML file with the recording; bad input is one line, exit 2, no file."""

from __future__ import annotations

import pytest

import ur5e
from tests.helpers.meshcat_html import animation_tracks
from tests.helpers.trajectories import table1_quintic
from verification.cli.app import main


def test_ctc_viz_writes_the_html(tmp_path, capsys):
    """``ctc viz`` writes one HTML file with the recording (payload included) and reports it."""
    source = tmp_path / "traj.json"
    table1_quintic().save_json(source)
    out = tmp_path / "anim.html"
    assert main(["viz", str(source), "--out", str(out), "--fps", "25", "--payload", "5"]) == 0
    assert "31 frames at 25 fps" in capsys.readouterr().out
    bodies = {path.rsplit("/", 1)[-1] for path in animation_tracks(out.read_text())}
    assert bodies == {"base_link", *ur5e.LINK_NAMES, "payload"}


@pytest.mark.parametrize("case", ["missing", "not_json", "csv", "bad_fps", "bad_payload",
                                  "no_out_dir"])
def test_ctc_viz_bad_input_is_one_line_exit_2_and_writes_nothing(case, tmp_path, capsys):
    """Bad input exits 2 with one line on stderr and leaves no output file."""
    source = tmp_path / "traj.json"
    table1_quintic().save_json(source)
    out = tmp_path / "anim.html"
    args = {"missing": [str(tmp_path / "absent.json")],
            "not_json": [str(tmp_path / "broken.json")],
            "csv": [str(tmp_path / "traj.csv")],
            "bad_fps": [str(source), "--fps", "0"],
            "bad_payload": [str(source), "--payload", "-2"],
            "no_out_dir": [str(source)]}[case]
    (tmp_path / "broken.json").write_text("{not json")
    table1_quintic().save_csv(tmp_path / "traj.csv", 100.0)
    target = tmp_path / "absent_dir" / "anim.html" if case == "no_out_dir" else out
    try:
        code = main(["viz", *args, "--out", str(target)])
    except SystemExit as exc:  # a usage error (argparse)
        code = int(exc.code)
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert not target.exists()
    assert not [p for p in tmp_path.iterdir() if p.suffix in (".html", ".tmp")]
