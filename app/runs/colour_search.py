"""The ball pipeline's colour search off the control loop, for live runs.

A full search (the hue sweep and every candidate scored) costs tens to hundreds of
milliseconds; run inline it holds the frame it is on and every command behind it. Here it runs
on one worker thread (OpenCV and numpy release the GIL for their work): the loop hands it the
image of a frame on which a search is due, goes on with the next frames (the robot is stopped
while there is no track, and kept turning by the running track while a periodic search runs),
and picks the result up on the first frame after it is done. Nothing waits on it.
"""

from __future__ import annotations

import time
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
from tracklens.pipelines.ball.acd import AcdResult
from tracklens.pipelines.ball.pipeline import BallPipeline, SearchedColour


class OffLoopSearch:
    """One colour search at a time on a worker thread, for a `search_elsewhere` pipeline."""

    def __init__(self, pipeline: BallPipeline) -> None:
        if not pipeline.search_elsewhere:
            raise ValueError("OffLoopSearch needs a pipeline built with search_elsewhere=True")
        self.pipeline = pipeline
        self.searches = 0
        self.search_s: list[float] = []  # each finished search's own time
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="colour-search")
        self._running: tuple[int, Future[tuple[AcdResult, float]]] | None = None

    def collect(self) -> SearchedColour | None:
        """The search finished since the last call, if one did (its errors are raised here)."""
        if self._running is None or not self._running[1].done():
            return None
        frame, future = self._running
        self._running = None
        acd, seconds = future.result()
        self.search_s.append(seconds)
        return SearchedColour(frame, acd)

    def offer(self, frame: int, image: np.ndarray) -> bool:
        """Start a search on `image` (frame `frame`'s) if one is due and none is running."""
        if self._running is not None or not self.pipeline.search_due:
            return False
        self.searches += 1
        self._running = (frame, self._worker.submit(self._search, image))
        return True

    def _search(self, image: np.ndarray) -> tuple[AcdResult, float]:
        t0 = time.perf_counter()
        acd = self.pipeline.colour_search(image)
        return acd, time.perf_counter() - t0

    def close(self) -> None:
        """Drop a search still running (its result is not wanted) and stop the worker."""
        self._worker.shutdown(wait=False, cancel_futures=True)
