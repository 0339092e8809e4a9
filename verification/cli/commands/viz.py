"""``ctc viz TRAJ.json --out anim.html``: the UR5e animated along a trajectory, in one HTML file.

The file is Drake's Meshcat static HTML with the recording embedded: it opens from disk in a
browser and plays with no server and no network.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from verification.cli.commands._common import payload_kg

HELP = "animate the UR5e along a trajectory into one self-contained Meshcat HTML file"
ORDER = 60


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("trajectory", metavar="TRAJ.json",
                        help="trajectory in ctc's JSON form (as written by ctc plan)")
    parser.add_argument("--out", required=True, metavar="anim.html",
                        help="HTML file to write (written whole or not at all)")
    parser.add_argument("--payload", type=payload_kg, default=0.0, metavar="KG",
                        help="payload at the flange [kg], drawn as a sphere (default 0)")
    parser.add_argument("--fps", type=int, default=60, metavar="N",
                        help="frames per second of the recording (default 60)")
    parser.add_argument("--no-tool-path", action="store_true",
                        help="do not draw the path of tool0 as a line")


def run(args: argparse.Namespace) -> int:
    from ctc.core.trajectory import JointTrajectory
    from ctc.errors import InputFileError
    from verification.viz.meshcat import (
        AnimationSettings,
        make_local_meshcat,
        quiet_drake_log,
        write_animation_html,
    )

    source = Path(args.trajectory)
    if source.suffix.lower() == ".csv":
        raise InputFileError("ctc viz reads a trajectory JSON file (ctc's exact form), "
                             "not CSV samples", path=str(source))
    out = Path(args.out)
    if not out.parent.is_dir():
        raise InputFileError("output directory does not exist", path=str(out))
    trajectory = JointTrajectory.load_json(source)
    settings = AnimationSettings(frames_per_second=args.fps, payload_kg=args.payload,
                                 show_tool_path=not args.no_tool_path)
    with quiet_drake_log():
        meshcat = make_local_meshcat()
        recording = write_animation_html(out, meshcat, trajectory, settings)
    size_mb = out.stat().st_size / 1e6
    print(f"wrote {out} ({size_mb:.1f} MB): {recording.frame_count} frames at "
          f"{recording.frames_per_second} fps over {recording.duration_s:.3f} s")
    return 0


