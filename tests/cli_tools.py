"""The CLI run to its end in a child process, its output captured (for one still running, read
line by line, see tests.net.tracklens)."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable, Mapping
from pathlib import Path


def run_tracklens(
    *args: str,
    cwd: Path,
    timeout: float = 300,
    text: bool = True,
    env: Mapping[str, str] | None = None,
    preexec_fn: Callable[[], None] | None = None,
) -> subprocess.CompletedProcess:
    """``tracklens *args`` in `cwd` with this interpreter: its exit code, standard output and
    standard error (str, or bytes with ``text=False``); `env` replaces the environment."""
    return subprocess.run(
        [sys.executable, "-m", "tracklens.app.cli", *args],
        cwd=cwd,
        capture_output=True,
        text=text,
        timeout=timeout,
        env=env,
        preexec_fn=preexec_fn,
    )
