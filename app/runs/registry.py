"""The pipelines `--pipeline` names, each prepared by its own module: the one table to extend.

An entry is the dotted path of the module's `prepare_*_run(options) -> Session`, imported only
when its pipeline is chosen (so `tracklens --help` does not load every pipeline).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from tracklens.app.options import RunOptions
from tracklens.app.runs.loop import Session


@dataclass(frozen=True)
class PipelineEntry:
    prepare: str  # "module:function", the function taking RunOptions to a Session
    help: str  # what `--pipeline NAME` runs


PIPELINES: dict[str, PipelineEntry] = {
    "ball": PipelineEntry("tracklens.app.runs.ball_session:prepare_ball_run", "paper 1"),
    "follow": PipelineEntry(
        "tracklens.app.runs.follow_session:prepare_follow_run", "paper 2, closed loop in the sim"
    ),
    "both": PipelineEntry(
        "tracklens.app.runs.both:prepare_both_run", "the two at once: one recording, a tab each"
    ),
}
TEAM = PipelineEntry("tracklens.app.runs.team_session:prepare_team_run", "--team")


def prepare_run(options: RunOptions) -> Session[Any]:
    """The run `options` ask for, prepared (its source and outputs open)."""
    entry = TEAM if options.team is not None else PIPELINES[options.pipeline]
    module, _, function = entry.prepare.partition(":")
    prepare = getattr(importlib.import_module(module), function)
    session: Session[Any] = prepare(options)
    return session
