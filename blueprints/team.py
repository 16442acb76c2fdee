"""Rerun view of team tracking: the field frame with every robot, each one's estimate and
covariance, this robot's fused estimate and the truth; and this robot's error with and without
the team.

Entity tree (under `ball/team`): `field` (static outline), `robots/<name>` (outline, heading,
label), `estimates/<name>` (point and 2-sigma polygon of that robot's own estimate, field frame),
`fused` (this robot's covariance intersection, white), `truth` (green, when known),
`plots/error/{own,team}` (m: this robot's own track, and what it uses with the team),
`plots/members` (how many estimates were fused). Field frame drawn with x right, y up.
The fused estimate is also drawn in the ball's 3-D view, in this robot's frame
(`ball/3d/ball_plane/fused`, a white ellipsoid beside the robot's own track).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from tracklens.blueprints.archetypes import default_blueprint, scalar_or_clear, ui_radius
from tracklens.blueprints.ball.layout import ball_view
from tracklens.blueprints.ball.paths import SCENE_FUSED
from tracklens.blueprints.common import covariance_ellipse
from tracklens.blueprints.recorder import Recorder
from tracklens.blueprints.scene import covariance_ellipsoid

ROOT = "ball/team"
FIELD = f"{ROOT}/field"
ROBOTS = f"{ROOT}/robots"
ESTIMATES = f"{ROOT}/estimates"
FUSED = f"{ROOT}/fused"
TRUTH = f"{ROOT}/truth"
PLOTS = f"{ROOT}/plots"
ERROR = f"{PLOTS}/error"
MEMBERS = f"{PLOTS}/members"

FIELD_HALF = (9.0, 6.0)  # m, an MSL field's half length and width
ROBOT_HALF_M = 0.25
PALETTE = [(80, 160, 255), (255, 170, 60), (200, 110, 255), (255, 90, 120), (90, 220, 220)]
FUSED_RGB = (255, 255, 255)
TRUTH_RGB = (60, 220, 90)
N_SIGMA = 2.0
CLEAR = rr.Clear(recursive=False)  # rerun deprecates recursive clears: each entity its own


@dataclass(frozen=True)
class TeamView:
    """What one frame of team tracking shows (field frame, metres)."""

    robot: str
    poses: dict[str, tuple[float, float, float]]  # every robot heard, this one included
    estimates: dict[str, tuple[np.ndarray, np.ndarray]]  # robot -> (x, P), own estimates
    fused: tuple[np.ndarray, np.ndarray] | None
    used: str  # "own", "team" or "none"
    truth: tuple[float, float] | None = None
    own_error_m: float | None = None
    team_error_m: float | None = None
    members: int = 0  # estimates fused

    def log_to(self, rec: Recorder, frames: object) -> None:
        """As a sink item (blueprints.items.FrameItem): the team's views have no image."""
        log_team(rec, self)


def screen(points: np.ndarray) -> np.ndarray:
    """Field (x, y) to Spatial2DView (x right, y down): y flips so the field's y is up."""
    p = np.asarray(points, dtype=np.float64)
    return np.stack([p[..., 0], -p[..., 1]], axis=-1)


def colour_of(name: str) -> tuple[int, int, int]:
    digits = "".join(c for c in name if c.isdigit())
    index = int(digits) - 1 if digits else sum(map(ord, name))
    return PALETTE[index % len(PALETTE)]


