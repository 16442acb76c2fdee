"""The follower's default layout: what the operator sees when the recording opens."""

from __future__ import annotations

import rerun.blueprint as rrb
from tracklens.blueprints.archetypes import NO_LEGEND, default_blueprint, events_view
from tracklens.blueprints.follow.paths import (
    CAMERA_IDS,
    CLEARANCE,
    DISTANCE,
    EVENTS,
    PAN,
    ROOT,
    SCENE,
    SECTORS,
    SPEED,
    STEERING,
    TILT,
    TOPDOWN,
    camera_root,
    image_entity,
)
from tracklens.blueprints.follow.style import TOPDOWN_RANGE_M
from tracklens.blueprints.scene import scene_view


def scene_3d_view(camera_ids: tuple[str, ...] = CAMERA_IDS) -> rrb.Spatial3DView:
    """The robot, both cameras' frusta (turned by their pan and tilt) with their images, the
    laser's scan and sectors, the target in 3-D."""
    cameras = [f"+ {p}" for cid in camera_ids for p in (camera_root(cid), image_entity(cid))]
    return scene_view(
        ROOT, [f"+ {SCENE}/**", *cameras], "3-D: cameras at their pan/tilt, laser, target"
    )


def follow_view(camera_ids: tuple[str, ...] = CAMERA_IDS) -> rrb.Horizontal:
    """The follower's container (it can sit in a tab next to `blueprints.ball.ball_view()`)."""
    cams = [
        rrb.Spatial2DView(
            origin=camera_root(cid),
            name=f"{cid.capitalize()} camera: region, grid, mass centre",
        )
        for cid in camera_ids
    ]
    top = rrb.Spatial2DView(
        origin=TOPDOWN,
        name="Top-down (m, forward up): laser, sectors, target",
        visual_bounds=rrb.VisualBounds2D(
            x_range=[-0.5 * TOPDOWN_RANGE_M, 0.5 * TOPDOWN_RANGE_M],
            y_range=[-TOPDOWN_RANGE_M, 1.0],
        ),
        background=(20, 20, 20),
    )
    events = events_view(EVENTS)
    # no legends (they covered a quarter of each plot): the titles name the colours
    legend = NO_LEGEND
    plots = rrb.Grid(
        rrb.TimeSeriesView(origin=PAN, name="Pan: L blue; thin: commanded", plot_legend=legend),
        rrb.TimeSeriesView(origin=TILT, name="Tilt: L blue; thin: commanded", plot_legend=legend),
        rrb.TimeSeriesView(origin=STEERING, name="Steering angle phi (deg)", plot_legend=legend),
        rrb.TimeSeriesView(origin=SPEED, name="Speed: m/s blue, rad/s orange", plot_legend=legend),
        rrb.TimeSeriesView(  # the nearest obstacle's true distance beside what the laser saw
            origin=SECTORS,
            contents=["+ $origin/**", f"+ {CLEARANCE}"],
            name="Sectors: front white, L/R: pan",  # (green, as truth is: the clearance)
            plot_legend=legend,
        ),
        rrb.TimeSeriesView(origin=DISTANCE, name="Distance (m): truth green", plot_legend=legend),
        grid_columns=2,
        name="Plots",
    )
    return rrb.Horizontal(
        rrb.Vertical(
            rrb.Horizontal(*cams),
            rrb.Horizontal(top, events, column_shares=[3, 2]),
            row_shares=[1, 1.3],
        ),
        rrb.Vertical(scene_3d_view(camera_ids), plots, row_shares=[1, 1]),
        column_shares=[3, 2],
        name="Follow",
    )


def blueprint() -> rrb.Blueprint:
    """The full default blueprint: the follow container, the time panel on the `frame` timeline."""
    return default_blueprint(follow_view())
