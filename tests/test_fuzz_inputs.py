"""Fuzzing what a run reads from outside (hypothesis): config files, SCIP replies, a cut MCAP,
and the input checks. Each either gives a result or its own clear error, never another one."""

from __future__ import annotations

import contextlib
import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tracklens.app.config import (
    ConfigError,
    WorldConfig,
    load_follow_config,
    load_pipeline_config,
    load_ros_config,
    load_world,
)
from tracklens.app.health import TIME_REBASED, Health
from tracklens.app.sources.checks import InputChecks, check_stream
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.app.sources.live import LinkEvent
from tracklens.drivers.messages import CameraFrame, LaserScan, Odometry
from tracklens.drivers.recording import McapRecorder, RecordingError, read_recording
from tracklens.drivers.ros2.topics import RawMessage
from tracklens.drivers.serial.scip import (
    ScipError,
    UrgParameters,
    parse_response,
    scan_from_response,
)
from tracklens.drivers.sim import DEFAULT_CAMERA
from tracklens.pipelines.ball.pipeline import BallPipeline

FUZZ = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)

# -- config files --------------------------------------------------------------------------------

TABLES = [
    "ball", "ball.exposure", "ball.acd", "ball.odm", "ball.tracker", "follow", "follow.grow",
    "follow.motion", "follow.pantilt", "follow.laser", "follow.steering", "ros", "ros.topics",
    "camera", "background", "bogus",
]  # fmt: skip
KEYS = [
    "acd_period_frames", "max_missed_frames", "bright_level", "quantile", "max_gain", "mode",
    "window", "step", "scale", "gate_nis", "accel_sigma", "pixel_sigma", "known_hue_deg",
    "known_intensity", "safety_m", "key_style",
    "namespace", "domain_id", "odom", "compressed", "width", "height", "fx", "fy", "cx", "cy",
    "mount_height_m", "pitch_deg", "colors", "radius_m", "bogus",
]  # fmt: skip
VALUES = st.sampled_from(
    [
        "0", "1", "-3", "7", "640", "2.5", "-0.1", "1e9", "nan", "inf", "true", "false", '""',
        '"default"', '"literal"', '"rmw_zenoh"', '"green"', '"/odom"', "[]", "[1, 2]",
        "[310.0, 340.0]", '["green", "white"]', "{ a = 1 }",
    ]
)  # fmt: skip
TOML = st.lists(
    st.tuples(st.sampled_from(TABLES), st.lists(st.tuples(st.sampled_from(KEYS), VALUES))),
    max_size=4,
).map(
    lambda tables: "".join(
        f"[{table}]\n" + "".join(f"{k} = {v}\n" for k, v in dict(pairs).items())
        for table, pairs in dict(tables).items()
    )
)
WORLD = WorldConfig(pinhole_from_sim(DEFAULT_CAMERA))
BLANK = np.zeros((WORLD.camera.height, WORLD.camera.width, 3), np.uint8)


def load_all(path: Path) -> None:
    """Every loader gives a config or a ConfigError naming the file; a ball config that loads
    runs a frame (what its stages check at use was checked before)."""
    for load in (
        lambda: BallPipeline(load_pipeline_config(path, WORLD), WORLD.camera).on_frame(0, BLANK),
        lambda: load_follow_config(path, {}),
        lambda: load_ros_config(path),
        lambda: load_world(path),
    ):
        try:
            load()
        except ConfigError as e:
            assert str(path) in str(e)


@pytest.mark.slow
@FUZZ
@given(text=TOML)
def test_fuzz_config_tables_load_or_name_the_file_and_key(tmp_path_factory, text: str) -> None:
    path = tmp_path_factory.mktemp("config") / "fuzz.toml"
    path.write_text(text)
    load_all(path)


@FUZZ
@given(data=st.binary(max_size=200))
def test_fuzz_config_bytes_are_a_config_error_or_a_config(tmp_path_factory, data: bytes) -> None:
    path = tmp_path_factory.mktemp("config") / "bytes.toml"
    path.write_bytes(data)
    load_all(path)


# -- SCIP replies -------------------------------------------------------------------------------

