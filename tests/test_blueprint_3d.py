"""Every pipeline's default blueprint (ball, follow, both, team) has its 3-D view, over the
pipeline's robot frame, in the recording."""

from __future__ import annotations

from pathlib import Path

import pytest
from tracklens.app.outputs.rerun_sink import close_recording, open_recording
from tracklens.blueprints import ball, follow, team
from tracklens.blueprints.archetypes import tabbed_blueprint

from tests.rrd import Recording

BLUEPRINTS = {
    "ball": (ball.blueprint, {ball.ROOT}),
    "follow": (follow.blueprint, {follow.ROOT}),
    "both": (lambda: tabbed_blueprint(ball.ball_view(), follow.follow_view()), {"ball", "follow"}),
    "team": (team.blueprint, {ball.ROOT}),
}


@pytest.mark.parametrize("name", BLUEPRINTS)
def test_the_blueprint_has_a_3d_view_per_pipeline(tmp_path: Path, name: str) -> None:
    make, roots = BLUEPRINTS[name]
    path = tmp_path / f"{name}.rrd"
    rec = open_recording(
        "tracklens_test_3d",
        save=path,
        connect=None,
        blueprint=make(),
        properties={},
        recording_name=name,
    )
    close_recording(rec)
    bp = Recording(path, blueprint=True)
    views = {}
    for entity in bp.entities():
        kinds = bp.values(entity, "ViewBlueprint:class_identifier")
        if kinds:
            views[entity] = (kinds[0][0], bp.values(entity, "ViewBlueprint:space_origin")[0][0])
    origins_3d = {origin for kind, origin in views.values() if kind == "3D"}
    assert origins_3d == roots
    # each shows its pipeline's own scene and camera entities, nothing of the 2-D views
    for entity, (kind, _origin) in views.items():
        if kind == "3D":
            contents = bp.values(entity.removesuffix("/") + "/ViewContents", "ViewContents:query")
            query = " ".join(str(q) for q in contents[0])
            assert "/3d/**" in query and "topdown" not in query
