"""Packaging: every package folder installs under the one `tracklens` namespace; dependency
ranges in pyproject.toml, and the constraints file that pins them for each supported Python."""

from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.specifiers import SpecifierSet
from packaging.utils import canonicalize_name
from tracklens.app.compat import tomllib

REPO = Path(__file__).resolve().parents[1]
TOP_LEVEL = ("app", "pipelines", "drivers", "blueprints")


def _package_folders() -> set[str]:
    folders = set()
    for top in TOP_LEVEL:
        for source in (REPO / top).rglob("*.py"):
            if "__pycache__" not in source.parts:
                folders.add(".".join(("tracklens", *source.parent.relative_to(REPO).parts)))
    return folders


def test_every_package_folder_is_listed_under_the_tracklens_namespace() -> None:
    setuptools = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert setuptools["package-dir"] == {"tracklens": "."}
    listed = set(setuptools["packages"])
    assert all(name.startswith("tracklens.") for name in listed)
    assert _package_folders() - listed == set(), "add these to [tool.setuptools] packages"


def test_the_cli_entry_point_is_inside_the_namespace() -> None:
    scripts = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["tracklens"] == "tracklens.app.cli:main"
    import tracklens.app.cli

    assert callable(tracklens.app.cli.main)


def _constraints() -> dict[str, list[Requirement]]:
    """constraints.txt: name -> its pins (one per Python range, each with its marker)."""
    pins: dict[str, list[Requirement]] = {}
    for line in (REPO / "constraints.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            req = Requirement(line)
            pins.setdefault(canonicalize_name(req.name), []).append(req)
    return pins


@pytest.mark.parametrize("python", ["3.10", "3.11", "3.12", "3.13"])
def test_dependency_ranges_cover_the_pins_of_every_supported_python(python: str) -> None:
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert SpecifierSet(project["requires-python"]).contains(f"{python}.0")
    env = {"python_version": python, "python_full_version": f"{python}.0", "extra": ""}
    pins = _constraints()
    wanted = [Requirement(r) for r in project["dependencies"]]
    wanted += [Requirement(r) for r in project["optional-dependencies"]["dev"]]
    for req in wanted:
        if req.marker is not None and not req.marker.evaluate(env):
            continue
        assert req.specifier, f"{req.name} has no version range"
        assert "==" not in str(req.specifier), (
            f"{req.name}: a range in pyproject, a pin in constraints"
        )
        mine = [
            p
            for p in pins.get(canonicalize_name(req.name), [])
            if p.marker is None or p.marker.evaluate(env)
        ]
        assert len(mine) == 1, f"constraints.txt pins {req.name} {len(mine)} times for {python}"
        (version,) = [s.version for s in mine[0].specifier if s.operator == "=="]
        assert req.specifier.contains(version), f"{req.name} {version} is outside {req.specifier}"


def test_the_makefile_installs_with_the_constraints() -> None:
    assert "-c constraints.txt" in (REPO / "Makefile").read_text()
