"""The colour search off the control loop: no frame waits on it, and what it finds is adopted."""

from __future__ import annotations

import asyncio
import dataclasses
import threading
import time

import numpy as np
import pytest
from tracklens.app.runs.ball import BallRun
from tracklens.app.runs.colour_search import OffLoopSearch
from tracklens.app.sources.checks import InputChecks, checked
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.app.sources.live import LiveInbox
from tracklens.drivers.messages import CameraFrame
from tracklens.drivers.sim import BallSimulator
from tracklens.pipelines.ball.acd import AcdResult
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.pipeline import BallPipeline, SearchedColour
from tracklens.pipelines.ball.result import TrackState

from tests.ball_runs import TimedPort

pytestmark = pytest.mark.realtime  # against the wall clock: run alone (make test)


def pipeline_and_frames(seconds: float = 4.0, **config) -> tuple[BallPipeline, list]:
    sim = BallSimulator("exp1")
    pipeline = BallPipeline(
        BallPipelineConfig(ball_radius_m=sim.ball_radius_m, **config),
        pinhole_from_sim(sim.camera),
        search_elsewhere=True,
    )
    messages = [m for m in sim.stream(duration_s=seconds) if type(m).__name__ != "BallTruth"]
    return pipeline, messages


@pytest.mark.slow
def test_a_pipeline_searching_elsewhere_never_searches_in_on_frame_and_adopts_what_it_is_given():
    pipeline, messages = pipeline_and_frames(acd_period_frames=10)
    frames = [m for m in messages if isinstance(m, CameraFrame)]
    for frame in frames[:3]:
        result = pipeline.on_frame(frame.stamp_ns, frame.image)
        assert result.hue is None and result.acd is None and result.state is TrackState.SEARCHING
    assert pipeline.search_due
    acd = pipeline.colour_search(frames[0].image)
    assert pipeline.hue is None  # the search itself changes nothing
    result = pipeline.on_frame(frames[3].stamp_ns, frames[3].image, SearchedColour(0, acd))
    assert result.hue == acd.interval and result.acd is acd
    assert any(e.startswith("colour found") for e in result.events)
    assert result.odm is not None and result.odm.detection is not None  # on this frame already
    due = []
    for frame in frames[4:14]:
        pipeline.on_frame(frame.stamp_ns, frame.image)
        due.append(pipeline.search_due)
    # the period counts from the searched frame (0), not the frame that adopted it (3)
    assert due.index(True) == 10 - 4


def test_the_inline_pipeline_still_searches_by_itself():
    sim = BallSimulator("exp1")
    pipeline = BallPipeline(
        BallPipelineConfig(ball_radius_m=sim.ball_radius_m), pinhole_from_sim(sim.camera)
    )
    frame = next(m for m in sim.stream(duration_s=1.0) if isinstance(m, CameraFrame))
    assert pipeline.on_frame(frame.stamp_ns, frame.image).hue is not None


def test_off_loop_search_needs_a_pipeline_that_searches_elsewhere():
    sim = BallSimulator("exp1")
    inline = BallPipeline(BallPipelineConfig(), pinhole_from_sim(sim.camera))
    with pytest.raises(ValueError, match="search_elsewhere"):
        OffLoopSearch(inline)


SLOW_SEARCH_S = 0.5


@pytest.mark.slow
def test_while_a_slow_search_runs_every_frame_is_commanded_at_once_and_then_a_track_starts():
    pipeline, messages = pipeline_and_frames(seconds=3.0)
    search = pipeline.colour_search

    def slow_search(image: np.ndarray) -> AcdResult:
        time.sleep(SLOW_SEARCH_S)  # a 608x800 image on a loaded machine
        return search(image)

    pipeline.colour_search = slow_search  # type: ignore[method-assign]
    port = TimedPort(clock=time.time_ns)  # (wall clock ns, command)
    run = BallRun(pipeline, "sim:exp1", commands=port)

    async def main() -> None:
        inbox = LiveInbox(asyncio.get_running_loop())

        def robot() -> None:  # real time, stamped by the wall clock as a robot's are
            t0, first = time.monotonic(), messages[0].stamp_ns
            for message in messages:
                time.sleep(max(t0 + (message.stamp_ns - first) / 1e9 - time.monotonic(), 0.0))
                inbox.push(dataclasses.replace(message, stamp_ns=time.time_ns()))
            inbox.close()

        thread = threading.Thread(target=robot)
        thread.start()
        async for message in checked(inbox, InputChecks(run.health)):
            run.handle(message)
        run.finish()
        thread.join()

    asyncio.run(main())
    lag_ms = [(t - c.stamp_ns) / 1e6 for t, c in port.sent]
    searching = [c for _, c in port.sent if c.reason.startswith("no ball track (searching)")]
    assert len(searching) >= 5  # the frames during the first search: commanded (stopped)
    assert max(lag_ms) < SLOW_SEARCH_S * 1e3 / 2, max(lag_ms)  # none waited on the search
    assert run.search is not None and run.search.searches >= 1
    assert any(c.reason == "facing the ball" for _, c in port.sent)  # its colour was adopted
