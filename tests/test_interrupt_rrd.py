"""Ctrl-C or SIGTERM mid-run leaves a complete .rrd (footer written) with every frame processed."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rerun.chunk import RrdReader
from tracklens.blueprints import ball
from tracklens.blueprints.archetypes import RUN_EVENTS

from tests.rrd import Recording

pytestmark = [pytest.mark.slow, pytest.mark.realtime]  # runs interrupted by signals


def wait_until_running(proc: subprocess.Popen) -> None:
    """Until the run says it is running (its first line)."""
    line = proc.stdout.readline()
    assert line.startswith("tracklens: running"), line


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory) -> dict[signal.Signals, tuple[Path, int, str, str]]:
    """A realtime run stopped by each signal a few seconds in, side by side."""
    procs = {}
    for sig in (signal.SIGTERM, signal.SIGINT):
        path = tmp_path_factory.mktemp(sig.name) / "run.rrd"
        cmd = [sys.executable, "-m", "tracklens.app.cli", "run", "--realtime", "--save", str(path)]
        procs[sig] = (
            path,
            subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True),
        )
    out = {}
    try:
        for _, proc in procs.values():
            wait_until_running(proc)
        time.sleep(2.0)
        for sig, (_, proc) in procs.items():
            proc.send_signal(sig)
        for sig, (path, proc) in procs.items():
            stdout, stderr = proc.communicate(timeout=60)
            out[sig] = (path, proc.returncode, stdout, stderr)
    finally:
        for _, proc in procs.values():
            if proc.poll() is None:
                proc.kill()
    return out


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 0), (signal.SIGINT, 130)])
def test_a_signal_mid_run_leaves_a_complete_file(interrupted, sig: signal.Signals, code: int):
    path, returncode, stdout, stderr = interrupted[sig]
    assert returncode == code, stderr
    assert f"stopped by {sig.name}" in stdout
    frames = int(stdout.split(" frames from ")[0].split()[-1])
    assert 0 < frames < 450  # mid-run: exp1 has 450
    assert len(RrdReader(path).store()) > 0  # the footer (manifest) is there
    rec = Recording(path)
    assert rec.frames_with(ball.IMAGE, "EncodedImage:blob") == list(range(frames))
    assert rec.frames_drawn_or_cleared(ball.MASK, "SegmentationImage:buffer") == list(range(frames))
    texts = [t[0] for t in rec.values(RUN_EVENTS, "TextLog:text") if t]
    assert any(t.startswith("health:") for t in texts)  # the run's health summary, one event
    assert texts[-1].startswith(f"rerun sink closed: {frames + 1} items logged, 0 dropped")
