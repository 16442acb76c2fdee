"""The ball pipeline's default layout: what the operator sees when the recording opens."""

from __future__ import annotations

import rerun.blueprint as rrb
from tracklens.blueprints.archetypes import NO_LEGEND, default_blueprint, events_view
from tracklens.blueprints.ball.paths import (
    ACD,
    BEARING,
    CAMERA,
    DISTANCE,
    EVENTS,
    IMAGE,
    INNOVATION,
    MODEL_PROBABILITY,
    NIS,
    ROOT,
    SCENE,
    TOPDOWN,
    TURN_COMMAND,
)
from tracklens.blueprints.ball.style import (
    ACD_BAR_SCALE,
    TOPDOWN_RANGE_M,
)
from tracklens.blueprints.scene import scene_view
from tracklens.pipelines.ball.acd import HUE_MAX


def scene_3d_view() -> rrb.Spatial3DView:
    """The robot, the camera's frustum with its image, the track and its covariance in 3-D."""
    return scene_view(
        ROOT,
        [f"+ {SCENE}/**", f"+ {CAMERA}", f"+ {IMAGE}"],
        "3-D: camera, track, 2-sigma ellipsoid, truth",
    )


def ball_view() -> rrb.Horizontal:
    """The ball pipeline's container (a follower pipeline can put it in a tab next to its own)."""
    camera = rrb.Spatial2DView(origin=CAMERA, name="Camera: mask, ACD candidates, detection")
    acd = rrb.Spatial2DView(
        origin=ACD,
        name="ACD sweep: a bar per hue interval, height 1/(1+score)",
        visual_bounds=rrb.VisualBounds2D(
            x_range=[-8.0, HUE_MAX + 8.0], y_range=[-1.12 * ACD_BAR_SCALE, 0.2 * ACD_BAR_SCALE]
        ),
        background=(25, 25, 25),
    )
    events = events_view(EVENTS)
    top = rrb.Spatial2DView(
        origin=TOPDOWN,
        name="Top-down (m, forward up): measurement orange, track blue, truth green",
        visual_bounds=rrb.VisualBounds2D(
            x_range=[-0.5 * TOPDOWN_RANGE_M, 0.5 * TOPDOWN_RANGE_M],
            y_range=[-TOPDOWN_RANGE_M, 0.6],
        ),
        background=(20, 20, 20),
    )
    # no legends (they covered a quarter of each plot): the titles name the colours; distance
    # and bearing use the top-down view's
    legend = NO_LEGEND
    plots = rrb.Grid(
        rrb.TimeSeriesView(origin=DISTANCE, name="Distance (m)", plot_legend=legend),
        rrb.TimeSeriesView(origin=BEARING, name="Bearing (deg, left +)", plot_legend=legend),
        rrb.TimeSeriesView(origin=INNOVATION, name="Innov. (m): x red, y cyan", plot_legend=legend),
        rrb.TimeSeriesView(origin=NIS, name="NIS; grey: 95% bounds", plot_legend=legend),
        rrb.TimeSeriesView(
            origin=MODEL_PROBABILITY,
            name="IMM: P(cv), P(manoeuvre)",
            plot_legend=legend,
            axis_y=rrb.ScalarAxis(range=(0.0, 1.0), zoom_lock=True),
        ),
        rrb.TimeSeriesView(origin=TURN_COMMAND, name="Turn (rad/s, left +)", plot_legend=legend),
        grid_columns=2,
        name="Plots",
    )
    return rrb.Horizontal(
        rrb.Vertical(
            rrb.Horizontal(camera, scene_3d_view()),
            rrb.Horizontal(acd, events, column_shares=[3, 2]),
            row_shares=[3, 1.4],
        ),
        rrb.Vertical(top, plots, row_shares=[1, 1]),
        column_shares=[3, 2],
        name="Ball",
    )


def blueprint() -> rrb.Blueprint:
    """The full default blueprint: the ball container, the time panel on the `frame` timeline."""
    return default_blueprint(ball_view())
