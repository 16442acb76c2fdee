"""Insane configs: NaN, inf, negative and out-of-range numbers are ConfigErrors naming the file,
the key, the value and the range, before anything runs. The ranges come from the dataclasses'
field metadata (pipelines.ranges); a fuzz over every field finds no traceback."""

from __future__ import annotations

import dataclasses
import math
import os
import re
import typing
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tracklens.app.config import (
    ConfigError,
    RosConfig,
    WorldConfig,
    load_follow_config,
    load_pipeline_config,
    load_ros_config,
    load_world,
)
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.drivers.sim import DEFAULT_CAMERA
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.ground_plane import PinholeCamera
from tracklens.pipelines.ball.pipeline import BallPipeline
from tracklens.pipelines.follow.config import FollowConfig
from tracklens.pipelines.odometry import OdometryReading
from tracklens.pipelines.ranges import DEFAULT_RANGE, Range, range_of, ranged

CAMERA = """[camera]
width = 640
height = 480
fx = 554.3
fy = 554.3
cx = 320.0
cy = 240.0
mount_height_m = 0.8
pitch_deg = 40.0
"""


def world_with(tmp_path: Path, key: str, value: str) -> Path:
    lines = [
        f"{key} = {value}" if line.startswith(f"{key} =") else line for line in CAMERA.split("\n")
    ]
    path = tmp_path / "camera.toml"
    path.write_text("\n".join(lines))
    return path


@pytest.mark.parametrize(
    ("key", "value", "shown", "allowed"),
    [
        ("fx", "nan", "nan", "[1e-06, 1e+06]"),
        ("mount_height_m", "nan", "nan", "[1e-06, 1e+06]"),
        ("mount_height_m", "-0.8", "-0.8", "[1e-06, 1e+06]"),
        ("pitch_deg", "95", "95.0", "(-90, 90)"),
        ("pitch_deg", "inf", "inf", "(-90, 90)"),
        ("width", "-640", "-640", "[1e-06, 8192]"),
    ],
)
def test_an_insane_camera_is_a_config_error_naming_file_key_value_and_range(
    tmp_path: Path, key: str, value: str, shown: str, allowed: str
):
    path = world_with(tmp_path, key, value)
    with pytest.raises(ConfigError) as e:
        load_world(path)
    assert str(e.value) == f"{path}: camera.{key} = {shown} is out of range (finite, in {allowed})"


@pytest.mark.parametrize(
    ("table", "key", "value", "allowed"),
    [
        ("ball.tracker", "accel_sigma", "nan", "[1e-06, 1e+06]"),
        ("ball.tracker", "gate_nis", "-1", "[1e-06, 1e+06]"),
        ("ball", "max_missed_frames", "-5", "[0, 1e+06]"),
        ("ball.acd", "s_min", "300", "[0, 255]"),
        ("ball.exposure", "quantile", "0", "[1e-06, 1]"),
        ("ball.tracker.imm", "cv_mean_stay_s", "0", "[1e-06, 1e+06]"),
    ],
)
def test_insane_tuning_is_a_config_error(tmp_path: Path, table: str, key: str, value: str, allowed):
    path = tmp_path / "tuning.toml"
    path.write_text(f"[{table}]\n{key} = {value}\n")
    world = WorldConfig(pinhole_from_sim(DEFAULT_CAMERA))
    with pytest.raises(
        ConfigError, match=rf"{table}\.{key} = .* is out of range \(finite, in {re.escape(allowed)}"
    ):
        load_pipeline_config(path, world)


def test_follow_and_ros_ranges(tmp_path: Path):
    path = tmp_path / "tuning.toml"
    path.write_text("[follow.laser]\nfront_deg = [-30.0, 400.0]\n")
    with pytest.raises(ConfigError, match=r"follow.laser.front_deg = \(-30.0, 400.0\) is out of"):
        load_follow_config(path, {})
    path.write_text("[ros]\ndomain_id = 300\n")
    with pytest.raises(
        ConfigError, match=r"ros.domain_id = 300 is out of range \(finite, in \[0, 232\]"
    ):
        load_ros_config(path)


