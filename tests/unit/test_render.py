"""The flight renderer (simbridge/render, `sitl-render`) and the live viewer's hook: headless.

Videos are rendered by the CLI in a subprocess (MuJoCo picks its GL backend at import: the CLI
chooses EGL without a display) and decoded with imageio, the library that wrote them."""
from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from autopilot.logs import read_flight_log
from tests.unit import render_flights

imageio = pytest.importorskip("imageio.v2")
pytest.importorskip("imageio_ffmpeg")

W, H = 320, 240


def render(log, out, *args) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [os.getcwd(), *filter(None, [os.environ.get("PYTHONPATH")])]))
    return subprocess.run([sys.executable, "-m", "simbridge.render.cli", str(log), "-o", str(out),
                           *args], env=env, capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def os4_log(tmp_path_factory):
    return render_flights.os4_flight(tmp_path_factory.mktemp("os4"))


@pytest.fixture(scope="module")
def biotetra_log(tmp_path_factory):
    return render_flights.biotetra_turn(tmp_path_factory.mktemp("biotetra"))


def decode(path) -> list[np.ndarray]:
    """Every frame, decoded by imageio (its ffmpeg reader has no length: no list())."""
    with imageio.get_reader(path) as r:
        return [f for f in r]


def _hub_pixels(img: np.ndarray) -> np.ndarray:
    """Mask of the hub's orange (VEHICLE_RGBA, shaded)."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (r > 120) & (r > g + 50) & (g > b + 20) & (b < 90)


def test_os4_video_plays_with_the_vehicle_in_view(os4_log, tmp_path):
    """3 s of an OS4 flight moving to a new point: the MP4 decodes, 30 fps x 3 s = 90 frames,
    every frame differs from the one before (the vehicle moves, the chase camera with it), and
    the hub's orange is at the frame centre in every frame."""
    _, rec = read_flight_log(os4_log)
    t = rec["time_s"]
    window = (t >= 5.5) & (t <= 8.5)
    speed = np.linalg.norm(rec["true_vel"][window], axis=1)
    assert speed.min() > 0.5, "the test flight must move in the rendered window"
    out = tmp_path / "os4.mp4"
    p = render(os4_log, out, "--start", "5.5", "--end", "8.5", "--size", f"{W}x{H}")
    assert p.returncode == 0, p.stderr
    assert "wrote" in p.stderr and "fps" in p.stderr
    frames = decode(out)
    assert len(frames) == 90
    assert frames[0].shape == (H, W, 3)
    diffs = [np.abs(a.astype(int) - b.astype(int)).mean() for a, b in zip(frames, frames[1:])]
    assert min(diffs) > 0.05, min(diffs)
    cy, cx, r = H // 2, W // 2, H // 10
    for k, f in enumerate(frames):
        centre = _hub_pixels(f[cy - r:cy + r, cx - r:cx + r])
        assert centre.sum() >= 20, f"frame {k}: vehicle not at the centre ({centre.sum()} px)"
    # and not everywhere: the hub is a small part of the picture
    assert _hub_pixels(frames[45]).mean() < 0.1


def test_gif_side_by_side_and_cameras(os4_log, tmp_path):
    """GIF output, the side-by-side layout and the other cameras produce what they say."""
    out = tmp_path / "os4.gif"
    p = render(os4_log, out, "--start", "6", "--end", "6.5", "--size", "320x240", "--fps", "10",
               "--side-by-side", "--camera", "top", "-q")
    assert p.returncode == 0, p.stderr
    frames = decode(out)
    assert len(frames) == 5 and frames[0].shape[:2] == (240, 320)
    left, right = frames[2][:, :160], frames[2][:, 160:]
    assert _hub_pixels(left).sum() > 0 and _hub_pixels(right).sum() > 0
    p = render(os4_log, tmp_path / "fixed.mp4", "--start", "6", "--end", "6.5", "--size",
               "160x120", "--camera", "fixed", "-q")
    assert p.returncode == 0, p.stderr


def test_cli_refuses_bad_input(os4_log, tmp_path):
    assert render(tmp_path / "none.flight", tmp_path / "x.mp4").returncode == 2
    assert render(os4_log, tmp_path / "x.avi").returncode == 2
    assert render(os4_log, tmp_path / "x.mp4", "--start", "100").returncode == 2
    assert render(os4_log, tmp_path / "x.mp4", "--size", "321x240").returncode == 2


def test_biotetra_turn_poses_follow_the_logged_servo_angles(biotetra_log):
    """The posed render model's hinge joints equal the log's measured servo angles at every
    sampled video frame, and each propeller's axis is the airframe's rotor axis turned by its
    hinge at those angles and by the body attitude (sitl Hinge.rotation), through the 360 deg
    turn (the servos of modules 2 and 4 go round once)."""
    import mujoco
    from simbridge.render.scene import Poser, build_render_model
    from simbridge.render.track import Track
    from simbridge.render.video import iter_poses
    from sitl.components import hinge_angles, servo_axes
    from sitl.geometry import quat_to_rot

    tr = Track(biotetra_log)
    af = tr.af
    model = build_render_model(af)
    poser = Poser(af, model)
    refs = servo_axes(af.hinges)
    names = [f"{af.hinges[r.hinge].name}_{r.axis.name}" for r in refs]
    adr = [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)]
           for n in names]
    plan = tr.plan(render_flights.TURN_START_S, None, fps=5.0)
    checked, seen = 0, []
    for k, i, data in iter_poses(tr, plan, poser):
        logged = tr.rec["servo_angle"][i][:len(refs)]
        assert np.all(np.isfinite(logged))
        assert [data.qpos[a] for a in adr] == [float(x) for x in logged], f"frame {k}"
        seen.append(np.asarray(logged, float))
        rot = np.array(quat_to_rot(*tr.rec["true_q"][i])).reshape(3, 3)
        per_hinge = hinge_angles(af.hinges, logged)
        for n, rt in enumerate(af.rotors):
            h = af.hinge(rt.mount)
            expect = rot @ h.rotation(per_hinge[af.hinges.index(h)]) @ np.asarray(rt.axis_frd)
            bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"look_prop{n}")
            axis = data.xmat[bid].reshape(3, 3)[:, 2]
            assert np.allclose(axis, expect, atol=1e-6), (k, n, axis, expect)
        checked += 1
    assert checked == plan.n_frames >= 40
    seen = np.array(seen)
    travel = np.degrees(seen.max(axis=0) - seen.min(axis=0))
    assert travel.max() > 340, travel          # a servo went (nearly) all the way round


