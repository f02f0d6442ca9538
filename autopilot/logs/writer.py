"""The file handling every log shares: open once, never raise into the loop, disable on error."""
from __future__ import annotations

import sys

FLUSH_EVERY_S = 1.0


class SafeWriter:
    """A binary file that turns itself off (with a warning) instead of raising."""

    label = "log"

    def _open(self, path, buffering: int) -> None:
        self.warnings: list[str] = []
        try:
            self._f = open(path, "wb", buffering=buffering)
        except OSError as exc:
            self._f = None
            self._warn(f"{self.label} disabled: cannot open {path}: {exc}")

    @property
    def enabled(self) -> bool:
        return self._f is not None

    def _warn(self, text: str) -> None:
        self.warnings.append(text)
        print(f"autopilot: {text}", file=sys.stderr)

    def flush(self) -> None:
        if self._f is not None:
            try:
                self._f.flush()
            except Exception as exc:
                self._disable(f"{self.label} disabled after flush error: {exc}")

    def _disable(self, text: str) -> None:
        f, self._f = self._f, None
        self._warn(text)
        try:
            if f is not None:
                f.close()
        except Exception:
            pass

    def close(self) -> None:
        f, self._f = self._f, None
        if f is not None:
            try:
                f.close()
            except Exception as exc:
                self._warn(f"{self.label} close failed: {exc}")
