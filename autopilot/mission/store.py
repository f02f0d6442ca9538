"""The three plans (mission, fence, rally), replaced atomically and persisted in the state dir.

An upload builds a complete new list and swaps it in with one `replace()`; a failed or cancelled
upload leaves the old plan untouched (ArduPilot is not atomic here; we are). Storage is one JSON
file per plan type written with the same temp-file + rename as the parameters.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

from autopilot.mission.items import MissionItem, MissionType, mission_id
from autopilot.params.store import atomic_write_text, remove_stale_temps

FILES = {MissionType.MISSION: "mission.json", MissionType.FENCE: "fence.json",
         MissionType.RALLY: "rally.json"}
MAX_ITEMS = 2000     # per plan; larger uploads get MAV_MISSION_NO_SPACE


class MissionStore:
    def __init__(self, state_dir: Path | None = None):
        self.state_dir = Path(state_dir) if state_dir else None
        self._plans: dict[int, tuple[MissionItem, ...]] = {t: () for t in MissionType}
        self._ids: dict[int, int] = {t: 0 for t in MissionType}
        self._listeners: list[Callable[[int], None]] = []
        self.load_warnings: list[str] = []
        if self.state_dir:
            for t in MissionType:
                remove_stale_temps(self._path(t))
                self._load(t)

    def items(self, mission_type: int) -> tuple[MissionItem, ...]:
        return self._plans.get(int(mission_type), ())

    def count(self, mission_type: int) -> int:
        return len(self.items(mission_type))

    def plan_id(self, mission_type: int) -> int:
        return self._ids.get(int(mission_type), 0)

    def on_change(self, cb: Callable[[int], None]) -> None:
        """cb(mission_type) after every replace (the executor restarts its plan)."""
        self._listeners.append(cb)

    def replace(self, mission_type: int, items) -> int:
        """Swap in a complete new plan (seq must be 0..n-1); returns its new id. The file is
        written (atomically) before the plan in memory changes: ValueError / OSError -> both
        stay as they were."""
        t = MissionType(int(mission_type))
        items = tuple(items)
        for i, it in enumerate(items):
            if it.seq != i:
                raise ValueError(f"item {i} has seq {it.seq}")
        if len(items) > MAX_ITEMS:
            raise ValueError("too many items")
        self._save(t, items)          # first: a failed write (OSError) leaves the old plan
        self._plans[t] = items
        self._ids[t] = mission_id(items)
        for cb in self._listeners:
            cb(int(t))
        return self._ids[t]

    def clear(self, mission_type: int) -> None:
        self.replace(mission_type, ())

    def _path(self, t: int) -> Path | None:
        return self.state_dir / FILES[MissionType(t)] if self.state_dir else None

    def _save(self, t: int, items) -> None:
        p = self._path(t)
        if p is None:
            return
        atomic_write_text(p, json.dumps({"mission_type": int(t),
                                         "items": [it.to_dict() for it in items]},
                                        allow_nan=True))

    def _load(self, t: int) -> None:
        p = self._path(t)
        if p is None or not p.exists():
            return
        try:
            raw = json.loads(p.read_text())
            items = tuple(MissionItem.from_dict(d) for d in raw["items"])
            for i, it in enumerate(items):
                if it.seq != i or int(it.mission_type) != int(t):
                    raise ValueError(f"bad item {i}")
        except (OSError, ValueError, KeyError, TypeError) as exc:
            self.load_warnings.append(f"{p.name}: ignored ({exc})")
            return
        self._plans[t] = items
        self._ids[t] = mission_id(items)
