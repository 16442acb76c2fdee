"""The tests' own layout: no test file imports another. What several test files share lives in
tests/conftest.py (fixtures) or a test-support module (tests/net.py, tests/cli_tools.py, ...)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
TEST_MODULES = frozenset(path.stem for path in TESTS.glob("test_*.py"))


def imported_test_modules(source: str) -> list[tuple[int, str]]:
    """(line, module) for each test_* module of tests/ that `source` imports, however spelled
    (absolutely from the tests package or not, relatively, the module or a name from it), and
    inside functions too: the spellings are in SPELLINGS."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            package = node.module or ""
            if node.level == 0 and package not in ("tests", ""):
                names = [package]
            elif node.level <= 1 and package in ("tests", ""):  # tests' own names: test_x
                names = [alias.name for alias in node.names]
            elif node.level == 1:  # from .test_x import f
                names = [package]
            else:
                continue  # from .. : outside tests/
        else:
            continue
        for name in names:
            parts = name.split(".")
            if parts[0] == "tests":
                parts = parts[1:]
            if parts and parts[0] in TEST_MODULES:
                found.append((node.lineno, parts[0]))
    return found


# Written with {tests} for the package, so that grepping the tests for these imports finds none.
SPELLINGS = [
    "import {tests}.test_zenoh",
    "import {tests}.test_zenoh as z",
    "from {tests}.test_zenoh import free_endpoint",
    "from {tests} import test_zenoh",
    "from .test_zenoh import free_endpoint",
    "from . import test_zenoh",
    "import test_zenoh",
    "from test_zenoh import free_endpoint",
    "def f():\n    from {tests}.test_zenoh import free_endpoint",
]


@pytest.mark.parametrize("line", [s.format(tests="tests") for s in SPELLINGS])
def test_every_spelling_of_importing_a_test_module_is_found(line: str) -> None:
    assert [module for _, module in imported_test_modules(line)] == ["test_zenoh"]


@pytest.mark.parametrize(
    "line",
    [
        "from tests.net import free_endpoint",
        "from tests import net",
        "import tests.cli_tools",
        "from .net import free_endpoint",
        "import pytest",
        "from tracklens.app import cli",
        "from tests.nonexistent import f",
        "import test_nonexistent",  # not a test file of tests/
    ],
)
def test_support_modules_and_libraries_are_not_test_modules(line: str) -> None:
    assert imported_test_modules(line) == []


def test_no_file_under_tests_imports_a_test_module() -> None:
    """Test files, conftest and support modules alike: a helper two test files share belongs in
    a support module (or a conftest fixture), so each test file can run, move or go alone."""
    offences = [
        f"{path.relative_to(TESTS.parent)}:{line} imports tests/{module}.py"
        for path in sorted(TESTS.rglob("*.py"))
        for line, module in imported_test_modules(path.read_text())
    ]
    assert len(TEST_MODULES) > 10  # the glob found the test files
    assert offences == [], "\n".join(offences)
