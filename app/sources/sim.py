"""`--source sim` / `sim:SCENARIO`: the run's own simulator, replayed as fast as the run takes
it (or paced by its stamps with `--realtime`). The follower's simulator also takes the run's
commands: the loop is closed in process."""

from __future__ import annotations

from tracklens.app.sources.request import OpenedSource, SourceRequest
from tracklens.app.sources.spec import SourceKind, SourceSpec, replay


def parse_sim(text: str, scenario: str) -> SourceSpec | None:
    """`sim` (the pipeline's default scenario) or `sim:SCENARIO`."""
    kind, _, target = text.partition(":")
    return SourceSpec(SourceKind.SIM, target or scenario) if kind == SourceKind.SIM else None


def open_sim(request: SourceRequest) -> OpenedSource:
    simulator = request.simulator
    if simulator is None:
        raise ValueError("a sim source needs the run's simulator")
    commands = simulator if request.closed_loop else None
    messages = replay(simulator.stream(), realtime=request.options.realtime)
    return OpenedSource(messages, commands=commands)
