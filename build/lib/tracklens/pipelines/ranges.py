"""The allowed range of a config dataclass's numeric field, kept in the field's metadata.

Every number a config sets must be finite and within +-1e6 (`LIMIT`: nothing a robot is
tuned by is larger, and squares of it stay far from overflow); unless its field says otherwise
with `ranged(...)`, it must also be >= 0 (`DEFAULT_RANGE`): a count, a size, a time, a sigma.
"Positive" (`gt=0`) means at least 1e-6 (`TINY`): a sigma of 1e-250 squares to zero.
The app checks a
config file's values against these ranges before anything runs (app.config), and the error
names the key, the value and the range.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

RANGE_KEY = "range"
LIMIT = 1e6
TINY = 1e-6


@dataclass(frozen=True, slots=True)
class Range:
    """An interval; an open end excludes its bound, a missing one is unbounded."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False

    def contains(self, value: float) -> bool:
        if not math.isfinite(value):
            return False
        if self.lo is not None and (value < self.lo or (self.lo_open and value == self.lo)):
            return False
        return not (
            self.hi is not None and (value > self.hi or (self.hi_open and value == self.hi))
        )

    def __str__(self) -> str:
        lo = "-inf" if self.lo is None else f"{self.lo:g}"
        hi = "inf" if self.hi is None else f"{self.hi:g}"
        left = "(" if self.lo is None or self.lo_open else "["
        right = ")" if self.hi is None or self.hi_open else "]"
        return f"finite, in {left}{lo}, {hi}{right}"


DEFAULT_RANGE = Range(lo=0.0, hi=LIMIT)


def ranged(
    default: Any = dataclasses.MISSING,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> Any:
    """A dataclass field whose numbers must be finite and within the given bounds (a bound not
    given: +-LIMIT)."""
    if (gt is not None and ge is not None) or (lt is not None and le is not None):
        raise ValueError("give one lower bound (gt or ge) and one upper bound (lt or le)")
    if gt == 0:
        gt, ge = None, TINY
    lo = gt if gt is not None else ge
    hi = lt if lt is not None else le
    allowed = Range(
        lo=-LIMIT if lo is None else lo,
        hi=LIMIT if hi is None else hi,
        lo_open=gt is not None,
        hi_open=lt is not None,
    )
    return dataclasses.field(default=default, metadata={RANGE_KEY: allowed})


def range_of(f: dataclasses.Field) -> Range:
    """The range a field's numbers must be in."""
    return f.metadata.get(RANGE_KEY, DEFAULT_RANGE)
