"""A recording's blueprint read back: its containers, its root, what its views show."""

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


def view_queries(bp: Recording) -> list[list[str]]:
    """Each view's content rules, `$origin` filled in."""
    origins = {e: v[0] for e in bp.entities() for v in bp.values(e, "ViewBlueprint:space_origin")}
    out = []
    for view, origin in origins.items():
        for rules in bp.values(f"{view}/ViewContents", "ViewContents:query"):
            out.append([r.replace("$origin", origin) for r in rules])
    return out


def shown(entity: str, queries: list[list[str]]) -> bool:
    """Whether a view's `+` rules take `entity` in (`-` rules are not used by ours)."""
    path = entity.strip("/")
    for rules in queries:
        for rule in rules:
            rule = rule.removeprefix("+ ").strip().strip("/")
            if rule.endswith("/**"):
                if path == rule[:-3] or path.startswith(rule[:-3] + "/"):
                    return True
            elif path == rule:
                return True
    return False
