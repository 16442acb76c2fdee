"""What a live source is waiting for: its keys and endpoints, told every few seconds until the
first message comes, and at the end the subscribed streams it never heard."""

from __future__ import annotations

import time
from collections.abc import Callable, Collection, Mapping

WAIT_NOTICE_S = 3.0  # a robot that is there answers within milliseconds


class WaitNotice:
    """ "waiting for KEY, ... on ENDPOINT, ..." when it is due: `every_s` after the start, then
    every `every_s`, until something is heard."""

    def __init__(
        self,
        keys: Collection[str],
        endpoints: Collection[str],
        every_s: float = WAIT_NOTICE_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        where = ", ".join(endpoints) or "zenoh (no endpoint to connect to: its config's scouting)"
        self.text = f"waiting for {', '.join(keys)} on {where}..."
        self._every_s = every_s
        self._clock = clock
        self._due = clock() + every_s

    def due(self, heard: bool) -> str | None:
        """The notice's text when it is time to tell it again and nothing was heard; else None."""
        if heard:
            return None
        now = self._clock()
        if now < self._due:
            return None
        self._due = now + self._every_s
        return self.text


def never_heard(subscribed: Mapping[str, str], heard: Collection[str]) -> list[str]:
    """The subscribed topics (topic -> key) with no sample: "TOPIC", or "TOPIC (key KEY)" where
    the key is not the topic's name."""
    return [
        topic if key == topic else f"{topic} (key {key})"
        for topic, key in subscribed.items()
        if topic not in heard
    ]


def needed_unheard(needed: list[tuple[str, ...]], heard: Collection[str]) -> list[str]:
    """Each thing the pipeline needs (any one of its topics) of which no topic was heard."""
    return [" or ".join(group) for group in needed if not any(t in heard for t in group)]
