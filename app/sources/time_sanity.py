"""Time sanity: a message's stamp is evidence, not authority (DESIGN.md, Time).

Per stream, a stamp must move forward. On a live source it must also not be ahead of the
local wall clock by more than a tolerance: one message stamped in 2038 would otherwise become
the bar every real message fails, and the run would believe a frozen stream fresh. A stream
whose stamps jump (a robot's clock reset, a replayed segment) is refused while it jumps, and
re-based, with an event, once `rebase_after` messages in a row agree on the new timeline, so
no bad stamp is trusted for good. Recorded sources keep their own clock: no wall-clock check.

A live stream's stamps also keep their lead over the local clock (stamp minus local time as it
is judged: the clocks' offset less the latency). A stamp that leads by more than half the stale
limit beyond the stream's own recent lead is refused, even within the tolerance: admitted, it
would be the bar the next real stamps fail and would age every other stream by its lead. A
stream whose clock stepped forward is re-based onto its new lead once `rebase_after` in a row
agree on it.

The live clock of a run (`now_ns`, what a `Tick` carries) is the newest admitted stamp plus the
local time since it was admitted, so staleness is judged by local arrival time as well as by
stamps: a refused stamp never moves it.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

from tracklens.app import health as h

FUTURE_TOLERANCE_NS = 500_000_000  # a live stamp may be this far ahead of the local clock
REBASE_AFTER = 5  # refused stamps in a row, moving forward together, that re-base a stream
# A live stamp may lead the local clock by this much more than its stream's recent lead: a stamp
# let through ages the other streams by less than half the stale limit.
LEAD_JITTER_NS = h.STALE_NS // 2
LEAD_WINDOW = 16  # admitted stamps whose greatest lead is the stream's recent lead
LEAD_LEARNED = 4  # admitted stamps before a stream's lead is judged


@dataclass(frozen=True, slots=True)
class Refused:
    """A stamp that is not believed: the fault kind and what was wrong."""

    kind: str
    detail: str


@dataclass(frozen=True, slots=True)
class Rebased:
    """A stream's stamps jumped and the new timeline is now trusted; what happened."""

    detail: str


@dataclass(slots=True)
class _StreamTime:
    last_ns: int
    candidate_ns: int | None = None  # the last refused stamp, while refused ones agree
    candidates: int = 0
    leads: deque[int] = field(default_factory=lambda: deque(maxlen=LEAD_WINDOW))
    lead_candidate_ns: int | None = None  # the last lead refused, while refused ones agree
    lead_candidates: int = 0