def test_a_range_is_told_as_it_is_checked():
    assert str(DEFAULT_RANGE) == "finite, in [0, 1e+06]"
    assert str(Range(-90, 90, True, True)) == "finite, in (-90, 90)"
    assert Range(0, 1).contains(1.0) and not Range(0, 1, hi_open=True).contains(1.0)
    assert not Range().contains(math.nan) and not Range().contains(-math.inf)
    with pytest.raises(ValueError, match="one lower bound"):
        ranged(1.0, gt=0, ge=0)


# -- every field, from the dataclasses ---------------------------------------------------------


def leaf_fields(cls: type, prefix: str) -> list[tuple[str, dataclasses.Field, typing.Any]]:
    """(dotted key, field, type hint) of every setting under a config dataclass."""
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint):
            out += leaf_fields(hint, f"{prefix}.{f.name}")
        else:
            out.append((f"{prefix}.{f.name}", f, hint))
    return out


FIELDS = (
    leaf_fields(PinholeCamera, "camera")
    + leaf_fields(BallPipelineConfig, "ball")
    + leaf_fields(FollowConfig, "follow")
    + leaf_fields(RosConfig, "ros")
)
FIELDS = [f for f in FIELDS if f[0] not in ("ball.ball_radius_m", "ball.background")]  # world's


def test_every_numeric_field_has_a_range_that_holds_its_default():
    for key, f, _hint in FIELDS:
        default = f.default
        numbers = default if isinstance(default, tuple) else (default,)
        for n in numbers:
            if isinstance(n, int | float) and not isinstance(n, bool):
                assert range_of(f).contains(n), (key, n, range_of(f))


def toml_value(value: typing.Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return (
            "nan"
            if math.isnan(value)
            else ("inf" if value > 0 else "-inf")
            if math.isinf(value)
            else repr(value)
        )
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return "[" + ", ".join(toml_value(v) for v in value) + "]"


NUMBER = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.sampled_from([0, 1, -1, 0.0, 0.5, 1.0, 89.999, 90.0, 255, 256, 1e-300]),
)
VALUE = st.one_of(
    NUMBER,
    st.booleans(),
    st.sampled_from(["", "default", "literal", "imm", "cv", "rmw_zenoh", "green", "/x", "a b"]),
    st.lists(NUMBER, max_size=3),
)
WORLD = WorldConfig(pinhole_from_sim(DEFAULT_CAMERA))
SMALL = PinholeCamera(160, 120, 138.6, 138.6, 80.0, 60.0, 0.8, 40.0)
FRAME = np.zeros((120, 160, 3), np.uint8)
FRAME[50:70, 70:90] = (0, 0, 255)


def settings_file(tmp_path: Path, key: str, value: typing.Any) -> Path:
    table, _, name = key.rpartition(".")
    text = f"[{table}]\n{name} = {toml_value(value)}\n"
    if table == "camera":
        text = "\n".join(line for line in CAMERA.split("\n") if not line.startswith(f"{name} ="))
        text += f"\n{name} = {toml_value(value)}\n"
    path = tmp_path / "fuzz.toml"
    path.write_text(text)
    return path


@settings(
    max_examples=int(os.environ.get("FUZZ_EXAMPLES", 300)),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(choice=st.sampled_from(FIELDS), value=VALUE)
def test_fuzz_every_config_field_loads_and_runs_or_is_a_config_error(tmp_path, choice, value):
    key, _f, _hint = choice
    path = settings_file(tmp_path, key, value)
    try:
        if key.startswith("camera."):
            world = load_world(path)
            pipeline = BallPipeline(load_pipeline_config(None, world), world.camera)
        elif key.startswith("ball."):
            pipeline = BallPipeline(load_pipeline_config(path, WorldConfig(SMALL)), SMALL)
        elif key.startswith("follow."):
            load_follow_config(path, {})
            return
        else:
            load_ros_config(path).keys()
            return
    except ConfigError as e:
        assert str(e).startswith(f"{path}: "), e
        return
    # what loaded runs: a few frames and odometry through the ball pipeline
    camera = pipeline.camera
    frame = np.zeros((camera.height, camera.width, 3), np.uint8) if camera is not SMALL else FRAME
    for i in range(3):
        pipeline.on_odometry(OdometryReading(i * 33_000_000, 0.01 * i, 0.0, 0.0, 0.3, 0.0, 0.0))
        pipeline.on_frame(i * 33_000_000 + 1, frame)