def robot_outline(pose: tuple[float, float, float]) -> list[np.ndarray]:
    """The robot's square and a heading line, field frame."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    h = ROBOT_HALF_M
    corners = np.array([[h, h], [-h, h], [-h, -h], [h, -h], [h, h]])
    square = corners @ np.array([[c, s], [-s, c]]) + (x, y)
    heading = np.array([[x, y], [x + 2.5 * h * c, y + 2.5 * h * s]])
    return [square, heading]


def blueprint() -> rrb.Blueprint:
    """The ball pipeline's container and the team's, as tabs."""
    legend = rrb.PlotLegend(corner=rrb.Corner2D.LeftTop)
    team = rrb.Horizontal(
        rrb.Spatial2DView(
            origin=ROOT,
            contents=[f"{FIELD}/**", f"{ROBOTS}/**", f"{ESTIMATES}/**", FUSED, TRUTH],
            name="Field frame: robots, their estimates (2 sigma), fused white, truth green",
            visual_bounds=rrb.VisualBounds2D(
                x_range=[-FIELD_HALF[0] - 0.5, FIELD_HALF[0] + 0.5],
                y_range=[-FIELD_HALF[1] - 0.5, FIELD_HALF[1] + 0.5],
            ),
            background=(20, 60, 30),
        ),
        rrb.Vertical(
            rrb.TimeSeriesView(
                origin=ERROR,
                name="Position error (m): own track, with the team",
                plot_legend=legend,
            ),
            rrb.TimeSeriesView(origin=MEMBERS, name="Estimates fused"),
        ),
        column_shares=[3, 2],
        name="Team",
    )
    return default_blueprint(rrb.Tabs(team, ball_view()))


def log_static(rec: Recorder) -> None:
    hx, hy = FIELD_HALF
    outline = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]])
    halfway = np.array([[0.0, -hy], [0.0, hy]])
    t = np.linspace(0.0, 2 * math.pi, 49)
    circle = np.column_stack([2.0 * np.cos(t), 2.0 * np.sin(t)])
    rec.log(
        FIELD,
        rr.LineStrips2D([screen(s) for s in (outline, halfway, circle)], colors=(230, 230, 230)),
        static=True,
    )
    rec.log(f"{ERROR}/own", rr.SeriesLines(names="own track", colors=(255, 140, 60)), static=True)
    rec.log(
        f"{ERROR}/team", rr.SeriesLines(names="with the team", colors=(80, 200, 255)), static=True
    )
    rec.log(MEMBERS, rr.SeriesLines(names="estimates fused", colors=(200, 200, 200)), static=True)


def log_team(rec: Recorder, view: TeamView) -> None:
    """One frame of the team view; whatever the frame lacks is cleared."""
    for name, pose in view.poses.items():
        width = 3.0 if name == view.robot else 1.5
        rec.log(
            f"{ROBOTS}/{name}",
            rr.LineStrips2D(
                [screen(s) for s in robot_outline(pose)],
                colors=colour_of(name),
                radii=ui_radius(width / 2),
                labels=[name, ""],
            ),
        )
    for name in view.poses.keys() | view.estimates.keys():
        path = f"{ESTIMATES}/{name}"
        if name in view.estimates:
            x, P = view.estimates[name]
            _log_estimate(rec, path, x, P, colour_of(name), 4.0)
        else:
            _clear_estimate(rec, path)
    if view.fused is None:
        _clear_estimate(rec, FUSED)
    else:
        _log_estimate(rec, FUSED, *view.fused, FUSED_RGB, 5.0)
    _log_fused_3d(rec, view)
    if view.truth is None:
        rec.log(TRUTH, CLEAR)
    else:
        rec.log(
            TRUTH, rr.Points2D(screen(np.array([view.truth])), colors=TRUTH_RGB, radii=ui_radius(5))
        )
    scalar_or_clear(rec, f"{ERROR}/own", view.own_error_m)
    scalar_or_clear(rec, f"{ERROR}/team", view.team_error_m)
    rec.log(MEMBERS, rr.Scalars(float(view.members)))


def in_robot_frame(
    pose: tuple[float, float, float], x: np.ndarray, P: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """A field-frame position and its 2x2 covariance in the frame of the robot at `pose`."""
    px, py, th = pose
    c, s = math.cos(th), math.sin(th)
    robot_from_field = np.array([[c, s], [-s, c]])
    mean = robot_from_field @ (np.asarray(x, np.float64)[:2] - (px, py))
    cov = robot_from_field @ np.asarray(P, np.float64)[:2, :2] @ robot_from_field.T
    return mean, cov


def _log_fused_3d(rec: Recorder, view: TeamView) -> None:
    pose = view.poses.get(view.robot)
    if view.fused is None or pose is None:
        rec.log(SCENE_FUSED, CLEAR)
        return
    mean, cov = in_robot_frame(pose, *view.fused)
    rec.log(
        SCENE_FUSED,
        covariance_ellipsoid(
            (float(mean[0]), float(mean[1])),
            cov,
            N_SIGMA,
            colors=FUSED_RGB,
            labels=f"team fused {N_SIGMA:g}-sigma",
            show_labels=False,
        ),
    )


def _clear_estimate(rec: Recorder, path: str) -> None:
    """An estimate's point and its covariance polygon (`_log_estimate`) cleared."""
    rec.log(path, CLEAR)
    rec.log(f"{path}/covariance", CLEAR)


def _log_estimate(
    rec: Recorder, path: str, x: np.ndarray, P: np.ndarray, rgb: tuple, radius: float
) -> None:
    ellipse = covariance_ellipse(x[:2], P[:2, :2], N_SIGMA)
    rec.log(path, rr.Points2D(screen(x[None, :2]), colors=rgb, radii=ui_radius(radius)))
    rec.log(f"{path}/covariance", rr.LineStrips2D([screen(ellipse)], colors=rgb))
