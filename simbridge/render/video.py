"""Render a `.flight` log to MP4 (imageio-ffmpeg, H.264) or GIF: the airframe's model posed from
the logged truth (or estimate), a camera, the trail, the setpoint, and a text overlay.

Frame k of the video shows log time t0 + k * speed / fps (the last record at or before it), so a
range of D seconds gives floor(D * fps / speed) frames. Import this only after the GL backend is
chosen (simbridge.render.gl.choose_backend; the CLI does it)."""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from simbridge.render import camera as cam
from simbridge.render.overlay import SETPOINT_RGBA, add_segment, add_sphere, add_trail, draw_text
from simbridge.render.scene import Poser, build_render_model
from simbridge.render.track import FramePlan, Track

TRAIL_DT_S = 0.1
QUALITY = {"fast": (0, 0), "good": (1, 4)}      # (shadows, multisamples)
POSITION_KIND = 3          # SetpointKind.POSITION


class GLUnavailable(RuntimeError):
    """MuJoCo could not make an OpenGL context with the backend in force."""


@dataclass
class RenderOptions:
    start_s: float | None = None
    end_s: float | None = None
    speed: float = 1.0
    fps: float = 30.0
    width: int = 640
    height: int = 480
    camera: str = "chase"
    side_by_side: bool = False
    trail_s: float = 60.0
    airframe: str | None = None
    quiet: bool = False
    quality: str = "fast"          # fast: no shadows, no multisampling; good: both (~3x slower)


@dataclass
class RenderResult:
    path: Path
    frames: int
    width: int
    height: int
    seconds: float

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else math.inf


def iter_poses(track: Track, plan: FramePlan, poser: Poser, source: str = "truth"):
    """(frame number, record index, posed MjData) for every frame of the plan."""
    for k, i in enumerate(track.index(plan.times())):
        yield k, int(i), poser.pose(track.sample(int(i), source))


def mode_namer(af):
    try:
        from autopilot.commander.vehicles import mode_table_for
        table = mode_table_for(af.vehicle)
        return lambda n: table.name(int(n))
    except Exception:
        return lambda n: f"mode {int(n)}"


def _rpy_deg(q) -> tuple[float, float, float]:
    w, x, y, z = (float(v) for v in q)
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    return math.degrees(roll), math.degrees(pitch), math.degrees(cam.yaw_of(q))


def _quat_angle_deg(a, b) -> float:
    d = abs(float(np.dot(np.asarray(a, float), np.asarray(b, float))))
    return math.degrees(2 * math.acos(min(1.0, d)))


def figures(r, mode_name, names) -> list[str]:
    """The overlay's key figures of one record."""
    pos, vel = np.asarray(r["true_pos"], float), np.asarray(r["true_vel"], float)
    lines = [f"t {float(r['time_s']):7.2f} s",
             f"{mode_name(r['mode'])}  {'ARMED' if r['armed'] else 'disarmed'}"]
    if int(r["sp_kind"]) == POSITION_KIND:
        err = np.asarray(r["sp_pos"], float) - pos
        if not r["sp_use_pos_xy"]:
            err[:2] = 0.0
        if not r["sp_use_pos_z"]:
            err[2] = 0.0
        lines.append(f"pos err {float(np.linalg.norm(err)):.2f} m")
    lines.append(f"alt {-pos[2]:.1f} m  gs {math.hypot(vel[0], vel[1]):.1f} m/s")
    if "airspeed" in names and math.isfinite(float(r["airspeed"])):   # NaN: no pitot / no sample yet
        lines.append(f"airspeed {float(r['airspeed']):.1f} m/s")
    ro, pi, ya = _rpy_deg(r["true_q"])
    lines.append(f"r {ro:+4.0f} p {pi:+4.0f} y {ya:+4.0f} deg")
    return lines


class _Writer:
    def __init__(self, path: Path, fps: float):
        import imageio.v2 as iio
        self.gif = path.suffix.lower() == ".gif"
        if self.gif:
            self.w = iio.get_writer(path, mode="I", duration=1000.0 / fps, loop=0)
        else:
            self.w = iio.get_writer(path, format="FFMPEG", fps=fps, codec="libx264", quality=7,
                                    pixelformat="yuv420p", macro_block_size=2,
                                    ffmpeg_log_level="error")

    def add(self, img: np.ndarray) -> None:
        self.w.append_data(img)

    def close(self) -> None:
        self.w.close()


def make_renderer(model, height: int, width: int) -> mujoco.Renderer:
    try:
        return mujoco.Renderer(model, height, width, max_geom=4000)
    except Exception as exc:          # no context (EGL/OSMesa missing, no display for GLFW)
        import os
        raise GLUnavailable(f"MuJoCo cannot render (MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r}): "
                            f"{exc}") from exc


