"""Rerun's own habits: `--stdout` / `--save -` for `| rerun -`, `--connect` with no URL, and
`--headless`; options that do not apply are errors or one-line warnings."""

from __future__ import annotations

from pathlib import Path

import pytest
from tracklens.app.cli import run_options
from tracklens.app.errors import UserError
from tracklens.app.options import DEFAULT_VIEWER_URL, RunOptions, check_options
from tracklens.app.parser import build_parser
from tracklens.blueprints import ball

from tests.cli_tools import run_tracklens
from tests.rrd import Recording

pytestmark = pytest.mark.realtime  # against the wall clock: run alone (make test)


@pytest.mark.slow
@pytest.mark.parametrize("how", [["--stdout"], ["--save", "-"]])
def test_the_recording_goes_to_standard_output(tmp_path: Path, how: list[str]) -> None:
    done = run_tracklens("run", "--frames", "5", *how, cwd=tmp_path, text=False)
    assert done.returncode == 0, done.stderr.decode()
    assert done.stdout[:4] == b"RRF2"  # nothing but the recording on stdout
    report = done.stderr.decode()
    assert "5 frames from sim:exp1" in report and "health: no faults" in report
    assert not (tmp_path / "-").exists() and not (tmp_path / "tracklens.rrd").exists()
    (tmp_path / "piped.rrd").write_bytes(done.stdout)
    rec = Recording(tmp_path / "piped.rrd")
    assert rec.frames_with(ball.IMAGE, "EncodedImage:blob") == list(range(5))
    assert len(Recording(tmp_path / "piped.rrd", blueprint=True).chunks) > 0  # the layout too


def parse(*argv: str) -> RunOptions:
    return run_options(build_parser().parse_args(["run", *argv]))


def test_connect_with_no_url_is_the_local_viewer() -> None:
    assert parse("--connect").outputs.connect == (DEFAULT_VIEWER_URL,)
    url = "rerun+http://127.0.0.1:9999/proxy"
    assert parse("--connect", "--connect", url).outputs.connect == (DEFAULT_VIEWER_URL, url)


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--headless", "--spawn"], "--headless and --spawn"),
        (["--stdout", "--no-rerun"], "--stdout and --no-rerun"),
        (["--save", "-", "--no-rerun"], "--stdout and --no-rerun"),
        (["--stdout", "--save", "x.rrd"], "--save x.rrd"),
        (["--source", "sim:exp2", "--scenario", "exp1"], "name two scenarios"),
    ],
)
def test_options_that_contradict_are_errors(argv: list[str], words: str) -> None:
    with pytest.raises(UserError, match=words):
        check_options(parse(*argv))


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--pipeline", "follow", "--ball-hue", "40"], "--ball-hue is for the ball simulator"),
        (["--source", "video:v.mp4", "--light", "0.5"], "--light is for the ball simulator"),
        (["--source", "mcap:r.mcap", "--seed", "3"], "--seed is for the simulator"),
        (["--source", "video:v.mp4", "--scenario", "exp2"], "--scenario is for the simulator"),
        (["--camera-config", "cam.toml"], "renders with its own camera"),
        (["--bind", "0.0.0.0"], "--bind 0.0.0.0 is for --serve or --spawn"),
        (["--video", "h264", "--no-rerun"], "nothing is logged"),
        (["--team-out", "t.csv"], "--team-out t.csv is for --team"),
        (["--source", "zenoh", "--realtime"], "is live already"),
    ],
)
def test_an_ignored_option_is_a_warning(argv: list[str], words: str) -> None:
    warnings = check_options(parse(*argv))
    assert len(warnings) == 1 and words in warnings[0]


def test_options_that_apply_say_nothing() -> None:
    assert check_options(parse("--ball-hue", "40", "--serve", "--bind", "127.0.0.1")) == []
    assert check_options(parse("--pipeline", "both", "--light", "0.5")) == []
    assert check_options(parse("--scenario", "exp2")) == []
    follow = parse("--pipeline", "follow", "--source", "zenoh", "--scenario", "obstacles")
    assert check_options(follow) == []  # the follower takes its target's colour from it


@pytest.mark.slow
def test_the_run_prints_each_warning_on_one_line(tmp_path: Path) -> None:
    done = run_tracklens(
        "run", "--frames", "2", "--no-rerun", "--bind", "0.0.0.0", cwd=tmp_path, text=False
    )
    assert done.returncode == 0, done.stderr.decode()
    lines = done.stderr.decode().splitlines()
    assert lines == [
        "tracklens: warning: --bind 0.0.0.0 is for --serve or --spawn; ignored without them"
    ]


@pytest.mark.slow
def test_with_stdout_a_csv_that_cannot_be_written_is_an_error_before_the_run(
    tmp_path: Path,
) -> None:
    missing = tmp_path / "no-such-folder" / "t.csv"
    argv = ["run", "--frames", "2", "--stdout", "--tracks-out", str(missing)]
    done = run_tracklens(*argv, cwd=tmp_path, text=False)
    assert done.returncode == 2
    assert b"--tracks-out" in done.stderr and b"does not exist" in done.stderr
    assert done.stdout == b""  # nothing started: no recording was written
