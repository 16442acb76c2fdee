"""Every output path a command writes, checked before anything starts (a one-line UserError).

A file must be creatable or writable where it is named (its folder exists and takes files) and
must not be a folder; an output folder must be a folder, or creatable. Checking creates nothing
that stays: a probe file made to prove a folder writable is removed at once.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from tracklens.app.errors import UserError


def check_output_file(path: Path, option: str) -> None:
    """UserError unless `path` can be written as a file."""
    where = f"{option} {path}"
    if path.is_dir():
        raise UserError(f"{where}: is a folder; name a file in it")
    folder = path.parent
    if not folder.exists():
        raise UserError(f"{where}: its folder {folder} does not exist")
    if not folder.is_dir():
        raise UserError(f"{where}: {folder} is not a folder")
    if path.exists():
        try:
            with path.open("ab"):
                pass
        except OSError as e:
            raise UserError(f"{where}: cannot be written ({e.strerror})") from None
        return
    _probe(folder, where)


def check_output_folder(path: Path, option: str) -> None:
    """UserError unless `path` is a writable folder or can be made one."""
    where = f"{option} {path}"
    existing = path
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        raise UserError(f"{where}: {existing} is not a folder")
    _probe(existing, where)


def _probe(folder: Path, where: str) -> None:
    try:
        fd, probe = tempfile.mkstemp(prefix=".tracklens-probe-", dir=folder)
    except OSError as e:
        raise UserError(f"{where}: cannot write in {folder} ({e.strerror})") from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)
