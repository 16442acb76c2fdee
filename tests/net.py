"""Loopback helpers: a free port or zenoh endpoint, waiting for a condition, the CLI as a child
process read line by line, an attacker's zenoh client, and killing what is left."""

from __future__ import annotations

import select
import socket
import subprocess
import sys
import time
from pathlib import Path


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def free_endpoint() -> str:
    return f"tcp/127.0.0.1:{free_port()}"


def wait_for(condition, timeout_s: float = 5.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.02)
    return condition()


def tracklens(*args: str, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "tracklens.app.cli", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for_line(
    process: subprocess.Popen, text: str, timeout_s: float = 60.0, stream: str = "stderr"
) -> str:
    """Read the child's standard error (or `stream`) until a line holds `text` (it exited, or
    took too long: an AssertionError with what it said). The lines read are gone from the pipe."""
    pipe = getattr(process, stream)
    end, seen = time.monotonic() + timeout_s, []
    while time.monotonic() < end:
        ready, _, _ = select.select([pipe], [], [], end - time.monotonic())
        if not ready:
            break
        line = pipe.readline()
        if not line:
            raise AssertionError(f"exited ({process.wait()}) before '{text}': {''.join(seen)}")
        seen.append(line)
        if text in line:
            return line
    raise AssertionError(f"no '{text}' within {timeout_s} s: {''.join(seen)}")


def connect_attacker(endpoint: str):
    """An attacker's zenoh client on the robot's router, once the router listens."""
    from tracklens.drivers.ros2.keys import KeyStyle
    from tracklens.drivers.zenoh_link import ZenohLink, ZenohLinkError, session_config

    deadline = time.monotonic() + 30
    while True:
        try:
            config = session_config(mode="client", connect=[endpoint])
            return ZenohLink.open(config, KeyStyle("bridge"), "attacker")
        except ZenohLinkError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)


def kill_and_reap(*processes: subprocess.Popen) -> None:
    """Kill each child still running, then wait for every one."""
    for process in processes:
        if process.poll() is None:
            process.kill()
        process.wait()