class TimeSanity:
    """Judges each stream's stamps; `live` adds the local-clock checks."""

    def __init__(
        self,
        *,
        live: bool = False,
        future_tolerance_ns: int = FUTURE_TOLERANCE_NS,
        rebase_after: int = REBASE_AFTER,
        wall_ns: Callable[[], int] = time.time_ns,
        monotonic_ns: Callable[[], int] = time.monotonic_ns,
    ) -> None:
        if future_tolerance_ns < 0:
            raise ValueError(f"future_tolerance_ns must be >= 0, got {future_tolerance_ns}")
        if rebase_after < 1:
            raise ValueError(f"rebase_after must be >= 1, got {rebase_after}")
        self.live = live
        self.future_tolerance_ns = future_tolerance_ns
        self.rebase_after = rebase_after
        self._wall_ns = wall_ns
        self._monotonic_ns = monotonic_ns
        self._streams: dict[str, _StreamTime] = {}
        self._newest: tuple[int, int] | None = None  # (stamp, monotonic when admitted)

    def judge(self, stream: str, stamp_ns: int) -> Refused | Rebased | None:
        """None for a good stamp (the stream moves on to it); Refused, or Rebased (accepted)."""
        state = self._streams.get(stream)
        lead: int | None = None
        lead_rebased: Rebased | None = None
        if self.live:
            lead = stamp_ns - self._wall_ns()
            if lead > self.future_tolerance_ns:
                return Refused(
                    h.TIME_FUTURE,
                    f"stamp {stamp_ns} ns is {_span(lead)} ahead of the local clock"
                    f" (tolerance {_span(self.future_tolerance_ns)})",
                )
            if state is not None:
                verdict = self._judge_lead(stream, state, stamp_ns, lead)
                if isinstance(verdict, Refused):
                    return verdict
                lead_rebased = verdict
        if state is None:
            state = self._streams[stream] = _StreamTime(stamp_ns)
            self._admitted(state, stamp_ns, lead)
            return None
        if stamp_ns > state.last_ns:
            state.last_ns, state.candidate_ns, state.candidates = stamp_ns, None, 0
            self._admitted(state, stamp_ns, lead)
            return lead_rebased
        kind = h.TIME_REPEATED if stamp_ns == state.last_ns else h.TIME_BACKWARDS
        step_ms = (stamp_ns - state.last_ns) / 1e6
        detail = f"stamp {stamp_ns} ns after {state.last_ns} ns ({step_ms:+.1f} ms)"
        # A repeat is never a new timeline: rising candidates that reached the last stamp
        # would re-base onto it.
        if kind == h.TIME_REPEATED:
            return Refused(kind, detail)
        if state.candidate_ns is not None and stamp_ns > state.candidate_ns:
            state.candidates += 1
        else:
            state.candidates = 1
        state.candidate_ns = stamp_ns
        if state.candidates < self.rebase_after:
            return Refused(kind, detail)
        jump = stamp_ns - state.last_ns
        state = self._streams[stream] = _StreamTime(stamp_ns)
        self._newest = None  # the run's clock follows the new timeline
        self._admitted(state, stamp_ns, lead)
        return Rebased(
            f"{stream} re-based: its stamps jumped {_span(jump)} and {self.rebase_after}"
            " in a row agreed on the new timeline"
        )

    def now_ns(self) -> int | None:
        """The sensors' clock now: the newest admitted stamp plus the local time since."""
        if self._newest is None:
            return None
        stamp, admitted = self._newest
        return stamp + (self._monotonic_ns() - admitted)

    def _judge_lead(
        self, stream: str, state: _StreamTime, stamp_ns: int, lead: int
    ) -> Refused | Rebased | None:
        """Refused for a stamp leading the local clock by more than LEAD_JITTER_NS beyond the
        stream's recent lead; Rebased (its leads learned afresh) once refused ones agree."""
        step = lead - max(state.leads) if len(state.leads) >= LEAD_LEARNED else 0
        if step <= LEAD_JITTER_NS:
            state.lead_candidate_ns, state.lead_candidates = None, 0
            return None
        last = state.lead_candidate_ns
        if last is not None and abs(lead - last) <= LEAD_JITTER_NS:
            state.lead_candidates += 1
        else:
            state.lead_candidates = 1
        state.lead_candidate_ns = lead
        if state.lead_candidates < self.rebase_after:
            return Refused(
                h.TIME_FUTURE,
                f"stamp {stamp_ns} ns leads the local clock by {_span(step)} more than"
                f" {stream}'s stamps did (at most {_span(LEAD_JITTER_NS)} more)",
            )
        state.leads.clear()
        state.lead_candidate_ns, state.lead_candidates = None, 0
        return Rebased(
            f"{stream} re-based: its stamps lead the local clock by {_span(step)} more, and"
            f" {self.rebase_after} in a row agreed on it"
        )

    def _admitted(self, state: _StreamTime, stamp_ns: int, lead: int | None) -> None:
        if lead is not None:
            state.leads.append(lead)
        if self._newest is None or stamp_ns >= self._newest[0]:
            self._newest = (stamp_ns, self._monotonic_ns())


def for_source(live: bool, future_tolerance_ms: float | None = None) -> TimeSanity:
    """The time checks of a source: a live one's stamps are judged by the local clock too."""
    tolerance = FUTURE_TOLERANCE_NS if future_tolerance_ms is None else future_tolerance_ms * 1e6
    return TimeSanity(live=live, future_tolerance_ns=int(tolerance))


def _span(ns: int) -> str:
    """A signed duration told in the unit that reads best."""
    s = abs(ns) / 1e9
    sign = "-" if ns < 0 else ""
    if s < 1:
        return f"{sign}{s * 1e3:.0f} ms"
    if s < 3600:
        return f"{sign}{s:.1f} s"
    if s < 86400 * 365:
        return f"{sign}{s / 3600:.1f} h"
    return f"{sign}{s / (86400 * 365.25):.1f} years"
