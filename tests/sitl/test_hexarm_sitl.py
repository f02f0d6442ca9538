"""Issue #10 over MAVLink in the whole SITL (`hexarm_ideal`: truth state, ideal motors, the
hexarm controller): the arm component (compid 140), joint commands by DO_SET_SERVO (compid 1)
and DO_SET_ACTUATOR (compid 140) reached within 0.01 rad in 1.5 s with the CoM drifting <= 5 mm,
bad values DENIED, a tip target reached within 5 mm, and gcs_scripts/arm_reach.py's manoeuvre
within the issue's bounds (Prop. 2: CoM <= 2 mm, tip <= 3 mm, tip >= 0.45 m from the base centre,
inputs inside Fig. 3's ranges; the baseline >= 20x worse on the tip and >= 30 mm)."""
from __future__ import annotations

import math
import re
import subprocess
import sys

import pytest

from gcs_scripts.client import M
from sitl.testing import REPO, SitlProcess

pytestmark = pytest.mark.sitl
ARM = 140
NAN = math.nan


def _track(g):
    """Listener: (t_sim, ARM_R1, ARM_R2) and (t_sim, CoM) as they come."""
    joints, com, arm_hb = [], [], []
    cur = {}

    def on(msg):
        t = msg.get_type()
        if t == "NAMED_VALUE_FLOAT" and msg.get_srcComponent() == ARM:
            cur[msg.name] = msg.value
            if msg.name == "ARM_R2" and "ARM_R1" in cur:
                joints.append((msg.time_boot_ms / 1000.0, cur["ARM_R1"], cur["ARM_R2"]))
        elif t == "LOCAL_POSITION_NED":
            com.append((msg.time_boot_ms / 1000.0, (msg.x, msg.y, msg.z)))
        elif t == "HEARTBEAT" and msg.get_srcComponent() == ARM:
            arm_hb.append(msg)
    g.listeners.append(on)
    return joints, com, arm_hb, cur


def _joint_step(g, joints, com, send, target, what):
    """Send a joint command; seconds until both joints stay within 0.01 rad of `target`, and
    the CoM drift meanwhile (from the CoM when the command was sent)."""
    g.sleep_sim(0.2)
    t0, p0 = g.t_sim, com[-1][1]
    ack = send()
    assert ack.result == M.MAV_RESULT_ACCEPTED, what
    g.sleep_sim(2.5)
    after = [(t - t0, r1, r2) for t, r1, r2 in joints if t >= t0]
    off = [t for t, r1, r2 in after if max(abs(r1 - target[0]), abs(r2 - target[1])) > 0.01]
    reached = max(off) if off else 0.0
    drift = max(math.dist(p, p0) for t, p in com if t0 <= t <= t0 + 2.5)
    worst = max(((t - t0, tuple(round((a - b) * 1000, 2) for a, b in zip(p, p0)))
                 for t, p in com if t0 <= t <= t0 + 2.5), key=lambda x: math.hypot(*x[1]))
    print(f"{what}: worst CoM offset {worst[1]} mm at {worst[0]:.2f} s")
    print(f"{what}: within 0.01 rad after {reached:.3f} s, CoM drift {drift * 1000:.2f} mm")
    assert after and after[-1][0] > 2.0
    return reached, drift