def test_log_has_the_actuator_truth(biotetra_log):
    h, rec = read_flight_log(biotetra_log)
    assert h["version"] == 4
    assert np.all(np.isnan(rec["joint_angle"]))          # no arm
    assert {"servo_angle", "servo_cmd", "rotor_speed_meas"} <= set(rec.dtype.names)
    assert np.all(np.isfinite(rec["servo_angle"][:, :8])) and np.all(np.isnan(rec["servo_angle"][:, 8:]))
    flying = rec["armed"] & (rec["time_s"] > 3.0)
    assert np.all(rec["rotor_speed_meas"][flying, :4] > 100.0)
    assert h["meta"]["airframe"] == "biotetra"


def test_overlay_shows_airspeed_only_when_there_is_one(biotetra_log):
    """Version 4 logs carry `airspeed` for every airframe (NaN without a pitot): the overlay
    shows the figure only where it is finite."""
    from simbridge.render.video import figures
    _, rec = read_flight_log(biotetra_log)
    names = set(rec.dtype.names)
    r = rec[len(rec) // 2]
    assert np.isnan(r["airspeed"])                        # the BioTetra has no pitot
    assert not any(l.startswith("airspeed") for l in figures(r, str, names))
    r = r.copy()
    r["airspeed"] = 13.75
    assert "airspeed 13.8 m/s" in figures(r, str, names)


@pytest.fixture(scope="module")
def hexarm_log(tmp_path_factory):
    return render_flights.hexarm_reach(tmp_path_factory.mktemp("hexarm"))


def test_hexarm_poses_follow_the_logged_joint_angles(hexarm_log):
    """hexarm_ideal reaching (joints to (0.6, -0.9) rad and back): the log carries the measured
    joint angles (version 3 `joint_angle`, NaN past the arm's 2 joints), the posed render
    model's arm joints equal them at every sampled video frame, and the posed arm tip is where
    the airframe's own kinematics (sitl Arm.points_frd) put it at those angles."""
    import mujoco
    from simbridge.components.arm import TIP_SITE, body_name
    from simbridge.render.scene import Poser, build_render_model
    from simbridge.render.track import Track
    from simbridge.render.video import iter_poses
    from sitl.geometry import quat_to_rot

    tr = Track(hexarm_log)
    af = tr.af
    arm = af.component("arm")
    assert tr.header["version"] == 4 and arm.n == 2
    ja = tr.rec["joint_angle"]
    assert np.all(np.isfinite(ja[:, :2])) and np.all(np.isnan(ja[:, 2:]))
    model = build_render_model(af)
    poser = Poser(af, model)
    assert "arm" not in poser.unposed and not poser.missing_fields(tr.names)
    adr = [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, body_name(k))]
           for k in arm.links]
    tip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, TIP_SITE)
    plan = tr.plan(render_flights.REACH_START_S, None, fps=10.0)
    checked, seen = 0, []
    for k, i, data in iter_poses(tr, plan, poser):
        logged = ja[i][:2]
        assert [data.qpos[a] for a in adr] == [float(x) for x in logged], f"frame {k}"
        seen.append(np.asarray(logged, float))
        rot = np.array(quat_to_rot(*tr.rec["true_q"][i])).reshape(3, 3)
        expect = np.asarray(tr.rec["true_pos"][i], float) + rot @ np.asarray(
            arm.points_frd(np.asarray(logged, float))[1][-1], float)
        assert np.allclose(data.site_xpos[tip], expect, atol=1e-5), (k, data.site_xpos[tip], expect)
        checked += 1
    assert checked == plan.n_frames >= 30
    seen = np.array(seen)
    assert seen[:, 0].max() > 0.5 and seen[:, 1].min() < -0.8, (seen.max(0), seen.min(0))


