"""Dependency direction, read from the imports (ast, so an import inside a function counts too):
pipelines/ are pure (arrays in, dataclasses out: no I/O, no wall clock, no event loop, no Rerun);
drivers/ touch the outside but know neither the app, the pipelines nor Rerun; blueprints/ draw the
pipelines' results and know neither the app nor the drivers."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

FORBIDDEN = {
    "pipelines": (
        "tracklens.app",
        "tracklens.drivers",
        "tracklens.blueprints",
        "rerun",
        "asyncio",
        "zenoh",
        "serial",
        "av",
        "mcap",
        "rosbags",
        "socket",
        "subprocess",
        "threading",
        "time",
        "datetime",
    ),
    "drivers": ("tracklens.app", "tracklens.pipelines", "tracklens.blueprints", "rerun", "asyncio"),
    "blueprints": ("tracklens.app", "tracklens.drivers", "asyncio", "zenoh", "serial"),
}


def imported_modules(source: str, package: str) -> set[str]:
    """Every module an import statement in ``source`` names; relative ones resolved against
    ``package`` (the dotted package of the file)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                out.add(".".join([*base, *([node.module] if node.module else [])]))
            else:
                out.add(node.module or "")
    return out


def forbidden_in(modules: set[str], banned: tuple[str, ...]) -> list[str]:
    return sorted(m for m in modules if any(m == b or m.startswith(b + ".") for b in banned))


def _files(top: str) -> list[Path]:
    return sorted(p for p in (REPO / top).rglob("*.py") if "__pycache__" not in p.parts)


@pytest.mark.parametrize("top", sorted(FORBIDDEN))
def test_no_forbidden_import(top: str) -> None:
    found = {}
    for path in _files(top):
        package = ".".join(("tracklens", *path.parent.relative_to(REPO).parts))
        bad = forbidden_in(imported_modules(path.read_text(), package), FORBIDDEN[top])
        if bad:
            found[str(path.relative_to(REPO))] = bad
    assert found == {}, f"{top}/ must not import these"


def test_the_check_sees_imports_inside_functions_and_relative_ones() -> None:
    source = "def f():\n    import rerun as rr\n    from ..app import cli\n    from . import x\n"
    modules = imported_modules(source, "tracklens.pipelines.ball")
    assert modules == {"rerun", "tracklens.pipelines.app", "tracklens.pipelines.ball"}
    assert forbidden_in({"time", "timeit", "asyncio.queues"}, ("time", "asyncio")) == [
        "asyncio.queues",
        "time",
    ]
