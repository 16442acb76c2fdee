"""What Python 3.10 lacks and 3.11 has: `enum.StrEnum` (a str mixin whose str() is its value)."""

from __future__ import annotations

import sys
from enum import Enum

if sys.version_info >= (3, 11):
    from enum import StrEnum
else:  # pragma: no cover - exercised on 3.10 only

    class StrEnum(str, Enum):
        """3.11's StrEnum: members are strings, and str() and format() give the value."""

        def __str__(self) -> str:
            return str(self.value)

        __format__ = str.__format__


__all__ = ["StrEnum"]
