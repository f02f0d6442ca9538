"""Choosing MuJoCo's OpenGL backend before mujoco is imported (it reads MUJOCO_GL once).

No display and nothing chosen: EGL (headless, works here). If EGL cannot make a context the
command-line tools run again with OSMesa (software) after a one-line message."""
from __future__ import annotations

import os
import sys

HEADLESS_FIRST, HEADLESS_FALLBACK = "egl", "osmesa"


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def choose_backend() -> str:
    """Set MUJOCO_GL (and PYOPENGL_PLATFORM for it) when unset and there is no display; the
    backend in force ('' = MuJoCo's default, GLFW on a display)."""
    gl = os.environ.get("MUJOCO_GL", "").strip().lower()
    if not gl and not has_display():
        gl = os.environ["MUJOCO_GL"] = HEADLESS_FIRST
    if gl in ("egl", "osmesa") and "PYOPENGL_PLATFORM" not in os.environ:
        os.environ["PYOPENGL_PLATFORM"] = gl
    if "mujoco" in sys.modules and gl:
        pass        # too late to change: mujoco chose at import; a failure is reported later
    return gl


def fallback_env() -> dict | None:
    """The environment to run again with when EGL failed (None: nothing left to try)."""
    if os.environ.get("MUJOCO_GL", "").lower() != HEADLESS_FIRST:
        return None
    env = dict(os.environ, MUJOCO_GL=HEADLESS_FALLBACK, PYOPENGL_PLATFORM=HEADLESS_FALLBACK)
    return env