def test_arm_commands_and_tip_target_over_mavlink(sitl_factory):
    s, g = sitl_factory(airframe="hexarm_ideal")
    joints, com, arm_hb, cur = _track(g)
    g.set_rate(M.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 50)
    g.set_rate(M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT, 50, component=ARM)
    ack = g.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT, 2e4,
                    component=ARM)
    assert ack.get_srcComponent() == ARM
    # the heartbeat is scheduled in wall time (1 Hz), as the vehicle's own: at --speedup 0, 5 s
    # of simulated time can pass before the first one
    g.wait(lambda: arm_hb, sim_s=600, wall_s=5, what="the arm's heartbeat")
    assert arm_hb[0].type == M.MAV_TYPE_SERVO and arm_hb[0].autopilot == M.MAV_AUTOPILOT_INVALID
    assert g.heartbeat().type == M.MAV_TYPE_HEXAROTOR
    # the issue's 1.5 s needs a reference shorter than that: ARM_MOVE_T = 1.4 s
    g.set_param("ARM_MOVE_T", 1.4)
    g.takeoff(3.0, tol=0.05)
    g.sleep_sim(6.0)                      # the take-off reference (ARM_MOVE_T septic) settles
    r = _joint_step(g, joints, com, lambda: g.command(M.MAV_CMD_DO_SET_SERVO, 9, 1400),
                    (-0.6, 0.0), "DO_SET_SERVO 9 1400 us (r1 -0.6 rad)")
    assert r[0] <= 1.5 and r[1] <= 0.005
    r = _joint_step(g, joints, com, lambda: g.command(
        M.MAV_CMD_DO_SET_ACTUATOR, NAN, -0.2, NAN, NAN, NAN, NAN, 0, component=ARM),
        (-0.6, -0.6), "DO_SET_ACTUATOR to 140 (r2 -0.6 rad)")
    assert r[0] <= 1.5 and r[1] <= 0.005
    # refused: nothing moves
    for cmd, p, comp in ((M.MAV_CMD_DO_SET_SERVO, (9, 2500), None),
                         (M.MAV_CMD_DO_SET_SERVO, (3, 1500), None),
                         (M.MAV_CMD_DO_SET_ACTUATOR, (1.5, NAN, NAN, NAN, NAN, NAN, 0), ARM),
                         (M.MAV_CMD_DO_SET_ACTUATOR, (NAN,) * 6 + (0,), ARM)):
        ack = g.command(cmd, *p, component=comp)
        assert ack.result == M.MAV_RESULT_DENIED, (cmd, p)
    g.sleep_sim(1.0)
    assert abs(cur["ARM_R1"] + 0.6) < 0.01 and abs(cur["ARM_R2"] + 0.6) < 0.01
    # a tip target (LOCAL_NED) 0.43 m from the CoM, forward and down
    c = g.pos()
    tip = (c[0] + 0.25, c[1], c[2] + 0.35)
    g.send_position_target(tip, component=ARM)
    g.sleep_sim(3.0)
    err = math.dist((cur["TIP_X"], cur["TIP_Y"], cur["TIP_Z"]), tip)
    print(f"tip target: {err * 1000:.2f} mm after 3 s")
    assert err <= 0.005
    # the same target in BODY_FRD (offset from the CoM in body axes) is the same point (level)
    g.send_position_target((0.25, 0.0, 0.35), component=ARM, frame=M.MAV_FRAME_BODY_FRD)
    g.sleep_sim(2.0)
    assert math.dist((cur["TIP_X"], cur["TIP_Y"], cur["TIP_Z"]), tip) <= 0.005
    # no LAND here: the hexarm controller creeps on velocity-z setpoints (ARM_INTERFACE.md,
    # arm-mavlink's finding 3), the fixture stops the processes


def _num(pattern, text):
    m = re.search(pattern, text, re.S)
    assert m, text
    return float(m.group(1))


def test_arm_reach_script_meets_the_issue_bounds(tmp_path):
    s = SitlProcess(tmp_path, speedup=0, airframe="hexarm_ideal")
    try:
        prefix = tmp_path / "reach"
        r = subprocess.run([sys.executable, str(REPO / "gcs_scripts" / "arm_reach.py"),
                            "--connect", f"udpin:127.0.0.1:{s.gcs_port}", "--plot", str(prefix)],
                           capture_output=True, text=True, timeout=600)
        print(r.stdout)
        out = r.stdout
        assert r.returncode == 0, out + r.stderr + s.output()[-3000:]
        seed_tip = _num(r"Prop\. 2:.*?tip error\s+max\s+([0-9.]+) mm", out)
        base_tip = _num(r"baseline:.*?tip error\s+max\s+([0-9.]+) mm", out)
        assert _num(r"Prop\. 2:.*?CoM error\s+max\s+([0-9.]+) mm", out) <= 2.0
        assert seed_tip <= 3.0
        assert base_tip >= 30.0 and base_tip >= 20.0 * seed_tip
        for name in ("states", "inputs", "V"):
            assert (tmp_path / f"reach_{name}.png").stat().st_size > 10_000
    finally:
        s.stop()
