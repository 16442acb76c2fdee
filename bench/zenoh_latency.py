"""Sample-in to command-out over zenoh on loopback, with a tracker in its own process.

This script plays the robot: 640x480 JPEG frames at 30 Hz, odometry at 33 Hz and laser scans at
10 Hz, each stamped with the wall clock when it is published, for `--seconds` (60 by default).
`tracklens run --source zenoh` runs as a child process. Each velocity command it sends carries
the stamp of the frame that caused it (in the rmw_zenoh-style attachment), so the latency is the
time from a frame's publication to its command's arrival here. Printed: p50, p99 and max latency,
frames published and commanded, the tracker's own drop counts, and its memory at start and end.

    python -m bench.zenoh_latency [--seconds 60] [--save run.rrd]
"""

from __future__ import annotations

import argparse
import dataclasses
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from tracklens.drivers.messages import CameraFrame, LaserScan, Odometry
from tracklens.drivers.ros2.keys import KeyStyle
from tracklens.drivers.ros2.topics import RawMessage, Ros2Codec
from tracklens.drivers.sim import BallSimulator
from tracklens.drivers.zenoh_link import ZenohLink, session_config


def restamped(raw: RawMessage, stamp_ns: int) -> RawMessage:
    """The same CDR bytes with the header's stamp replaced (little-endian CDR: a 4-byte
    encapsulation header, then the Header's sec and nanosec), so no JPEG is encoded while timed."""
    data = bytearray(raw.data)
    struct.pack_into("<iI", data, 4, *divmod(stamp_ns, 1_000_000_000))
    return dataclasses.replace(raw, stamp_ns=stamp_ns, data=bytes(data))


def rss_mib(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def free_endpoint() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--save", help="let the tracker also write this .rrd (default: no Rerun)")
    args = parser.parse_args()

    codec = Ros2Codec()
    frames = [m for m in BallSimulator("exp1").stream(duration_s=4.0) if isinstance(m, CameraFrame)]
    encoded = [codec.encode(f)[0] for f in frames]  # the robot's JPEG encoding is not timed
    scan = LaserScan(0, -2.0, 0.01, np.full(400, 5.0), 30.0)

    endpoint = free_endpoint()
    link = ZenohLink.open(session_config(mode="router", listen=[endpoint]), KeyStyle(), "bench")
    latencies_ms: list[float] = []

    def on_command(raw: RawMessage) -> None:
        latencies_ms.append((time.time_ns() - raw.stamp_ns) / 1e6)

    link.subscribe(codec.publications(), on_command)
    link.announce("robot")
    outputs = ["--save", args.save] if args.save else ["--no-rerun"]
    command = [sys.executable, "-m", "tracklens.app.cli", "run", "--source", "zenoh"]
    command += ["--zenoh-connect", endpoint]
    tracker = subprocess.Popen(
        [*command, *outputs],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(2.0)  # the tracker starts and subscribes
    rss_start = rss_mib(tracker.pid)
    start = time.monotonic()
    rss_series: list[float] = []
    periods = {"frame": 1 / 30, "odometry": 1 / 33, "laser": 1 / 10}
    due = dict.fromkeys(periods, start)
    published = dict.fromkeys(periods, 0)
    while (now := time.monotonic()) - start < args.seconds:
        kind = min(due, key=due.get)
        if due[kind] > now:
            time.sleep(due[kind] - now)
        stamp = time.time_ns()
        if kind == "frame":
            raw = encoded[published["frame"] % len(encoded)]
            link.publish(restamped(raw, stamp))
        elif kind == "odometry":
            (raw,) = codec.encode(Odometry(stamp, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
            link.publish(raw)
        else:
            (raw,) = codec.encode(dataclasses.replace(scan, stamp_ns=stamp))
            link.publish(raw)
        published[kind] += 1
        due[kind] += periods[kind]
        if kind == "laser" and published["laser"] % 50 == 0:  # every 5 s
            rss_series.append(rss_mib(tracker.pid))
    time.sleep(0.5)
    rss_end = rss_mib(tracker.pid)
    tracker.terminate()
    out, err = tracker.communicate(timeout=30)
    link.close()

    lat = np.array(latencies_ms)
    print(f"published over {args.seconds:.0f} s: {published}")
    print(f"commands received: {len(lat)} ({len(lat) / max(published['frame'], 1):.1%} of frames)")
    if len(lat):
        p50, p99 = np.percentile(lat, [50, 99])
        print(
            f"frame -> command latency: p50 {p50:.2f} ms, p99 {p99:.2f} ms, max {lat.max():.2f} ms"
        )
    warm = rss_series[0] if rss_series else rss_start
    print(
        f"tracker RSS: {rss_start:.0f} MiB before the first frame, {warm:.0f} MiB after 5 s,"
        f" {rss_end:.0f} MiB at the end ({(rss_end - warm) / warm:+.1%} since 5 s)"
    )
    print("tracker RSS every 5 s (MiB): " + " ".join(f"{r:.0f}" for r in rss_series))
    for line in out.splitlines():
        if "heard" in line or "frames from" in line:
            print(f"tracker: {line.removeprefix('tracklens: ')}")
    if tracker.returncode not in (0, -15):
        print(err, file=sys.stderr)


if __name__ == "__main__":
    main()
