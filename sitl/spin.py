"""How long a lockstep peer polls its non-blocking socket before blocking in `select`.

Polling catches an answer a few microseconds after it arrives; a blocking wait pays the
kernel's wake-up (~75 us on the reference machine) but leaves the core to others. Polling pays
only while the other process answers within the window, i.e. while it has a core of its own:
on a machine busier than its cores (a campaign running several SITLs, a CI runner shared with
other jobs) the poller burns the time slice its peer needs. Measured on a 2-core machine at load
~7, OS4 with the EKF, two processes at --speedup 0: 0.7x real time polling (0.5 ms autopilot,
0.3 ms simbridge), 3.3x blocking, half the CPU seconds per simulated second.

`AdaptiveSpin` keeps the poll window only while it pays: after each window of `window` waits, if
fewer than half were answered inside the poll window, polling stops for `backoff` waits, then
one window probes again. Timing only: which frame is stepped and what it computes never depend
on it (determinism holds).
"""
from __future__ import annotations


class AdaptiveSpin:
    def __init__(self, spin_s: float, window: int = 64, backoff: int = 1024):
        self.spin_s = float(spin_s)
        self.window, self.backoff = int(window), int(backoff)
        self._n = 0            # waits in the current window (or left in the back-off)
        self._hits = 0
        self._on = self.spin_s > 0.0
        self.switches = 0      # times polling was switched off (diagnostics)

    def budget(self) -> float:
        """Seconds to poll before blocking, for the next wait."""
        return self.spin_s if self._on else 0.0

    def note(self, caught: bool) -> None:
        """The last wait ended within the poll window (caught) or needed a blocking wait."""
        if self.spin_s <= 0.0:
            return
        self._n += 1
        if self._on:
            self._hits += caught
            if self._n >= self.window:
                if 2 * self._hits < self._n:
                    self._on = False
                    self.switches += 1
                self._n = self._hits = 0
        elif self._n >= self.backoff:
            self._on = True
            self._n = self._hits = 0