def render_log(log_path, out_path, opts: RenderOptions = RenderOptions()) -> RenderResult:
    """Write the video of `log_path` to `out_path` (.mp4 or .gif); progress on stderr."""
    out_path = Path(out_path)
    if out_path.suffix.lower() not in (".mp4", ".gif"):
        raise ValueError(f"{out_path}: the video must be .mp4 or .gif")
    w, h = int(opts.width), int(opts.height)
    if w < 64 or h < 64 or w % 2 or h % 2:
        raise ValueError(f"size {w}x{h}: width and height must be even and >= 64")
    track = Track(log_path, opts.airframe)
    plan = track.plan(opts.start_s, opts.end_s, opts.fps, opts.speed)
    af = track.af
    panels = ["truth", "estimate"] if opts.side_by_side else ["truth"]
    pw = w // len(panels) if not opts.side_by_side else (w // 2) // 2 * 2
    model = build_render_model(af, pw, h)
    if opts.quality not in QUALITY:
        raise ValueError(f"quality {opts.quality!r}: one of {', '.join(QUALITY)}")
    shadows, samples = QUALITY[opts.quality]
    model.light_castshadow[:] = shadows
    model.vis.quality.offsamples = samples
    renderer = make_renderer(model, h, pw)
    posers = [Poser(af, model) for _ in panels]
    vopt = mujoco.MjvOption()
    vopt.sitegroup[:] = 0                      # the physics' rotor sites: the looks draw rotors
    rec, t = track.rec, track.t
    i0 = int(track.index([plan.t0])[0])
    camera = cam.Camera(opts.camera, af.arm_length_m, rec["true_pos"][i0], rec["true_q"][i0])
    trail_t = np.arange(plan.t0, plan.t1 + 1e-9, TRAIL_DT_S)
    trail_p = np.asarray(rec["true_pos"][track.index(trail_t)], float)
    n_trail = max(1, int(opts.trail_s / TRAIL_DT_S))
    width_trail = max(0.004, 0.02 * af.arm_length_m)
    sp_radius = max(0.03, 0.18 * af.arm_length_m)
    name_of = mode_namer(af)
    names = track.names
    writer = _Writer(out_path, opts.fps)
    say = (lambda s: None) if opts.quiet else (lambda s: print(s, file=sys.stderr, flush=True))
    n = plan.n_frames
    say(f"sitl-render: {track.path.name} ({af.name}) {plan.t0:.2f}..{plan.t1:.2f} s x{plan.speed:g}"
        f" -> {out_path} ({n} frames {w}x{h} at {plan.fps:g} fps, {opts.camera} camera)")
    if posers[0].unposed:
        say(f"sitl-render: no look for {', '.join(posers[0].unposed)} yet: drawn at rest")
    for kind, missing in posers[0].missing_fields(names).items():
        say(f"sitl-render: this log (version {track.header.get('version')}) has no "
            f"{', '.join(missing)}: {kind} drawn at rest")
    t_start = time.perf_counter()
    last_note = t_start
    try:
        for k, i in enumerate(track.index(plan.times())):
            i = int(i)
            r = rec[i]
            eye, target, up = camera.frame(float(t[i]), r["true_pos"], r["true_vel"])
            imgs = []
            for pn, (src, poser) in enumerate(zip(panels, posers)):
                data = poser.pose(track.sample(i, src))
                renderer.update_scene(data, camera=-1, scene_option=vopt)
                scn = renderer.scene
                cam.apply(scn, eye, target, up)
                j = int(np.searchsorted(trail_t, float(t[i]), side="right"))
                add_trail(scn, np.vstack([trail_p[:j], np.asarray(r["true_pos"], float)]),
                          width_trail, n_trail)
                if int(r["sp_kind"]) == POSITION_KIND and r["sp_use_pos_xy"]:
                    sp = np.asarray(r["sp_pos"], float)
                    add_sphere(scn, sp, sp_radius, SETPOINT_RGBA)
                    add_segment(scn, sp, r["true_pos"], 0.3 * width_trail, SETPOINT_RGBA)
                img = renderer.render()
                if src == "truth":
                    img = draw_text(img, figures(r, name_of, names))
                    if opts.side_by_side:
                        img = draw_text(img, ["truth"], "bl")
                else:
                    e = float(np.linalg.norm(np.asarray(r["est_pos"], float) -
                                             np.asarray(r["true_pos"], float)))
                    img = draw_text(img, [f"error {e:.2f} m",
                                          f"{_quat_angle_deg(r['est_q'], r['true_q']):.1f} deg"])
                    img = draw_text(img, ["estimate"], "bl")
                imgs.append(img)
            frame = imgs[0] if len(imgs) == 1 else np.hstack(imgs)
            if frame.shape[1] != w:                            # odd panel split: pad
                frame = np.pad(frame, ((0, 0), (0, w - frame.shape[1]), (0, 0)))
            writer.add(frame)
            now = time.perf_counter()
            if now - last_note > 2.0:
                last_note = now
                say(f"sitl-render: {k + 1}/{n} frames ({(k + 1) / (now - t_start):.1f} fps)")
    finally:
        writer.close()
        renderer.close()
    dt = time.perf_counter() - t_start
    res = RenderResult(out_path, n, w, h, dt)
    say(f"sitl-render: wrote {out_path}: {n} frames {w}x{h} in {dt:.1f} s ({res.fps:.1f} fps)")
    return res
