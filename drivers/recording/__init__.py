"""Raw ROS 2 streams to and from files: MCAP recording (``ros2`` profile, bytes as received) and
replay of MCAP files, ROS 2 bag folders and ROS 1 bags, as RawMessages in log-time order (and a
SkippedPart where a damaged part was stepped over)."""

from tracklens.drivers.ros2.topics import RawMessage

from .reader import RecordingError, SkippedPart, read_recording, recording_summary
from .recorder import McapRecorder

__all__ = [
    "McapRecorder",
    "RawMessage",
    "RecordingError",
    "SkippedPart",
    "read_recording",
    "recording_summary",
]
