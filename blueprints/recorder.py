"""What the blueprints log through: a rerun `RecordingStream`, or anything with its `log` (the
app's fan-out of one recording to a file and its viewers)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol

import rerun as rr


class Recorder(Protocol):
    def log(
        self,
        entity_path: str,
        entity: rr.AsComponents | Iterable[rr.DescribedComponentBatch],
        *extra: rr.AsComponents | Iterable[rr.DescribedComponentBatch],
        static: bool = False,
    ) -> None: ...
