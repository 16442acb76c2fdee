"""Packaging: every package folder installs under the one `tracklens` namespace."""

from pathlib import Path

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
