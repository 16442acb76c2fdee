"""Small Rerun helpers every blueprint uses: on-screen radii, JPEG frames, scalars that clear,
and the default blueprint around a pipeline's container."""

from __future__ import annotations

import math

import cv2
import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from tracklens.blueprints.recorder import Recorder

CLEAR = rr.Clear(recursive=False)
# The run's own lines (the sink, the viewers, the health summary, the robot); each pipeline's
# events are under it (`events/ball`, `events/follow`), so a tab shows its own and the run's.
RUN_EVENTS = "events"
NO_LEGEND = rrb.PlotLegend(visible=False)  # a small plot's legend covered a quarter of it


def events_view(origin: str) -> rrb.TextLogView:
    """The events table of one pipeline (`origin`, its events entity) with the run's own lines:
    frame, level and text; no entity-path column."""
    columns = [
        rrb.components.TextLogColumn("EntityPath", visible=False),
        rrb.components.TextLogColumn("LogLevel"),
        rrb.components.TextLogColumn("Body"),
    ]
    return rrb.TextLogView(
        origin=origin,
        contents=[f"+ {origin}", f"+ {RUN_EVENTS}"],
        name="Events",
        columns=rrb.archetypes.TextLogColumns(text_log_columns=columns),
    )


def ui_radius(points: float) -> float:
    """A radius in UI points (constant on screen whatever the zoom); rerun encodes it negative."""
    return -abs(points)


def encode_jpeg(image_bgr: np.ndarray, quality: int = 80) -> bytes:
    ok, buf = cv2.imencode(".jpg", image_bgr, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise ValueError("cv2.imencode failed on the camera frame")
    return buf.tobytes()


def log_segmentation(rec: Recorder, path: str, classes: np.ndarray | None) -> None:
    """A class image logged as the patch around its non-zero pixels, placed by a translation.

    A full 640x480 class image costs 300 KB a frame in the viewer's memory; the patch around
    the ball or the region is a few KB. Nothing non-zero (or None): the entity is cleared."""
    if classes is None:
        rec.log(path, CLEAR)
        return
    x, y, w, h = cv2.boundingRect(np.asarray(classes, np.uint8))
    if w == 0 or h == 0:
        rec.log(path, CLEAR)
        return
    rec.log(
        path,
        rr.SegmentationImage(np.ascontiguousarray(classes[y : y + h, x : x + w])),
        rr.Transform3D(translation=[float(x), float(y), 0.0]),
    )


def scalar_or_clear(rec: Recorder, path: str, value: float | None) -> None:
    """A plot's point at this time, or a Clear where there is none (no stale line)."""
    if value is None or not math.isfinite(value):
        rec.log(path, CLEAR)
    else:
        rec.log(path, rr.Scalars(value))


def default_blueprint(view: rrb.Container) -> rrb.Blueprint:
    """A pipeline's container as the recording's default: the time panel on `frame`, collapsed
    to its one-line scrubber with the step buttons (the streams tree took a quarter of the
    window), side panels collapsed, no automatic views."""
    return rrb.Blueprint(
        view,
        rrb.TimePanel(timeline="frame", state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        auto_views=False,
    )


def tabbed_blueprint(*views: rrb.Container) -> rrb.Blueprint:
    """Several pipelines' containers in one default blueprint, a tab each (the first active)."""
    if not views:
        raise ValueError("tabbed_blueprint needs at least one pipeline's container")
    return default_blueprint(rrb.Tabs(*views, active_tab=0, name="Pipelines"))
