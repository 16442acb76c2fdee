"""The follower's default layout: what the operator sees when the recording opens."""

from __future__ import annotations

import rerun.blueprint as rrb
from tracklens.blueprints.archetypes import default_blueprint
from tracklens.blueprints.follow.paths import (
    CAMERA_IDS,
    DISTANCE,
    EVENTS,
    PAN,
    SECTORS,
    SPEED,
    STEERING,
    TILT,
    TOPDOWN,
    camera_root,
)
from tracklens.blueprints.follow.style import TOPDOWN_RANGE_M


def follow_view(camera_ids: tuple[str, ...] = CAMERA_IDS) -> rrb.Horizontal:
    """The follower's container (it can sit in a tab next to `blueprints.ball.ball_view()`)."""
    cams = [
        rrb.Spatial2DView(
            origin=camera_root(cid),
            name=f"{cid.capitalize()} camera: grown region, 14-region grid, mass centre",
        )
        for cid in camera_ids
    ]
    top = rrb.Spatial2DView(
        origin=TOPDOWN,
        name="Top-down, robot frame (forward up, left left; m): laser, sectors, command, target",
        visual_bounds=rrb.VisualBounds2D(
            x_range=[-0.5 * TOPDOWN_RANGE_M, 0.5 * TOPDOWN_RANGE_M],
            y_range=[-TOPDOWN_RANGE_M, 1.0],
        ),
        background=(20, 20, 20),
    )
    events = rrb.TextLogView(origin=EVENTS, name="Events")
    legend = rrb.PlotLegend(corner=rrb.Corner2D.LeftTop)
    plots = rrb.Grid(
        rrb.TimeSeriesView(origin=PAN, name="Pan (deg, left +)", plot_legend=legend),
        rrb.TimeSeriesView(origin=TILT, name="Tilt (deg, up +)", plot_legend=legend),
        rrb.TimeSeriesView(origin=STEERING, name="Steering angle phi (deg)", plot_legend=legend),
        rrb.TimeSeriesView(origin=SPEED, name="Command (m/s, rad/s)", plot_legend=legend),
        rrb.TimeSeriesView(origin=SECTORS, name="Sector minima (m)", plot_legend=legend),
        rrb.TimeSeriesView(origin=DISTANCE, name="Target distance (m)", plot_legend=legend),
        grid_columns=2,
        name="Plots",
    )
    return rrb.Horizontal(
        rrb.Vertical(
            rrb.Horizontal(*cams),
            rrb.Horizontal(top, events, column_shares=[3, 2]),
            row_shares=[1, 1.3],
        ),
        plots,
        column_shares=[3, 2],
        name="Follow",
    )


def blueprint() -> rrb.Blueprint:
    """The full default blueprint: the follow container, the time panel on the `frame` timeline."""
    return default_blueprint(follow_view())
