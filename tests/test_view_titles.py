"""Every view's title fits its width in the default 1600-pixel window (they were cut off:
"IMM model probability (mode", "Turn command (rad/s, left +;"), and small plots have no legend
covering them."""

from __future__ import annotations

import pytest
import rerun.blueprint as rrb
from tracklens.blueprints import ball, follow
from tracklens.blueprints.archetypes import events_view

WINDOW_PX = 1600.0
CHAR_PX = 7.0  # the viewer's title font: "IMM model probability (mode" was cut at 189 px
ICONS_PX = 110.0  # the view's icon, help, visibility and maximise buttons


def view_widths(node, width: float = WINDOW_PX) -> dict[str, float]:
    """Each view's name -> its width in pixels, from the containers' shares."""
    if not hasattr(node, "contents") or hasattr(node, "origin"):
        return {str(node.name): width}
    children = list(node.contents)
    if node.kind.name == "Horizontal":
        shares = list(node.column_shares or [1.0] * len(children))
        widths = [width * s / sum(shares) for s in shares]
    elif node.kind.name == "Grid":
        widths = [width / (node.grid_columns or 1)] * len(children)
    else:  # vertical, tabs
        widths = [width] * len(children)
    out: dict[str, float] = {}
    for child, w in zip(children, widths, strict=True):
        out |= view_widths(child, w)
    return out


@pytest.mark.parametrize("container", [ball.ball_view(), follow.follow_view()])
def test_every_title_fits_its_view(container) -> None:
    widths = view_widths(container)
    assert len(widths) >= 10
    for name, width in widths.items():
        assert len(name) * CHAR_PX + ICONS_PX <= width, f"{name!r} is cut off at {width:.0f} px"


def walk(node):
    if hasattr(node, "contents") and not hasattr(node, "origin"):
        for child in node.contents:
            yield from walk(child)
    else:
        yield node


@pytest.mark.parametrize("container", [ball.ball_view(), follow.follow_view()])
def test_plots_have_no_legend_and_events_no_entity_column(container) -> None:
    views = list(walk(container))
    plots = [v for v in views if isinstance(v, rrb.TimeSeriesView)]
    assert len(plots) == 6
    for plot in plots:
        legend = plot.properties["PlotLegend"]
        assert legend.visible.as_arrow_array().to_pylist() == [False], plot.name
    events = [v for v in views if isinstance(v, rrb.TextLogView)]
    assert len(events) == 1
    columns = events[0].properties["TextLogColumns"].text_log_columns.as_arrow_array()
    entity_path = rrb.components.TextLogColumn("EntityPath").as_arrow_array().to_pylist()[0]
    shown = {c["kind"]: c["visible"] for c in columns.to_pylist()}
    assert shown[entity_path["kind"]] is False and list(shown.values()).count(True) == 2
    assert events_view("events").name == "Events"
