#!/usr/bin/env python3
"""Take off, hover, fly to a point and land, over MAVLink only (pymavlink), and report.

    sitl &                                   # sends to udp 14550 by default
    python gcs_scripts/takeoff_land.py       # listens on udpin:127.0.0.1:14550

Steps: wait for the vehicle and its pre-arm checks, GUIDED, arm, NAV_TAKEOFF to --alt, hold for
--hold seconds of simulated time (measuring the position error from the take-off point the
vehicle reports in POSITION_TARGET_LOCAL_NED, --alt above it), fly --distance metres north
(SET_POSITION_TARGET_LOCAL_NED), land (NAV_LAND) and wait for the auto-disarm. Prints what it
measured; exits 0 when every step worked and the hover error stayed within --tolerance.
Times are simulated time (from the vehicle's time_boot_ms), so it behaves the same at any
--speedup; the wall-clock timeouts only catch a dead link.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

PREARM_BIT = mavutil.mavlink.MAV_SYS_STATUS_PREARM_CHECK


class Fail(RuntimeError):
    pass


class Vehicle:
    def __init__(self, url: str, wall_timeout: float):
        self.m = mavutil.mavlink_connection(url, source_system=254, source_component=190)
        self.wall_timeout = wall_timeout
        self.pos = None            # (n, e, d)
        self.pos_target = None     # (t_sim, n, e, d): the vehicle's POSITION_TARGET_LOCAL_NED
        self.vel = None
        self.t_boot = 0.0          # sim seconds
        self.armed = False
        self.mode = None
        self.prearm_ok = False
        self.landed_state = None
        self.texts: list[str] = []
        self.track: list[tuple[float, float, float, float]] = []   # (t_sim, n, e, d)

    def pump(self, timeout: float = 0.1):
        msg = self.m.recv_match(blocking=True, timeout=timeout)
        while msg is not None:
            self._note(msg)
            msg = self.m.recv_match(blocking=False)

    def _note(self, msg):
        t = msg.get_type()
        if hasattr(msg, "time_boot_ms"):
            self.t_boot = max(self.t_boot, msg.time_boot_ms / 1000.0)
        if t == "HEARTBEAT" and msg.get_srcComponent() == 1 and msg.type != mavutil.mavlink.MAV_TYPE_GCS:
            self.armed = bool(msg.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            self.mode = msg.custom_mode
        elif t == "LOCAL_POSITION_NED":
            self.pos = (msg.x, msg.y, msg.z)
            self.track.append((msg.time_boot_ms / 1000.0, msg.x, msg.y, msg.z))
            self.vel = (msg.vx, msg.vy, msg.vz)
        elif t == "POSITION_TARGET_LOCAL_NED" and not msg.type_mask & 0b111:
            self.pos_target = (msg.time_boot_ms / 1000.0, msg.x, msg.y, msg.z)
        elif t == "SYS_STATUS":
            self.prearm_ok = bool(msg.onboard_control_sensors_health & PREARM_BIT)
        elif t == "EXTENDED_SYS_STATE":
            self.landed_state = msg.landed_state
        elif t == "STATUSTEXT":
            self.texts.append(msg.text)
            print(f"  vehicle: {msg.text}")

    def wait(self, what: str, cond, sim_timeout: float):
        """Wait until cond() holds; sim_timeout in simulated seconds."""
        t0_sim, t0_wall = self.t_boot, time.monotonic()
        while not cond():
            self.pump()
            if self.t_boot - t0_sim > sim_timeout:
                raise Fail(f"{what}: not reached within {sim_timeout:g} s (sim)")
            if time.monotonic() - t0_wall > self.wall_timeout + sim_timeout:
                raise Fail(f"{what}: link silent (wall-clock timeout)")

    def command(self, cmd: int, *params, expect=mavutil.mavlink.MAV_RESULT_ACCEPTED):
        p = list(params) + [0.0] * (7 - len(params))
        self.m.mav.command_long_send(self.m.target_system, 1, cmd, 0, *p)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 3.0:
            msg = self.m.recv_match(type=None, blocking=True, timeout=0.1)
            if msg is None:
                continue
            self._note(msg)
            if msg.get_type() == "COMMAND_ACK" and msg.command == cmd:
                if msg.result != expect:
                    raise Fail(f"command {cmd} answered {msg.result}, wanted {expect}")
                return msg.result
        raise Fail(f"command {cmd}: no COMMAND_ACK")

    def set_rate(self, msg_id: int, hz: float):
        self.command(mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz)


def save_plot(path, track, target) -> None:
    """Altitude and north position against simulated time (matplotlib, if installed)."""
    if not path or not track:
        return
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("  (matplotlib not installed: no plot)")
        return
    t = [s[0] for s in track]
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    a1.plot(t, [-s[3] for s in track], label="altitude above origin")
    a2.plot(t, [s[1] for s in track], label="north", color="tab:orange")
    if target:
        a1.axhline(-target[0][2], ls="--", color="gray", label="take-off target")
    a1.set_ylabel("m")
    a2.set_ylabel("m")
    a2.set_xlabel("simulated time [s]")
    a1.legend()
    a2.legend()
    a1.set_title("takeoff_land.py: GUIDED take-off, hover, 50 m north, LAND")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    print(f"  plot saved to {path}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--connect", default="udpin:127.0.0.1:14550", help="pymavlink URL")
    ap.add_argument("--alt", type=float, default=10.0, help="take-off altitude above home, m")
    ap.add_argument("--hold", type=float, default=10.0, help="hover time, simulated s")
    ap.add_argument("--distance", type=float, default=50.0, help="flight north, m")
    ap.add_argument("--tolerance", type=float, default=0.2, help="hover error limit, m")
    ap.add_argument("--wall-timeout", type=float, default=60.0, help="dead-link timeout, s")
    ap.add_argument("--plot", default=None, metavar="PNG", help="save altitude/north-position plot")
    ap.add_argument("--estimator", choices=("vehicle", "truth", "ekf", "complementary"),
                    default="vehicle", help="set AHRS_EKF_TYPE before arming (default: leave it)")
    ap.add_argument("--no-target", dest="use_target", action="store_false",
                    help="take the take-off point from the last LOCAL_POSITION_NED before "
                         "NAV_TAKEOFF, not from the vehicle's POSITION_TARGET_LOCAL_NED")
    args = ap.parse_args(argv)
    v = Vehicle(args.connect, args.wall_timeout)
    print(f"takeoff_land: waiting for a vehicle on {args.connect}")
    hb = v.m.wait_heartbeat(timeout=args.wall_timeout)
    if hb is None:
        print("FAIL: no heartbeat")
        return 1
    print(f"  vehicle sysid {v.m.target_system}, mode {v.m.flightmode}")
    try:
        v.set_rate(mavutil.mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20)
        v.set_rate(mavutil.mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 5)
        if args.estimator != "vehicle":
            value = {"truth": 10, "ekf": 3, "complementary": 0}[args.estimator]
            for _ in range(5):
                v.m.mav.param_set_send(v.m.target_system, 1, b"AHRS_EKF_TYPE", value,
                                       mavutil.mavlink.MAV_PARAM_TYPE_INT8)
                pv = v.m.recv_match(type="PARAM_VALUE", blocking=True, timeout=1,
                                    condition='PARAM_VALUE.param_id=="AHRS_EKF_TYPE"')
                if pv is not None and int(pv.param_value) == value:
                    break
            else:
                raise Fail(f"could not select the {args.estimator} estimator")
            print(f"  estimator: {args.estimator}")
            v.prearm_ok = False
        v.wait("pre-arm checks", lambda: v.prearm_ok and v.pos is not None, 120)
        v.m.set_mode("GUIDED")
        v.wait("GUIDED mode", lambda: v.mode == 4, 10)
        v.command(mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        v.wait("armed", lambda: v.armed, 5)
        t_arm = v.t_boot
        v.pump()
        home = v.pos
        t_cmd = v.t_boot
        v.command(mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, args.alt)
        # the take-off point: NAV_TAKEOFF climbs from the vehicle's estimate at the command,
        # which early after boot (EKF still converging) can be a decimetre from the last
        # LOCAL_POSITION_NED we saw; the vehicle reports it in POSITION_TARGET_LOCAL_NED
        if args.use_target:
            while v.t_boot - t_cmd < 2.0 and (v.pos_target is None or v.pos_target[0] < t_cmd):
                v.pump()
            if v.pos_target is not None and v.pos_target[0] >= t_cmd:
                home = (v.pos_target[1], v.pos_target[2], home[2])
            else:
                print("  (no POSITION_TARGET_LOCAL_NED: take-off point from LOCAL_POSITION_NED)")
        target = (home[0], home[1], home[2] - args.alt)
        v.wait("take-off altitude", lambda: abs(v.pos[2] - target[2]) < 0.1
               and abs(v.vel[2]) < 0.1, 60)
        t_climb = v.t_boot - t_arm
        print(f"  reached {args.alt:g} m in {t_climb:.1f} s after arming")
        # hold: measure the 3-D error from the target for args.hold simulated seconds
        t0 = v.t_boot
        max_err, n = 0.0, 0
        while v.t_boot - t0 < args.hold:
            v.pump()
            if v.pos:
                err = math.dist(v.pos, target)
                max_err = max(max_err, err)
                n += 1
        print(f"  hover {args.hold:g} s: max position error {max_err:.3f} m over {n} samples")
        # fly north
        goal = (target[0] + args.distance, target[1], target[2])
        t0 = v.t_boot
        v.m.mav.set_position_target_local_ned_send(
            0, v.m.target_system, 1, mavutil.mavlink.MAV_FRAME_LOCAL_NED, 0b110111111000,
            goal[0], goal[1], goal[2], 0, 0, 0, 0, 0, 0, 0, 0)
        v.wait(f"{args.distance:g} m north", lambda: math.dist(v.pos, goal) < 0.5
               and math.hypot(*v.vel[:2]) < 0.2, 120)
        print(f"  flew {args.distance:g} m in {v.t_boot - t0:.1f} s, "
              f"arrival error {math.dist(v.pos, goal):.2f} m")
        v.command(mavutil.mavlink.MAV_CMD_NAV_LAND)
        t0 = v.t_boot
        v.wait("landed and disarmed", lambda: not v.armed, 120)
        print(f"  landed and disarmed {v.t_boot - t0:.1f} s after LAND, "
              f"{math.dist(v.pos[:2], goal[:2]):.2f} m from the point")
    except Fail as exc:
        print(f"FAIL: {exc}")
        save_plot(args.plot, v.track, None)
        return 1
    save_plot(args.plot, v.track, (target, args.hold))
    ok = max_err <= args.tolerance
    print(f"{'PASS' if ok else 'FAIL'}: hover error {max_err:.3f} m "
          f"({'<=' if ok else '>'} {args.tolerance:g} m)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
