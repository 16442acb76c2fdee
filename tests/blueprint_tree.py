"""A recording's blueprint read back: its containers by entity, and the root."""

from __future__ import annotations

import uuid
from pathlib import Path

from tests.rrd import Recording

TABS = 1  # ContainerBlueprint:container_kind of rrb.Tabs


def containers(path: Path) -> dict[str, dict]:
    bp = Recording(path, blueprint=True)
    out = {}
    for entity in bp.entities():
        if entity.startswith("/container/"):
            for rb in bp.batches(entity):
                if rb.num_rows:
                    names = [n for n in rb.schema.names if n.startswith("ContainerBlueprint:")]
                    cols = {n.split(":")[1]: rb.column(n).to_pylist()[-1] for n in names}
                    out.setdefault(entity.removeprefix("/"), {}).update(cols)
    root = bp.values("viewport", "ViewportBlueprint:root_container")[0][0]
    out["root"] = out[f"container/{uuid.UUID(bytes=bytes(root))}"]
    return out
