"""Read the mission files ground stations write: QGroundControl `.plan` (JSON) and the
`QGC WPL 110` text format (QGC's and MAVProxy's `wp save`). Client-side only: no autopilot code.

Both become lists of `PlanItem` per plan type (0 mission, 1 fence, 2 rally) in MISSION_ITEM_INT
form (x/y degE7 for global frames). For the mission, item 0 is home (ArduPilot convention).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path


class PlanFileError(ValueError):
    pass


@dataclass(frozen=True)
class PlanItem:
    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    params: tuple[float, float, float, float]
    x: int
    y: int
    z: float


def _int_coord(v) -> int:
    v = float(v)
    return 0 if not math.isfinite(v) else int(round(v * 1e7))


def _nanf(v) -> float:
    return math.nan if v is None else float(v)


def read_wpl(text: str) -> list[PlanItem]:
    """`QGC WPL 110`: tab-separated seq current frame command p1 p2 p3 p4 lat lon alt autocont."""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    if not lines or not lines[0].startswith("QGC WPL 110"):
        raise PlanFileError("not a 'QGC WPL 110' file")
    items = []
    for n, ln in enumerate(lines[1:], 2):
        f = ln.split()
        if len(f) != 12:
            raise PlanFileError(f"line {n}: expected 12 fields, got {len(f)}")
        try:
            items.append(PlanItem(len(items), int(f[2]), int(f[3]), int(f[1]), int(f[11]),
                                  tuple(float(v) for v in f[4:8]), _int_coord(f[8]),
                                  _int_coord(f[9]), float(f[10])))
        except ValueError as exc:
            raise PlanFileError(f"line {n}: {exc}") from None
    return items


def write_wpl(items) -> str:
    out = ["QGC WPL 110"]
    for it in items:
        out.append("\t".join(str(v) for v in (
            it.seq, it.current, it.frame, it.command, *[f"{p:.8g}" for p in it.params],
            f"{it.x / 1e7:.7f}", f"{it.y / 1e7:.7f}", f"{it.z:.6g}", it.autocontinue)))
    return "\n".join(out) + "\n"


def read_plan(text: str) -> dict[int, list[PlanItem]]:
    """QGroundControl `.plan`: mission SimpleItems (+ home from plannedHomePosition), the
    geoFence polygons/circles and the rally points."""
    try:
        d = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PlanFileError(f"not JSON: {exc}") from None
    if d.get("fileType") != "Plan":
        raise PlanFileError("not a QGroundControl .plan file (fileType != Plan)")
    mission = d.get("mission", {})
    home = mission.get("plannedHomePosition") or [0, 0, 0]
    items = [PlanItem(0, 0, 16, 0, 1, (0.0, 0.0, 0.0, 0.0), _int_coord(home[0]),
                      _int_coord(home[1]), float(home[2]))]
    for raw in mission.get("items", []):
        if raw.get("type") != "SimpleItem":
            raise PlanFileError(f"item type {raw.get('type')!r} (survey/corridor) is not supported:"
                                " export it from QGroundControl as simple items")
        p = [_nanf(v) for v in (raw.get("params") or [])] + [math.nan] * 7
        items.append(PlanItem(len(items), int(raw.get("frame", 3)), int(raw["command"]), 0,
                              1 if raw.get("autoContinue", True) else 0, tuple(p[:4]),
                              _int_coord(p[4]) if math.isfinite(p[4]) else 0,
                              _int_coord(p[5]) if math.isfinite(p[5]) else 0,
                              p[6] if math.isfinite(p[6]) else 0.0))
    fence: list[PlanItem] = []
    gf = d.get("geoFence", {})
    for poly in gf.get("polygons", []):
        cmd = 5001 if poly.get("inclusion", True) else 5002
        verts = poly.get("polygon", [])
        for lat, lon in verts:
            fence.append(PlanItem(len(fence), 5, cmd, 0, 1, (float(len(verts)), 0, 0, 0),
                                  _int_coord(lat), _int_coord(lon), 0.0))
    for c in gf.get("circles", []):
        circ = c.get("circle", {})
        lat, lon = circ.get("center", [0, 0])
        fence.append(PlanItem(len(fence), 5, 5003 if c.get("inclusion", True) else 5004, 0, 1,
                              (float(circ.get("radius", 0)), 0, 0, 0), _int_coord(lat),
                              _int_coord(lon), 0.0))
    rally = [PlanItem(i, 6, 5100, 0, 1, (0, 0, 0, 0), _int_coord(p[0]), _int_coord(p[1]),
                      float(p[2]))
             for i, p in enumerate(d.get("rallyPoints", {}).get("points", []))]
    return {0: items, 1: fence, 2: rally}


def read_any(path: str | Path) -> dict[int, list[PlanItem]]:
    text = Path(path).read_text()
    if text.lstrip().startswith("QGC WPL"):
        return {0: read_wpl(text)}
    return read_plan(text)
