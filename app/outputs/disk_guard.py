"""Files a run writes as it goes (the CSVs), kept readable when the disk fills up.

`GuardedCsv` is each CSV writer's file: its header, then one row per frame.

Each write goes to the file at once (no buffer to lose); on a disk error (ENOSPC, EFBIG, EIO)
the file is cut back to the end of its last whole write, so what is there parses, and closed;
the error is handed to `on_error` once, and every later write is dropped and counted. The run
goes on.
"""

from __future__ import annotations

import contextlib
import csv
import os
from collections.abc import Callable, Sequence
from pathlib import Path


class GuardedFile:
    """A text file written in whole pieces (a CSV row each) that survives a full disk."""

    def __init__(self, path: Path, on_error: Callable[[OSError], None] | None = None) -> None:
        self.path = Path(path)
        self._file = self.path.open("wb", buffering=0)
        self._on_error = on_error
        self._good = 0  # bytes of whole writes in the file
        self.error: OSError | None = None
        self.lost = 0  # writes dropped (the one that failed and every later one)

    def write(self, text: str) -> int:
        if self.error is not None:
            self.lost += 1
            return 0
        data = memoryview(text.encode())
        try:
            while data:
                data = data[self._file.write(data) :]
        except OSError as e:
            self._fail(e)
            return 0
        self._good += len(text.encode())
        return len(text)

    def _fail(self, error: OSError) -> None:
        self.error = error
        self.lost += 1
        with contextlib.suppress(OSError):
            self._file.close()
        with contextlib.suppress(OSError):  # /dev/full and pipes cannot be cut: nothing to keep
            os.truncate(self.path, self._good)
        if self._on_error is not None:
            self._on_error(error)

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self._file.close()


class GuardedCsv:
    """A CSV on a GuardedFile: the header first, then one row a call; rows lost to a disk
    error are counted (`rows_lost`), and the run goes on."""

    def __init__(
        self, path: Path, columns: Sequence[str], on_error: Callable[[OSError], None] | None = None
    ) -> None:
        self.path = Path(path)
        self._file = GuardedFile(self.path, on_error)
        self._csv = csv.writer(self._file)
        self._csv.writerow(columns)

    def writerow(self, cells: Sequence[str]) -> None:
        self._csv.writerow(cells)

    @property
    def rows_lost(self) -> int:
        """Rows not written for a disk error (see GuardedFile)."""
        return self._file.lost

    def close(self) -> None:
        self._file.close()
