"""What the omnidirectional-vehicle experiments (figure8.py, omni_rotate.py, module_failure.py)
share on top of the ground-station client (`gcs_scripts.client.Vehicle`): the common command
line, connect, take-off to a hover point, holding it, and the figures.

Times are the vehicle's simulated time (time_boot_ms), so the scripts behave the same at any
`sitl --speedup`. Targets are stamped with the vehicle time of the sample they answer, so the
autopilot can extrapolate them to its own time and link latency does not enter the tracking.
Quaternions are (w, x, y, z), NED <- FRD, as MAVLink's ATTITUDE_QUATERNION.
"""
from __future__ import annotations

from gcs_scripts.client import M, ClientError, NoHeartbeat, Vehicle
from gcs_scripts.video import add_video_args, save_video  # noqa: F401 (the scripts' --video)
from sitl.geometry import quat_angle_between as quat_angle
from sitl.geometry import quat_mul

MAV = M
Fail = ClientError
ESTIMATORS = {"truth": 10, "ekf": 3, "complementary": 0}


def start(v: Vehicle, estimator: str, alt: float, extra_params: dict | None = None):
    """Streams, estimator, GUIDED, pre-arm, arm, take-off to `alt`; returns (home, hover point)."""
    v.set_rate(M.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 50)
    v.set_rate(M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, 50)
    v.set_rate(M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 5)
    if estimator != "vehicle":
        v.set_param("AHRS_EKF_TYPE", ESTIMATORS[estimator], M.MAV_PARAM_TYPE_INT8)
        v.forget("SYS_STATUS")
        print(f"  estimator: {estimator}")
    for name, (value, ptype) in (extra_params or {}).items():
        v.set_param(name, value, ptype)
    return v.guided_takeoff(alt, tol=0.05)


def pass_limit(v: Vehicle, asked: float | None, base: float, per_gps_sigma: float,
               what: str) -> float:
    """The pass limit of an experiment: `asked` if given; else `base` with the truth estimator,
    else max(base, per_gps_sigma x EKF_GPS_P_NOISE): with a GNSS-aided estimator the vehicle
    tracks its estimate, whose noise is the GPS's (the airframe tells the EKF its receiver's
    1-sigma in EKF_GPS_P_NOISE: 0.3 m on biotetra, 0.01 m on biotetra_rtk). Says which applies."""
    if asked is not None:
        return asked
    kind = int(v.read_param("AHRS_EKF_TYPE"))
    name = {code: n for n, code in ESTIMATORS.items()}.get(kind, f"AHRS_EKF_TYPE {kind}")
    if kind == ESTIMATORS["truth"]:
        print(f"  pass limit on {what}: {base:g} m (estimator: truth)")
        return base
    sigma = v.read_param("EKF_GPS_P_NOISE")
    limit = max(base, per_gps_sigma * sigma)
    if limit > base:
        print(f"  pass limit on {what}: {limit:g} m = {per_gps_sigma:g} x the GPS noise "
              f"{sigma:g} m (estimator: {name}, EKF_GPS_P_NOISE); the {base:g} m limit needs "
              f"RTK-class GNSS (sitl --airframe biotetra_rtk) or --estimator truth")
    else:
        print(f"  pass limit on {what}: {limit:g} m (estimator: {name}, GPS noise {sigma:g} m)")
    return limit


def hold(v: Vehicle, seconds: float, pos) -> None:
    """Stream a position target `pos` for `seconds` of simulated time."""
    elapsed = v.clock.stopwatch()
    while elapsed() < seconds:
        v.send_position_target(pos)
        v.pump(0.02)


def on_position(callback):
    """A client listener calling callback(t_sim, (n, e, d)) for each LOCAL_POSITION_NED."""
    def listener(msg):
        if msg.get_type() == "LOCAL_POSITION_NED":
            callback(msg.time_boot_ms / 1000.0, (msg.x, msg.y, msg.z))
    return listener


def add_common_args(ap) -> None:
    """--connect, --estimator, --plot, --wall-timeout, --video (gcs_scripts/video.py): what every
    experiment script takes."""
    ap.add_argument("--connect", default="udpin:127.0.0.1:14550",
                    help="pymavlink URL to listen on (sitl sends to 127.0.0.1:14550)")
    ap.add_argument("--estimator", choices=("vehicle", *ESTIMATORS), default="vehicle",
                    help="set AHRS_EKF_TYPE before arming ('vehicle': leave the airframe's)")
    ap.add_argument("--plot", default=None, metavar="PNG", help="save the figure to this file")
    ap.add_argument("--wall-timeout", type=float, default=60.0, help="dead-link timeout, s")
    add_video_args(ap)


def connect(args, name: str) -> Vehicle | None:
    v = Vehicle(args.connect, wall_timeout=args.wall_timeout, echo_texts=True, track=True)
    print(f"{name}: waiting for a vehicle on {args.connect}")
    try:
        v.connect(timeout=args.wall_timeout)
    except NoHeartbeat:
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


__all__ = ["ESTIMATORS", "Fail", "MAV", "add_common_args", "connect", "hold", "on_position",
           "pass_limit",
           "plt_or_none", "quat_angle", "quat_mul", "save_figure", "start"]