def test_a_log_without_joint_angles_renders_the_arm_at_rest(hexarm_log, tmp_path):
    """A version-2 log (the header and records without `joint_angle`): the renderer reads it,
    poses the arm at rest and says so."""
    from autopilot.logs.flight_log import read_header
    h, off = read_header(hexarm_log)
    _, rec = read_flight_log(hexarm_log)
    old = [f for f in h["fields"] if f["name"] != "joint_angle"]
    names = [f["name"] for f in old]
    v2 = rec[names]
    dt = np.dtype([(n, v2.dtype.fields[n][0]) for n in names])
    h2 = dict(h, version=2, fields=old, record_size=dt.itemsize)
    path = tmp_path / "v2.flight"
    import json
    path.write_bytes(json.dumps(h2).encode() + b"\n" + v2.astype(dt).tobytes())
    from simbridge.render.track import Track
    tr = Track(path)
    assert tr.joint is None and tr.sample(0).kind_fields.get("joint_angle_rad") is None
    p = render(path, tmp_path / "v2.gif", "--start", "5", "--end", "5.3", "--size", "160x120",
               "--fps", "10")
    assert p.returncode == 0, p.stderr
    assert "has no joint_angle: arm drawn at rest" in p.stderr
    p = render(hexarm_log, tmp_path / "v3.gif", "--start", "5", "--end", "5.3", "--size",
               "160x120", "--fps", "10")
    assert p.returncode == 0, p.stderr
    assert "at rest" not in p.stderr


@pytest.fixture(scope="module")
def tiltrotor_log(tmp_path_factory):
    return render_flights.tiltrotor_dash(tmp_path_factory.mktemp("tiltrotor"))


