"""ROS bags through the ``rosbags`` package: ROS 2 bags (a folder with ``metadata.yaml`` and
``.db3`` or ``.mcap`` storage, or one such storage file) and ROS 1 ``.bag`` files.

One topic is read (``ReadOptions.topic``; when not given, the bag's only topic of a
supported type):

- ``sensor_msgs/msg/JointState``: one recorded stream, timed by the header stamps
  (integer nanoseconds from the first), velocities when every message has them;
- ``trajectory_msgs/msg/JointTrajectory``: one trajectory per message, each verified on
  its own and named by its number on the topic, its header stamp and the time the bag
  recorded it.

Bags that carry no message definitions (older ``.db3`` files) are read with the message
types of the latest ROS 2 release (both types have kept their fields since ROS 2 began).
"""

from __future__ import annotations

from pathlib import Path

from ctc.errors import InputFileError
from verification.inputs.parts import DEFAULT_READ_OPTIONS, ReadOptions, TrajectoryPart
from verification.inputs.ros_messages import (
    JOINT_STATE,
    JOINT_TRAJECTORY,
    SUPPORTED_TYPES,
    TrajectoryPoint,
    joint_state_samples,
    stamp_ns,
    stamp_text,
    trajectory_message_samples,
)

STORAGE_SUFFIXES = (".bag", ".db3", ".mcap")


def recognises_path(path: Path) -> bool:
    """A ROS 2 bag folder (with ``metadata.yaml``) or a ``.bag``/``.db3``/``.mcap`` file."""
    if path.is_dir():
        return (path / "metadata.yaml").is_file()
    return path.suffix.lower() in STORAGE_SUFFIXES


def recognises_text(text: str) -> bool:
    """Bags are recognised by their path only."""
    return False


def read_rosbag(path: str | Path, options: ReadOptions = DEFAULT_READ_OPTIONS,
                ) -> tuple[TrajectoryPart, ...]:
    """The trajectories on one topic of a bag (see the module docstring)."""
    import struct

    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.rosbag1 import ReaderError as Rosbag1ReaderError
    from rosbags.rosbag2 import ReaderError as Rosbag2ReaderError
    from rosbags.typesys import Stores, get_typestore

    p = Path(path)
    source = str(path)
    _check_bag_path(p, source)
    try:
        with AnyReader([p], default_typestore=get_typestore(Stores.LATEST)) as reader:
            topic, connections = _topic_connections(reader, options.topic, source)
            msgtype = connections[0].msgtype
            raw = [(stamp, data) for _, stamp, data in reader.messages(connections)]
            if not raw:
                raise InputFileError(f"topic {topic} has no messages", path=source)
            messages = [(stamp, reader.deserialize(data, msgtype)) for stamp, data in raw]
    except (AnyReaderError, Rosbag1ReaderError, Rosbag2ReaderError, OSError, ValueError,
            KeyError, IndexError, AssertionError, struct.error) as exc:  # a damaged bag
        raise InputFileError(f"cannot read as a ROS bag ({type(exc).__name__}: "
                             f"{str(exc)[:200]})", path=source) from exc
    if msgtype == JOINT_STATE:
        return (_joint_state_part(messages, topic, source, options),)
    return tuple(_trajectory_part(message, recorded, k, len(messages), topic, source, options)
                 for k, (recorded, message) in enumerate(messages))


def _check_bag_path(path: Path, source: str) -> None:
    if not path.exists():
        raise InputFileError("file not found", path=source)
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise InputFileError("is a folder without metadata.yaml: not a ROS 2 bag", path=source)
    if not path.is_dir() and path.suffix.lower() not in STORAGE_SUFFIXES:
        raise InputFileError(f"not a ROS bag: expected a ROS 2 bag folder or a file ending "
                             f"in {', '.join(STORAGE_SUFFIXES)}", path=source)


def _topic_list(reader) -> str:
    return ", ".join(f"{name} ({info.msgtype})" for name, info in sorted(reader.topics.items()))


def _topic_connections(reader, topic: str | None, source: str) -> tuple[str, list]:
    """The topic to read and its connections; errors list the bag's topics."""
    topics = reader.topics
    if not topics:
        raise InputFileError("the bag has no topics", path=source)
    if topic is None:
        supported = [name for name, info in topics.items() if info.msgtype in SUPPORTED_TYPES]
        if len(supported) != 1:
            raise InputFileError(
                f"give --topic: the bag has {len(supported)} topics of a supported type "
                f"({' or '.join(SUPPORTED_TYPES)}); its topics: {_topic_list(reader)}",
                path=source)
        topic = supported[0]
    if topic not in topics:
        raise InputFileError(f"no topic {topic!r} in the bag; its topics: "
                             f"{_topic_list(reader)}", path=source)
    msgtype = topics[topic].msgtype
    if msgtype not in SUPPORTED_TYPES:
        raise InputFileError(f"topic {topic} carries {msgtype}, not a "
                             f"{' or a '.join(SUPPORTED_TYPES)}", path=source)
    return topic, [c for c in reader.connections if c.topic == topic]


def _header_ns(message, source: str, where: str) -> int:
    stamp = message.header.stamp
    return stamp_ns(int(stamp.sec), int(stamp.nanosec), source, f"{where}header.stamp.")


def _joint_state_part(messages: list, topic: str, source: str,
                      options: ReadOptions) -> TrajectoryPart:
    where = f"topic {topic}: "
    stamps = [_header_ns(m, source, f"{where}message {k + 1}: ")
              for k, (_, m) in enumerate(messages)]
    samples, notes = joint_state_samples(
        stamps, [list(m.name) for _, m in messages], [m.position for _, m in messages],
        [m.velocity for _, m in messages], options.joint_order, source, where)
    return TrajectoryPart(samples, "", {"topic": topic, "message_type": JOINT_STATE,
                                        "messages": len(messages),
                                        "first_stamp_ns": stamps[0]}, notes)


def _trajectory_part(message, recorded_ns: int, index: int, count: int, topic: str,
                     source: str, options: ReadOptions) -> TrajectoryPart:
    where = f"topic {topic}, message {index + 1}: "
    points = [TrajectoryPoint(p.positions, p.velocities, p.accelerations,
                              stamp_ns(int(p.time_from_start.sec),
                                       int(p.time_from_start.nanosec), source,
                                       f"{where}points[{k}].time_from_start."))
              for k, p in enumerate(message.points)]
    samples, notes = trajectory_message_samples(list(message.joint_names), points,
                                                options.joint_order, source, where)
    header = _header_ns(message, source, where)
    label = (f"message {index + 1} of {count} on {topic} (header stamp {stamp_text(header)} s, "
             f"recorded at {stamp_text(recorded_ns)} s)")
    return TrajectoryPart(samples, label, {"topic": topic, "message_type": JOINT_TRAJECTORY,
                                           "message_number": index + 1,
                                           "header_stamp_ns": header,
                                           "recorded_ns": int(recorded_ns)}, notes)
