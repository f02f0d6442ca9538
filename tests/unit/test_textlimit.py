"""The shared STATUSTEXT rate limiter (autopilot/mavlink/textlimit.py)."""
from __future__ import annotations

from autopilot.mavlink.textlimit import BURST, RATE_PER_S, REPEAT_S, TextLimiter

WARN, CRIT = 4, 2


def test_distinct_texts_a_burst_then_the_rate():
    lim = TextLimiter()
    sent = sum(lim.allow(WARN, f"Param: unknown parameter P{i}", 1, 0.0) for i in range(1000))
    assert sent == BURST
    t, sent = 0.0, 0
    for i in range(10_000):                       # 10 s of a 1 kHz flood
        t += 0.001
        sent += lim.allow(WARN, f"Param: unknown parameter Q{i}", 1, t)
    assert abs(sent - RATE_PER_S * 10) <= 1
    assert lim.suppressed == 11_000 - lim.sent


def test_repeats_suppressed_within_the_window():
    lim = TextLimiter()
    assert lim.allow(WARN, "Arm: throttle not low", 1, 0.0)
    assert not lim.allow(WARN, "Arm: throttle not low", 1, REPEAT_S * 0.5)
    assert lim.allow(WARN, "Arm: other reason", 1, REPEAT_S * 0.5)
    assert lim.allow(CRIT, "Arm: throttle not low", 1, REPEAT_S * 0.6)    # other severity
    assert lim.allow(WARN, "Arm: throttle not low", 1, REPEAT_S * 1.01)


def test_urgent_texts_not_crowded_out_by_a_flood_of_warnings():
    lim = TextLimiter()
    for i in range(500):
        lim.allow(WARN, f"noise {i}", 1, i * 0.001)
    assert lim.allow(CRIT, "GCS failsafe: RTL", 1, 0.5)
    assert lim.allow(0, "Flight terminated: motors stopped", 1, 0.5)


def test_long_text_costs_its_chunks():
    lim = TextLimiter(burst=5)
    assert lim.allow(WARN, "x" * 200, 4, 0.0)
    assert not lim.allow(WARN, "y" * 200, 4, 0.0)
    assert lim.allow(WARN, "short", 1, 0.0)


def test_suppressed_report_once_per_period():
    lim = TextLimiter(report_s=5.0)
    assert lim.report(0.0) is None
    for i in range(100):
        lim.allow(WARN, f"t{i}", 1, 0.0)
    r = lim.report(0.1)
    assert r is not None and r.startswith(f"{100 - BURST:.0f} STATUSTEXT suppressed")
    lim.allow(WARN, "t0", 1, 0.2)                    # a repeat: suppressed
    assert lim.report(1.0) is None                   # not again so soon
    assert lim.report(5.2).startswith("1 STATUSTEXT suppressed")
    assert lim.report(20.0) is None                  # nothing new