def test_tiltrotor_flaps_follow_the_logged_surface_angles(tiltrotor_log):
    """tiltrotor dashing forward: the log carries the measured control-surface deflections
    (version 4 `surface_angle`, ascending channel: both ailerons, elevator, rudder; NaN past
    them), the posed render model's flap hinges equal them at every sampled video frame, and
    each flap's trailing edge points where the deflection turns it: -c rotated by delta about
    the span axis (toward +n for delta > 0), times the body attitude."""
    import mujoco
    from simbridge.render.looks.surfaces import joint_name, section_frame
    from simbridge.render.scene import Poser, build_render_model
    from simbridge.render.track import Track
    from simbridge.render.video import iter_poses
    from sitl.components.surfaces import control_surfaces
    from sitl.geometry import quat_to_rot

    tr = Track(tiltrotor_log)
    af = tr.af
    ctrl = control_surfaces(af.component("surfaces"))
    assert [s.name for s in ctrl] == ["wing_l_out", "wing_r_out", "htail", "fin"]
    sa = tr.rec["surface_angle"]
    assert tr.header["version"] == 4
    assert np.all(np.isfinite(sa[:, :4])) and np.all(np.isnan(sa[:, 4:]))
    model = build_render_model(af)
    poser = Poser(af, model)
    assert "surfaces" not in poser.unposed and not poser.missing_fields(tr.names)
    jid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint_name(s)) for s in ctrl]
    adr = [model.jnt_qposadr[j] for j in jid]
    bid = [model.jnt_bodyid[j] for j in jid]
    plan = tr.plan(render_flights.DASH_START_S, None, fps=10.0)
    checked, seen = 0, []
    for k, i, data in iter_poses(tr, plan, poser):
        logged = sa[i][:4]
        assert [data.qpos[a] for a in adr] == [float(x) for x in logged], f"frame {k}"
        seen.append(np.asarray(logged, float))
        rot = np.array(quat_to_rot(*tr.rec["true_q"][i])).reshape(3, 3)
        for s, b, d in zip(ctrl, bid, logged):
            c, sp, n = section_frame(s)
            expect = rot @ (-c * math.cos(d) + n * math.sin(d))
            trail = -data.xmat[b].reshape(3, 3)[:, 0]
            assert np.allclose(trail, expect, atol=1e-6), (k, s.name, trail, expect)
        checked += 1
    assert checked == plan.n_frames >= 40
    seen = np.degrees(np.array(seen))
    assert np.all(np.abs(seen).max(axis=0) > 2.0), seen     # every surface visibly moved


def test_a_log_without_surface_angles_renders_the_surfaces_at_rest(tiltrotor_log, tmp_path):
    """A version-3 log (without the version-4 fields, `surface_angle` among them): the renderer
    reads it, poses the flaps at 0 and says so once; the version-4 log says nothing of it."""
    import json
    import mujoco
    from autopilot.logs.flight_log import read_header
    from simbridge.render.looks.surfaces import joint_name
    from simbridge.render.scene import Poser, build_render_model
    from simbridge.render.track import Track
    from simbridge.render.video import iter_poses
    from sitl.components.surfaces import control_surfaces

    h, _ = read_header(tiltrotor_log)
    _, rec = read_flight_log(tiltrotor_log)
    v4 = {"airspeed", "airspeed_from_sensor", "battery_voltage", "battery_current",
          "battery_power", "surface_angle"}
    old = [f for f in h["fields"] if f["name"] not in v4]
    names = [f["name"] for f in old]
    dt = np.dtype([(n, rec.dtype.fields[n][0]) for n in names])
    path = tmp_path / "v3.flight"
    path.write_bytes(json.dumps(dict(h, version=3, fields=old, record_size=dt.itemsize)).encode()
                     + b"\n" + rec[names].astype(dt).tobytes())
    tr = Track(path)
    assert tr.surface is None and tr.sample(0).kind_fields.get("surface_angle_rad") is None
    model = build_render_model(tr.af)
    poser = Poser(tr.af, model)
    assert poser.missing_fields(tr.names) == {"surfaces": ["surface_angle"]}
    adr = [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint_name(s))]
           for s in control_surfaces(tr.af.component("surfaces"))]
    for _, _, data in iter_poses(tr, tr.plan(render_flights.DASH_START_S, None, fps=2.0), poser):
        assert [data.qpos[a] for a in adr] == [0.0] * 4
    p = render(path, tmp_path / "v3.gif", "--start", "6", "--end", "6.3", "--size", "160x120",
               "--fps", "10")
    assert p.returncode == 0, p.stderr
    assert p.stderr.count("has no surface_angle: surfaces drawn at rest") == 1, p.stderr
    p = render(tiltrotor_log, tmp_path / "v4.gif", "--start", "6", "--end", "6.3", "--size",
               "160x120", "--fps", "10")
    assert p.returncode == 0, p.stderr
    assert "surfaces drawn at rest" not in p.stderr and "surfaces yet" not in p.stderr, p.stderr


