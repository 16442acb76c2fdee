"""What the robot's ROS graph (rmw_zenoh liveliness tokens) tells a run before it starts: the
robot's nodes, the distro its endpoints were built for, and the needed topics nobody publishes."""

from __future__ import annotations

from dataclasses import dataclass

from tracklens.drivers.messages import BALL_CAMERA
from tracklens.drivers.ros2.graph import RobotGraph
from tracklens.drivers.ros2.topics import COMPRESSED_SUFFIX, TopicNames

# what each pipeline cannot run without (TopicNames fields; cameras in either form)
NEEDS = {"ball": ("camera", "odom"), "follow": ("left", "right", "scan")}
CAMERAS = ("camera", "left", "right")
# the camera_ids each pipeline's run takes frames of (the others are not subscribed to)
RUN_CAMERAS = {"ball": (BALL_CAMERA,), "follow": ("left", "right")}


def needed_topics(topics: TopicNames, pipeline: str) -> list[tuple[str, ...]]:
    """For each thing `pipeline` needs, the topics any one of which provides it."""
    out: list[tuple[str, ...]] = []
    for field in NEEDS[pipeline]:
        base = getattr(topics, field)
        out.append((base, f"{base}/{COMPRESSED_SUFFIX}") if field in CAMERAS else (base,))
    return out


@dataclass(frozen=True)
class GraphReport:
    """The distro to speak, where that came from, and what to tell (level, text)."""

    distro: str
    distro_source: str
    events: tuple[tuple[str, str], ...]

    def summary(self, domain_id: int, domain_source: str) -> str:
        return (
            f"rmw_zenoh domain {domain_id} ({domain_source}), distro {self.distro}"
            f" ({self.distro_source})"
        )


def graph_report(
    graph: RobotGraph, configured: str, needed: list[tuple[str, ...]], domain_id: int
) -> GraphReport:
    """Read `graph` against the configured distro ("auto", "humble", "jazzy") and `needed`."""
    seen = graph.distro()
    events: list[tuple[str, str]] = []
    nodes = graph.nodes()
    if nodes:
        events.append(("INFO", f"ROS nodes on domain {domain_id}: {', '.join(nodes)}"))
    else:
        events.append(
            (
                "WARN",
                f"no ROS node on domain {domain_id} (rmw_zenoh liveliness tokens): is"
                " ROS_DOMAIN_ID or [ros] domain_id the robot's?",
            )
        )
    if configured == "auto":
        distro, source = (seen, "the robot's tokens") if seen else ("jazzy", "default")
    else:
        distro, source = configured, "[ros] distro"
        if seen and seen != configured:
            events.append(
                (
                    "WARN",
                    f"[ros] distro is {configured} but the robot's endpoints are {seen}:"
                    " its subscribers will not match our publishers' type hashes",
                )
            )
    if nodes:
        for options in needed:
            if all(not graph.publishers(t) for t in options):
                names = " or ".join("/" + t for t in options)
                events.append(("WARN", f"no publisher of {names} in the robot's graph"))
    return GraphReport(distro, source, tuple(events))
