"""The formats users exchange trajectories in, as one hook for the readers: ROS 2 messages
as YAML (:mod:`~verification.inputs.ros_yaml`), ROS bags (:mod:`~verification.inputs.rosbag`)
and URScript servo programs (:mod:`~verification.inputs.urscript`).

Each says how ``--format auto`` recognises it, first by the path alone (a bag is a folder
or a binary file: nothing is read), then by the text already read, and which function
reads a file into its trajectories (:class:`~verification.inputs.parts.TrajectoryPart`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from verification.inputs import ros_yaml, rosbag, urscript
from verification.inputs.parts import ReadOptions, TrajectoryPart


@dataclass(frozen=True)
class ExchangeFormat:
    """One format: its ``TrajectoryFormat`` value, its recognisers, its reader, for a text
    format its parser of text already read (None for a bag, read by path), and the file
    suffixes a directory search picks up (lower case, with the dot)."""

    name: str
    recognises_path: Callable[[Path], bool]
    recognises_text: Callable[[str], bool]
    read: Callable[[str | Path, ReadOptions], tuple[TrajectoryPart, ...]]
    parse: Callable[[str, str, ReadOptions], tuple[TrajectoryPart, ...]] | None = None
    suffixes: tuple[str, ...] = ()


EXCHANGE_FORMATS = (
    ExchangeFormat("rosbag", rosbag.recognises_path, rosbag.recognises_text,
                   rosbag.read_rosbag, suffixes=rosbag.STORAGE_SUFFIXES),
    ExchangeFormat("ros-yaml", ros_yaml.recognises_path, ros_yaml.recognises_text,
                   ros_yaml.read_ros_yaml, parse=ros_yaml.parse_ros_yaml,
                   suffixes=(".yaml", ".yml")),
    ExchangeFormat("urscript", urscript.recognises_path, urscript.recognises_text,
                   urscript.read_urscript, parse=urscript.parse_urscript,
                   suffixes=urscript.SCRIPT_SUFFIXES),
)


def exchange_format(name: str) -> ExchangeFormat | None:
    """The exchange format called ``name`` (None: one of the readers' own formats)."""
    return next((f for f in EXCHANGE_FORMATS if f.name == name), None)


def recognised_by_path(path: str | Path) -> str | None:
    """The name of the format ``path`` is by its name or kind alone, or None."""
    p = Path(path)
    return next((f.name for f in EXCHANGE_FORMATS if f.recognises_path(p)), None)


# How much of a text the recognisers look at: every format shows its kind in its first
# lines, and a 2,000,000-row CSV must not be split into lines just to learn it is no YAML.
RECOGNITION_PREFIX_CHARS = 65_536


def recognised_by_text(text: str) -> str | None:
    """The name of the format ``text`` is (judged by its first 64 KiB), or None."""
    head = text[:RECOGNITION_PREFIX_CHARS]
    return next((f.name for f in EXCHANGE_FORMATS if f.recognises_text(head)), None)


def exchange_suffixes() -> tuple[str, ...]:
    """Every exchange format's file suffixes (a bag folder is found by its metadata.yaml)."""
    return tuple(suffix for f in EXCHANGE_FORMATS for suffix in f.suffixes)