def test_viewer_hook_leaves_the_simulation_alone():
    """A frame observer (the live viewer) sees every stepped state after the reply, and the
    simulation it watches steps exactly as without it."""
    from sitl.airframe import load_airframe
    from simbridge.render.viewer import LiveViewer
    from simbridge.simulator import Simulator

    class FakeHandle:
        def __init__(self):
            self.synced = 0

        def is_running(self):
            return True

        def lock(self):
            import contextlib
            return contextlib.nullcontext()

        def sync(self):
            self.synced += 1

        def close(self):
            pass

    af = load_airframe("biotetra")
    pwm = [1600.0] * 4 + [1500.0] * 4 + [0.0] * 8
    a, b = Simulator(af), Simulator(af)
    clock = iter(np.arange(0, 100, 0.01))
    viewer = LiveViewer(af, launch=lambda m, d: FakeHandle(), clock=lambda: next(clock))
    for _ in range(200):
        sa = a.step_frame(pwm, 250)
        sb = b.step_frame(pwm, 250)
        viewer.after_frame(sb)
    assert sa == sb
    assert viewer.handle.synced >= 100
    q = viewer.poser.data.qpos
    assert np.allclose(q[:3], sb["position"]) and np.allclose(q[3:7], sb["quaternion"])


def test_viewer_without_a_display_says_so(monkeypatch):
    from sitl.airframe import load_airframe
    from simbridge.render.viewer import open_viewer
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    said = []
    assert open_viewer(load_airframe("os4"), said.append) is None
    assert len(said) == 1 and "no display" in said[0]


def test_server_calls_the_observer_after_the_reply():
    from sitl.airframe import load_airframe
    from simbridge.link.server import PhysicsServer
    from simbridge.simulator import Simulator
    from sitl.jsonlink import pack_servo
    import socket
    import threading

    seen = []
    srv = PhysicsServer(Simulator(load_airframe("os4")), "127.0.0.1", 0, on_state=seen.append,
                        logger=lambda s: None)
    th = threading.Thread(target=srv.serve_forever, kwargs={"poll_timeout_s": 0.05}, daemon=True)
    th.start()
    c = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    c.settimeout(2.0)
    try:
        for fc in range(1, 4):
            c.sendto(pack_servo(250, fc, [1000.0] * 16), srv.address)
            c.recvfrom(65536)
        deadline = __import__("time").time() + 2
        while len(seen) < 3 and __import__("time").time() < deadline:
            pass
    finally:
        srv.stop()
        th.join(2)
        srv.close()
        c.close()
    assert [s["frame_count"] for s in seen] == [1, 2, 3]
    assert all(math.isfinite(s["timestamp"]) for s in seen)


def test_scripts_find_their_run_in_the_state_dir(os4_log):
    """--video: the run between two wall times is found under the state dir's parent by the
    vehicle's system id, and its span of the log is those wall times' sim times."""
    from gcs_scripts.video import find_run
    _, rec = read_flight_log(os4_log)
    state = os4_log.parent.parent                # <tmp>/os4N: the state dir itself
    wall = rec["wall_time_s"]
    w0, w1 = float(wall[400]), float(wall[1500])
    found = find_run(state, 1, w0, w1)
    assert found is not None and found[0] == os4_log
    t0, t1 = found[1], found[2]
    assert t0 == pytest.approx(float(rec["time_s"][int((wall < w0).sum())]))
    assert t1 == pytest.approx(float(rec["time_s"][int((wall <= w1).sum()) - 1]))
    parent = state.parent / "sitl-state"
    parent.mkdir()
    (parent / "os4-0").symlink_to(state, target_is_directory=True)
    assert find_run(parent, 1, w0, w1)[0].resolve() == os4_log.resolve()
    assert find_run(parent, 1, float(wall[-1]) + 100.0, float(wall[-1]) + 200.0) is None


def test_arm_reach_takes_the_video_args(capsys):
    """gcs_scripts/arm_reach.py has the experiment scripts' --video, --state-dir, --video-speed
    (gcs_scripts/video.add_video_args) beside its own --plot PREFIX."""
    from gcs_scripts import arm_reach
    with pytest.raises(SystemExit) as e:
        arm_reach.main(["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    for opt in ("--video FILE", "--state-dir DIR", "--video-speed X", "--plot PREFIX"):
        assert opt in out, opt
