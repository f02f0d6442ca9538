"""What the omnidirectional-vehicle experiments (figure8.py, omni_rotate.py, module_failure.py)
share: a pymavlink ground-station link with sim-time waits (takeoff_land.Vehicle), parameter
setting with read-back, full-pose target streaming, and take-off to a hover point.

Times are the vehicle's simulated time (time_boot_ms), so the scripts behave the same at any
`sitl --speedup`. Targets are stamped with the vehicle time of the sample they answer, so the
autopilot can extrapolate them to its own time and link latency does not enter the tracking.
"""
from __future__ import annotations

import math

from takeoff_land import Fail, Vehicle, mavutil

from sitl.geometry import quat_angle_between as quat_angle, quat_mul

MAV = mavutil.mavlink
# SET_POSITION_TARGET_LOCAL_NED: position + velocity + acceleration, yaw and yaw rate ignored
MASK_PVA = 0b110000000000
MASK_POS = 0b110111111000
# SET_ATTITUDE_TARGET: bit 6 throttle ignored, bits 0-2 body rates ignored
ATT_IGNORE_RATES_THRUST = 0b01000111
ATT_IGNORE_THRUST = 0b01000000
ESTIMATORS = {"truth": 10, "ekf": 3, "complementary": 0}


class OmniVehicle(Vehicle):
    def __init__(self, url: str, wall_timeout: float):
        super().__init__(url, wall_timeout)
        self.q = None                      # (w, x, y, z) from ATTITUDE_QUATERNION
        self.q_track: list[tuple[float, tuple]] = []
        self.on_position = None            # callback(t_sim, pos) per LOCAL_POSITION_NED

    def _note(self, msg):
        super()._note(msg)
        t = msg.get_type()
        if t == "ATTITUDE_QUATERNION":
            self.q = (msg.q1, msg.q2, msg.q3, msg.q4)
            self.q_track.append((msg.time_boot_ms / 1000.0, self.q))
        elif t == "LOCAL_POSITION_NED" and self.on_position is not None:
            self.on_position(msg.time_boot_ms / 1000.0, (msg.x, msg.y, msg.z))

    def set_param(self, name: str, value: float, ptype=MAV.MAV_PARAM_TYPE_REAL32) -> None:
        for _ in range(5):
            self.m.mav.param_set_send(self.m.target_system, 1, name.encode(), value, ptype)
            while True:
                pv = self.m.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
                if pv is None or pv.param_id == name:
                    break
            if pv is not None and abs(pv.param_value - value) < 1e-6 * max(1.0, abs(value)):
                return
        raise Fail(f"could not set {name} = {value}")

    def send_pva(self, t_sim: float, pos, vel, acc) -> None:
        self.m.mav.set_position_target_local_ned_send(
            int(round(t_sim * 1000)), self.m.target_system, 1, MAV.MAV_FRAME_LOCAL_NED, MASK_PVA,
            *pos, *vel, *acc, 0.0, 0.0)

    def send_pos(self, pos) -> None:
        self.m.mav.set_position_target_local_ned_send(
            int(round(self.t_boot * 1000)), self.m.target_system, 1, MAV.MAV_FRAME_LOCAL_NED,
            MASK_POS, *pos, 0, 0, 0, 0, 0, 0, 0, 0)

    def send_attitude(self, t_sim: float, q, rates=None) -> None:
        mask = ATT_IGNORE_RATES_THRUST if rates is None else ATT_IGNORE_THRUST
        r = rates or (0.0, 0.0, 0.0)
        self.m.mav.set_attitude_target_send(int(round(t_sim * 1000)), self.m.target_system, 1,
                                            mask, list(q), r[0], r[1], r[2], 0.0)

    def start(self, estimator: str, alt: float, extra_params: dict | None = None):
        """Streams, estimator, pre-arm, GUIDED, arm, take-off to `alt`; returns the hover point."""
        self.set_rate(MAV.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 50)
        self.set_rate(MAV.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, 50)
        self.set_rate(MAV.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 5)
        if estimator != "vehicle":
            self.set_param("AHRS_EKF_TYPE", ESTIMATORS[estimator], MAV.MAV_PARAM_TYPE_INT8)
            self.prearm_ok = False
            print(f"  estimator: {estimator}")
        for name, (value, ptype) in (extra_params or {}).items():
            self.set_param(name, value, ptype)
        self.wait("pre-arm checks", lambda: self.prearm_ok and self.pos is not None, 120)
        self.m.set_mode("GUIDED")
        self.wait("GUIDED mode", lambda: self.mode == 4, 10)
        home = self.pos
        self.command(MAV.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        self.wait("armed", lambda: self.armed, 5)
        self.command(MAV.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, alt)
        target = (home[0], home[1], home[2] - alt)
        self.wait("take-off altitude", lambda: abs(self.pos[2] - target[2]) < 0.05
                  and abs(self.vel[2]) < 0.05, 60)
        return home, target

    def hold(self, seconds: float, pos) -> None:
        t0 = self.t_boot
        while self.t_boot - t0 < seconds:
            self.send_pos(pos)
            self.pump(0.02)

    def land(self, sim_timeout: float = 120.0) -> float:
        self.command(MAV.MAV_CMD_NAV_LAND)
        t0 = self.t_boot
        self.wait("landed and disarmed", lambda: not self.armed, sim_timeout)
        return self.t_boot - t0


def add_common_args(ap) -> None:
    """--connect, --estimator, --plot, --wall-timeout: what every experiment script takes."""
    ap.add_argument("--connect", default="udpin:127.0.0.1:14550", help="pymavlink URL")
    ap.add_argument("--estimator", choices=("vehicle", *ESTIMATORS), default="vehicle",
                    help="set AHRS_EKF_TYPE before arming (default: leave it)")
    ap.add_argument("--plot", default=None, metavar="PNG", help="save the figure")
    ap.add_argument("--wall-timeout", type=float, default=60.0, help="dead-link timeout, s")


def connect(args, name: str) -> OmniVehicle | None:
    v = OmniVehicle(args.connect, args.wall_timeout)
    print(f"{name}: waiting for a vehicle on {args.connect}")
    if v.m.wait_heartbeat(timeout=args.wall_timeout) is None:
        print("FAIL: no heartbeat")
        return None
    return v


def plt_or_none():
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        return plt
    except ImportError:
        print("  (matplotlib not installed: no plot)")
        return None


def save_figure(fig, path, title: str) -> None:
    """Title, lay out and save a finished figure as PNG; say where."""
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    print(f"  plot saved to {path}")


__all__ = ["Fail", "MAV", "OmniVehicle", "add_common_args", "connect", "plt_or_none", "quat_angle",
           "quat_mul", "save_figure"]
