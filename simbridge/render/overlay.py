"""What is drawn over the vehicle: the trail of its path and the setpoint as scene geoms, the
text (time, mode, key figures) on the image with Pillow."""
from __future__ import annotations

import numpy as np
import mujoco
from PIL import Image, ImageDraw, ImageFont

TRAIL_RGBA = np.array([1.0, 0.85, 0.1, 0.9], np.float32)
SETPOINT_RGBA = np.array([0.1, 0.9, 0.2, 0.55], np.float32)
_EYE3 = np.eye(3).flatten()


def _geom(scn):
    if scn.ngeom >= scn.maxgeom:
        return None
    g = scn.geoms[scn.ngeom]
    scn.ngeom += 1
    return g


def add_segment(scn, a, b, width: float, rgba) -> None:
    g = _geom(scn)
    if g is None:
        return
    mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), _EYE3, rgba)
    mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, width, np.asarray(a, float),
                         np.asarray(b, float))


def add_sphere(scn, pos, radius: float, rgba) -> None:
    g = _geom(scn)
    if g is None:
        return
    mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_SPHERE, np.array([radius, 0, 0], float),
                        np.asarray(pos, float), _EYE3, rgba)


def add_trail(scn, points: np.ndarray, width: float, max_segments: int = 600) -> None:
    """Segments through `points` (N x 3, NED), the newest max_segments."""
    pts = points[-(max_segments + 1):]
    n = len(pts)
    for i in range(n - 1):
        a, b = pts[i], pts[i + 1]
        if np.all(np.isfinite(a)) and np.all(np.isfinite(b)) and np.any(a != b):
            c = TRAIL_RGBA.copy()
            c[3] = 0.25 + 0.65 * (i + 1) / n
            add_segment(scn, a, b, width, c)


_FONT_CACHE: dict = {}


def font(size: int):
    f = _FONT_CACHE.get(size)
    if f is None:
        try:
            f = ImageFont.load_default(size=size)
        except TypeError:                      # Pillow < 10.1: the bitmap font
            f = ImageFont.load_default()
        _FONT_CACHE[size] = f
    return f


def draw_text(img: np.ndarray, lines: list[str], corner: str = "tl") -> np.ndarray:
    """Lines of text in a translucent box in a corner of an RGB image (returns a new array)."""
    h, w = img.shape[:2]
    size = max(8, h // 32)
    fnt = font(size)
    im = Image.fromarray(img)
    layer = Image.new("RGBA", im.size, (0, 0, 0, 0))
    dr = ImageDraw.Draw(layer)
    pad, gap = size // 2, size // 4
    boxes = [dr.textbbox((0, 0), s, font=fnt) for s in lines]
    bw = max((b[2] - b[0] for b in boxes), default=0) + 2 * pad
    bh = sum(size + gap for _ in lines) + 2 * pad - gap
    x0 = pad if corner.endswith("l") else w - bw - pad
    y0 = pad if corner.startswith("t") else h - bh - pad
    dr.rectangle((x0, y0, x0 + bw, y0 + bh), fill=(0, 0, 0, 120))
    y = y0 + pad
    for s in lines:
        dr.text((x0 + pad, y), s, font=fnt, fill=(255, 255, 255, 255))
        y += size + gap
    return np.asarray(Image.alpha_composite(im.convert("RGBA"), layer).convert("RGB"))
