"""One rate limiter for every STATUSTEXT the vehicle sends (GcsService.statustext).

A flood of bad requests must get the protocol's answer each time (PARAM_ERROR, COMMAND_ACK,
MISSION_ACK, ...) but not a STATUSTEXT each time: that would make the vehicle an amplifier for
anyone flooding the link, and bury the texts that matter. ArduPilot bounds its texts by a small
queue drained at link bandwidth and by per-message throttles; here, the same bound in one place:

- a repeat of the same text (same severity and words) within `REPEAT_S` of the last time it was
  sent is suppressed;
- the rest spends from a token bucket: `RATE_PER_S` messages per second, bursts of `BURST`
  (a text longer than 50 characters costs one token per STATUSTEXT chunk). Texts of severity
  CRITICAL and above (failsafes, flight termination, motor failures, arming refusals) spend from
  their own bucket of the same size, so a flood of warnings cannot crowd them out;
- what was suppressed is reported once per `REPORT_S` ("N STATUSTEXT suppressed").

So under any flood at most about (2 RATE_PER_S + 1 / REPORT_S) texts per second go out, after
an initial burst of at most 2 BURST.
"""
from __future__ import annotations

RATE_PER_S = 5.0
BURST = 20.0
REPEAT_S = 2.0
REPORT_S = 5.0
MAX_REMEMBERED = 256          # distinct texts remembered for the repeat check
CRITICAL = 2                  # MAV_SEVERITY_CRITICAL; lower numbers are more severe


class _Bucket:
    __slots__ = ("rate", "burst", "tokens", "t")

    def __init__(self, rate: float, burst: float):
        self.rate, self.burst = float(rate), float(burst)
        self.tokens, self.t = float(burst), None

    def take(self, n: float, now: float) -> bool:
        if self.t is not None:
            self.tokens = min(self.burst, self.tokens + max(0.0, now - self.t) * self.rate)
        self.t = now
        if self.tokens >= n:
            self.tokens -= n
            return True
        return False


class TextLimiter:
    """`allow(severity, text, cost, now)`: may this text go out now? `report(now)`: the
    "suppressed" summary text when one is due, else None. Counters: `sent`, `suppressed`."""

    def __init__(self, rate_per_s: float = RATE_PER_S, burst: float = BURST,
                 repeat_s: float = REPEAT_S, report_s: float = REPORT_S):
        self.repeat_s = float(repeat_s)
        self.report_s = float(report_s)
        self._normal = _Bucket(rate_per_s, burst)
        self._urgent = _Bucket(rate_per_s, burst)
        self._last_sent: dict[tuple, float] = {}
        self._unreported = 0
        self._last_report = None
        self.sent = 0
        self.suppressed = 0

    def allow(self, severity: int, text: str, cost: int, now: float) -> bool:
        key = (int(severity), text)
        t = self._last_sent.get(key)
        if t is not None and now - t < self.repeat_s:
            return self._drop()
        bucket = self._urgent if severity <= CRITICAL else self._normal
        if not bucket.take(max(1, int(cost)), now):
            return self._drop()
        self._last_sent.pop(key, None)
        self._last_sent[key] = now
        if len(self._last_sent) > MAX_REMEMBERED:
            self._last_sent.pop(next(iter(self._last_sent)))
        self.sent += 1
        return True

    def _drop(self) -> bool:
        self.suppressed += 1
        self._unreported += 1
        return False

    def report(self, now: float) -> str | None:
        if not self._unreported:
            return None
        if self._last_report is not None and now - self._last_report < self.report_s:
            return None
        n, self._unreported = self._unreported, 0
        self._last_report = now
        return f"{n} STATUSTEXT suppressed (rate limit)"


__all__ = ["TextLimiter", "RATE_PER_S", "BURST", "REPEAT_S", "REPORT_S"]
