"""Loopback helpers: a free zenoh endpoint, waiting for a condition, the CLI as a child process."""

from __future__ import annotations

import select
import socket
import subprocess
import sys
import time
from pathlib import Path


def free_endpoint() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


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
