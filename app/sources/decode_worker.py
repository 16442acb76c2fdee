"""Decoding off the transport's threads: zenoh's callback only hands a sample over.

A slow decode (a large image) must never hold zenoh's callback thread, nor delay what comes
after it on other topics more than one decode. Samples wait here, per image topic only the
newest (one replaced is counted as dropped, as the LiveInbox does for frames), per other topic
a short bounded queue; one worker thread decodes them in arrival order.
"""

from __future__ import annotations

import itertools
import threading
from collections import Counter, deque
from collections.abc import Callable

from tracklens.drivers.ros2.topics import RawMessage
from tracklens.drivers.zenoh_link import IMAGE_TYPES

QUEUE_LENGTH = 64


class DecodeWorker:
    """`submit` from any thread; `handle` (which must not raise) runs on the worker's thread."""

    def __init__(
        self, handle: Callable[[RawMessage], None], *, queue_length: int = QUEUE_LENGTH
    ) -> None:
        self._handle = handle
        self._queue_length = queue_length
        self._order = itertools.count()
        self._images: dict[str, tuple[int, RawMessage]] = {}
        self._others: dict[str, deque[tuple[int, RawMessage]]] = {}
        self._wake = threading.Condition()
        self._closed = False
        self.dropped: Counter[str] = Counter()  # by topic, replaced or pushed out unread
        self._thread = threading.Thread(target=self._run, name="tracklens-decode", daemon=True)
        self._thread.start()

    def submit(self, raw: RawMessage) -> None:
        with self._wake:
            item = (next(self._order), raw)
            if raw.ros_type in IMAGE_TYPES:
                if raw.topic in self._images:
                    self.dropped[raw.topic] += 1
                self._images[raw.topic] = item
            else:
                queue = self._others.setdefault(raw.topic, deque())
                if len(queue) >= self._queue_length:
                    queue.popleft()
                    self.dropped[raw.topic] += 1
                queue.append(item)
            self._wake.notify()

    def close(self) -> None:
        with self._wake:
            self._closed = True
            self._wake.notify()
        self._thread.join(timeout=5.0)

    def _take(self) -> list[RawMessage] | None:
        with self._wake:
            while not self._closed and not self._images and not any(self._others.values()):
                self._wake.wait()
            if self._closed:
                return None
            items = list(self._images.values())
            self._images.clear()
            for queue in self._others.values():
                items.extend(queue)
                queue.clear()
        return [raw for _, raw in sorted(items, key=lambda item: item[0])]

    def _run(self) -> None:
        while (raws := self._take()) is not None:
            for raw in raws:
                try:
                    self._handle(raw)
                except RuntimeError:  # the loop it hands to has closed: the run is over
                    return
