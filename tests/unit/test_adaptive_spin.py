"""sitl.spin.AdaptiveSpin: the lockstep peers poll only while polling catches the answer."""
from sitl.spin import AdaptiveSpin


def test_keeps_polling_while_it_catches_the_answer():
    s = AdaptiveSpin(3e-4, window=8, backoff=16)
    for _ in range(100):
        assert s.budget() == 3e-4
        s.note(True)
    assert s.switches == 0


def test_stops_polling_when_it_misses_then_probes_again():
    s = AdaptiveSpin(3e-4, window=8, backoff=16)
    for _ in range(8):
        s.note(False)
    assert s.budget() == 0.0 and s.switches == 1          # a busy machine: block instead
    for _ in range(15):
        s.note(False)
        assert s.budget() == 0.0
    s.note(False)
    assert s.budget() == 3e-4                              # back-off over: one probe window
    for _ in range(8):
        s.note(True)
    assert s.budget() == 3e-4 and s.switches == 1          # the probe caught: polling again


def test_half_caught_keeps_polling_and_zero_never_polls():
    s = AdaptiveSpin(5e-4, window=8)
    for k in range(8):
        s.note(k % 2 == 0)
    assert s.budget() == 5e-4
    z = AdaptiveSpin(0.0)
    for _ in range(100):
        z.note(True)
        assert z.budget() == 0.0
