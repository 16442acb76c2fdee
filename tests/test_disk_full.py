"""The disk fills up while saving (a CSV, a .rrd, an MCAP): the run goes on, the error is told
and counted, and what was written before stays readable. A full disk is /dev/full, or a
file-size limit (RLIMIT_FSIZE, with SIGXFSZ ignored so a write fails with EFBIG instead)."""

from __future__ import annotations

import csv
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from tracklens.app import health as h
from tracklens.app.health import Health
from tracklens.app.outputs.tracks_csv import COLUMNS, TracksWriter
from tracklens.app.runs.session import disk_reporter
from tracklens.drivers.recording import RecordingError, read_recording

from tests.ball_runs import Port, ball_run
from tests.cli_tools import run_tracklens
from tests.rrd import Recording

pytestmark = pytest.mark.slow  # runs against a full disk

DEV_FULL = Path("/dev/full")


@pytest.mark.skipif(not DEV_FULL.exists(), reason="no /dev/full")
def test_a_csv_on_a_full_disk_is_told_once_and_the_run_goes_on(capsys):
    port = Port()
    run, sim = ball_run(port)
    health = run.health
    run.tracks = TracksWriter(DEV_FULL, disk_reporter(health, DEV_FULL))
    for message in sim.stream(duration_s=1.0):
        run.handle(message)
    run.finish()
    run.tracks.close()
    assert run.summary.frames == 30
    assert health.fault_count(str(DEV_FULL), h.DISK_ERROR) == 1
    assert run.tracks.rows_lost == 31  # the header and every row
    err = capsys.readouterr().err
    assert err.count("disk error on /dev/full") == 1 and "No space left on device" in err


def limited(limit_bytes: int):
    def preexec() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # inherited through exec
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    return preexec


def tracklens(
    *args: str, cwd: Path, limit_bytes: int, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess:
    """The CLI under a file-size limit of `limit_bytes`; `env` is added to the environment."""
    return run_tracklens(
        *args,
        cwd=cwd,
        timeout=120,
        preexec_fn=limited(limit_bytes),
        env=None if env is None else {**os.environ, **env},
    )


def test_a_run_whose_csv_hits_a_size_limit_goes_on_and_the_csv_stays_readable(tmp_path):
    limit = 12_000
    run = tracklens(
        *("run", "--frames", "90", "--tracks-out", "t.csv", "--no-rerun"),
        cwd=tmp_path,
        limit_bytes=limit,
    )
    assert run.returncode == 0, run.stderr
    assert "90 frames from sim:exp1" in run.stdout
    assert "disk error on t.csv: File too large; the run goes on" in run.stderr
    assert "1 x disk error on t.csv" in run.stdout
    lost = int(run.stdout.split(" x CSV rows lost")[0].rsplit(" ", 1)[-1])
    with (tmp_path / "t.csv").open(newline="") as f:
        rows = list(csv.reader(f))
    assert (tmp_path / "t.csv").stat().st_size <= limit
    assert rows[0] == list(COLUMNS)
    assert all(len(r) == len(COLUMNS) for r in rows)  # no row cut in half
    assert [int(r[0]) for r in rows[1:]] == list(range(len(rows) - 1))
    assert len(rows) - 1 + lost == 90


def test_a_run_whose_rrd_hits_a_size_limit_ends_and_what_it_holds_can_be_kept(tmp_path):
    # paced like a live run, in rerun batches of at most 100 kB (what is in the batch cut by
    # the limit is lost: rerun's default batches reach 1 MiB when logging runs ahead)
    run = tracklens(
        *("run", "--frames", "60", "--realtime", "--save", "r.rrd"),
        cwd=tmp_path,
        limit_bytes=1_000_000,
        env={"RERUN_FLUSH_NUM_BYTES": "100000"},
    )
    assert run.returncode == 0, run.stderr
    assert "60 frames from sim:exp1" in run.stdout
    assert "1 x disk error on r.rrd" in run.stdout  # its sink could not finish
    kept = tmp_path / "kept.rrd"
    merge = [str(Path(sys.executable).with_name("rerun")), "rrd", "merge", "--continue-on-error"]
    subprocess.run([*merge, "-o", str(kept), "r.rrd"], cwd=tmp_path, check=True, timeout=60,
                   capture_output=True)  # fmt: skip
    frames = Recording(kept).frames_with("ball/camera/image", "EncodedImage:blob")
    assert frames == list(range(len(frames))) and 10 <= len(frames) < 60


def test_a_recording_that_hits_a_size_limit_keeps_a_readable_prefix(tmp_path):
    out = tracklens(
        *("record", "--source", "sim:exp1", "--duration", "2", "--out", "r.mcap"),
        cwd=tmp_path,
        limit_bytes=600_000,
    )
    assert out.returncode == 0, out.stderr
    assert "disk error: " in out.stderr and "recording stopped" in out.stderr
    assert "disk error on r.mcap" in out.stdout and "messages not recorded" in out.stdout
    readable = []
    with pytest.raises(RecordingError, match="truncated or damaged MCAP"):
        readable.extend(read_recording(tmp_path / "r.mcap"))
    frames = [m for m in readable if m.topic == "/camera/image_raw/compressed"]
    assert len(frames) >= 10 and any(m.topic == "/odom" for m in readable)


def test_health_counts_a_disk_error_once_per_output():
    health = Health()
    report = disk_reporter(health, Path("a.csv"))
    report(OSError(28, "No space left on device"))
    assert health.lines() == ["1 x disk error on a.csv"]
