"""Reading a .rrd back in tests: chunks by entity, non-null checks on one component column."""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
from rerun.chunk import RrdReader


class Recording:
    """The chunks of one store, by entity, for non-null checks on one component column."""

    def __init__(self, path: Path, *, blueprint: bool = False) -> None:
        reader = RrdReader(path)
        store = reader.blueprints()[0] if blueprint else None
        self.chunks = list(reader.stream(store=store).collect().stream())

    def entities(self) -> set[str]:
        return {c.entity_path for c in self.chunks}

    def timelines(self) -> set[str]:
        return {t for c in self.chunks for t in c.timeline_names}

    def batches(self, entity: str) -> list[pa.RecordBatch]:
        path = "/" + entity.strip("/")
        return [c.to_record_batch() for c in self.chunks if c.entity_path == path]

    def frames_with(self, entity: str, component: str, timeline: str = "frame") -> list[int]:
        """Frames at which `component` of `entity` is non-null (sorted, one per row)."""
        out: list[int] = []
        for rb in self.batches(entity):
            if component not in rb.schema.names or timeline not in rb.schema.names:
                continue
            valid = pc.is_valid(rb.column(component))
            out += pc.filter(rb.column(timeline), valid).cast(pa.int64()).to_pylist()
        return sorted(out)

    def frames_drawn_or_cleared(self, entity: str, component: str) -> list[int]:
        """Frames at which `entity` got `component` or a Clear (an empty mask is cleared)."""
        return sorted(
            self.frames_with(entity, component) + self.frames_with(entity, "Clear:is_recursive")
        )

    def values(self, entity: str, component: str, *, static: bool | None = None) -> list:
        """Every cell of a component column; `static` picks static (True) or temporal rows."""
        out = []
        for rb in self.batches(entity):
            if component not in rb.schema.names:
                continue
            if static is not None and static != ("frame" not in rb.schema.names):
                continue
            out += rb.column(component).to_pylist()
        return out

    def value_at(self, entity: str, component: str, frame: int):
        for rb in self.batches(entity):
            if component in rb.schema.names and "frame" in rb.schema.names:
                frames = rb.column("frame").to_pylist()
                if frame in frames:
                    return rb.column(component).to_pylist()[frames.index(frame)]
        raise KeyError((entity, component, frame))
