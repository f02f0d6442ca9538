"""`sitl --viewer`: MuJoCo's interactive viewer (mujoco.viewer, passive mode) on the live
simulation.

The viewer shows the render model (the physics' MJCF plus the looks), its own MjModel/MjData,
posed from each stepped frame's JSON state (position, quaternion, "servos", "rpm", "joints"
angles, "surfaces") exactly as a
log record would pose it: the simulation's MjData is never handed to the viewer, so nothing the
viewer does (dragging, pausing, its own physics keys) can change the simulation. The server calls
`after_frame` after the frame's reply is sent, at most MAX_RATE_HZ times per wall second."""
from __future__ import annotations

import threading
import time

from simbridge.render import gl
from simbridge.render.looks import PoseSample

MAX_RATE_HZ = 60.0
CLOSE_WAIT_S = 2.0


def sample_from_state(state: dict) -> PoseSample:
    """A PoseSample of one simbridge JSON state dict (sitl.jsonlink keys)."""
    joints = state.get("joints") or {}
    angles = joints.get("angle") if isinstance(joints, dict) else None
    kind_fields = {"joint_angle_rad": tuple(angles)} if angles else {}
    if state.get("surfaces"):
        kind_fields["surface_angle_rad"] = tuple(state["surfaces"])
    return PoseSample(float(state.get("timestamp", 0.0)), tuple(state["position"]),
                      tuple(state["quaternion"]), tuple(state.get("servos") or ()),
                      tuple(state.get("rpm") or ()), kind_fields=kind_fields)


class LiveViewer:
    def __init__(self, af, launch=None, clock=time.monotonic, max_rate_hz: float = MAX_RATE_HZ):
        from simbridge.render.scene import Poser, build_render_model
        model = build_render_model(af, 1280, 960)
        self.poser = Poser(af, model)
        if launch is None:
            import mujoco.viewer
            launch = mujoco.viewer.launch_passive
        before = set(threading.enumerate())
        self.handle = launch(model, self.poser.data)
        self._threads = [t for t in threading.enumerate() if t not in before]   # its UI thread
        self.clock, self.period, self.next = clock, 1.0 / max_rate_hz, 0.0
        self.synced = 0

    @property
    def running(self) -> bool:
        return self.handle is not None and self.handle.is_running()

    def after_frame(self, state: dict) -> None:
        now = self.clock()
        if now < self.next or self.handle is None:
            return
        self.next = now + self.period
        if not self.handle.is_running():
            self.close()
            return
        s = sample_from_state(state)
        with self.handle.lock():
            self.poser.pose(s)
        self.handle.sync()
        self.synced += 1

    def close(self) -> None:
        h, self.handle = self.handle, None
        if h is not None:
            try:
                h.close()
                for t in self._threads:      # it must let go of GL and X before we exit
                    t.join(CLOSE_WAIT_S)
            except Exception:
                pass


def open_viewer(af, say) -> LiveViewer | None:
    """The live viewer, or None after one line to `say` saying why not."""
    if not gl.has_display():
        say("--viewer: no display (DISPLAY/WAYLAND_DISPLAY unset); running without the viewer")
        return None
    try:
        return LiveViewer(af)
    except Exception as exc:
        say(f"--viewer: cannot open MuJoCo's viewer ({exc}); running without it")
        return None