PARAMS = UrgParameters(0, 768, 1024, 384, 20, 5600, 600)
SCIP_LINE = st.one_of(
    st.binary(max_size=70),
    st.text(alphabet=[chr(c) for c in range(0x30, 0x70)], max_size=66).map(str.encode),
)  # fmt: skip


@FUZZ
@given(lines=st.lists(SCIP_LINE, max_size=6), echo=st.booleans())
def test_fuzz_scip_replies_raise_only_scip_errors(lines: list[bytes], echo: bool) -> None:
    command = "GD0000000400"
    lines = [command.encode(), *lines] if echo else lines
    try:
        response = parse_response(command, lines, ok={"00", "99"})
        scan_from_response(response, PARAMS, command)
    except ScipError:
        pass


@pytest.mark.slow
@FUZZ
@given(lines=st.lists(SCIP_LINE, max_size=9))
def test_fuzz_pp_parameters_raise_only_scip_errors(lines: list[bytes]) -> None:
    with contextlib.suppress(ScipError):
        UrgParameters.from_pp(lines)


# -- a cut MCAP ---------------------------------------------------------------------------------


def small_mcap(path: Path) -> list[RawMessage]:
    raws = [RawMessage("/odom", "nav_msgs/msg/Odometry", 1000 + i, bytes(100)) for i in range(60)]
    with McapRecorder(path, chunk_size=1024) as recorder:
        for raw in raws:
            recorder.write(raw)
    return raws


@settings(max_examples=40, deadline=None)
@given(cut=st.floats(0.0, 1.0))
def test_fuzz_a_cut_mcap_gives_a_prefix_then_a_recording_error(tmp_path_factory, cut: float):
    folder = tmp_path_factory.mktemp("mcap")
    raws = small_mcap(folder / "whole.mcap")
    data = (folder / "whole.mcap").read_bytes()
    path = folder / "cut.mcap"
    path.write_bytes(data[: int(len(data) * cut)])
    got: list[RawMessage] = []
    try:
        got.extend(read_recording(path))
    except RecordingError as e:
        assert str(path) in str(e)
    assert got == raws[: len(got)]


# -- the input checks ---------------------------------------------------------------------------

FLOATS = st.floats(allow_nan=True, allow_infinity=True, width=64)


@FUZZ
@given(
    stamps=st.lists(st.integers(-(2**40), 2**40), min_size=1, max_size=8),
    values=st.lists(FLOATS, min_size=6, max_size=6),
    ranges=st.lists(FLOATS, max_size=12),
    shape=st.tuples(st.integers(0, 5), st.integers(0, 5), st.integers(1, 4)),
)
def test_fuzz_the_checks_pass_a_message_or_tell_a_fault(stamps, values, ranges, shape) -> None:
    health = Health()
    checks = InputChecks(health)
    passed: list[object] = []
    for stamp in stamps:
        for message in (
            Odometry(stamp, *values),
            LaserScan(stamp, -1.0, 0.1, np.asarray(ranges, dtype=float), 10.0),
            CameraFrame(stamp, "ball", np.zeros(shape, np.uint8)),
        ):
            admitted = checks.admit(message)
            assert admitted is None or admitted is message or isinstance(admitted, LinkEvent)
            if admitted is message:
                passed.append(message)
    # a re-based stamp is let through and told (a fault of its own kind): every other message
    # is either let through or refused and counted
    streams = {check_stream(m) for m in passed}
    rebased = {s: health.fault_count(s, TIME_REBASED) for s in streams}
    refused = health.total_faults() - sum(rebased.values())
    assert len(passed) + refused == 3 * len(stamps)
    if not all(math.isfinite(v) for v in values):
        assert not any(isinstance(m, Odometry) for m in passed)
    for kind in (Odometry, LaserScan, CameraFrame):
        mine = [m for m in passed if isinstance(m, kind)]
        stamps_passed = [m.stamp_ns for m in mine]
        assert len(set(stamps_passed)) == len(stamps_passed)  # no repeats
        # forward only, but where the stream was re-based onto a new timeline
        back = sum(b < a for a, b in itertools.pairwise(stamps_passed))
        assert back <= (rebased.get(check_stream(mine[0]), 0) if mine else 0)
