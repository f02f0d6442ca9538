#!/usr/bin/env python3
"""Plot a flight log (.flight): tracking, attitude, estimator error, actuators.

    python gcs_scripts/plot_log.py LOG.flight [--out DIR] [--csv]

Writes NNN_position.png, NNN_attitude.png, NNN_estimator.png, NNN_actuators.png (and NNN.csv
with --csv) into DIR (default: next to the log), prints the files and a few summary numbers.
Needs numpy and matplotlib only (the format is documented in docs/logs.md).
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from autopilot.logs.flight_log import export_csv, read_flight_log
from gcs_scripts import script_parser
from sitl.geometry import quat_to_euler_array as quat_to_euler
from sitl.geometry import wrap_pi as wrap

POSITION = 3


def _rms(a: np.ndarray) -> float:
    a = a[np.isfinite(a)]
    return float(np.sqrt(np.mean(a * a))) if a.size else math.nan


def shade(ax, t, mask, color, label=None):
    if mask.any():
        ax.fill_between(t, 0, 1, where=mask, transform=ax.get_xaxis_transform(), color=color,
                        alpha=0.25, step="mid", label=label, linewidth=0)


def legend_above(ax, ncol: int) -> None:
    """The legend in a row above the axes, off the data."""
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.01), ncol=ncol, fontsize=8,
              frameon=False, borderaxespad=0.0)


def unwrap_finite(a: np.ndarray) -> np.ndarray:
    """np.unwrap over the finite samples (NaN gaps stay NaN)."""
    out = np.array(a, dtype=float)
    ok = np.isfinite(out)
    if ok.any():
        out[ok] = np.unwrap(out[ok])
    return out


def near_branch(a: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Each angle of `a` moved by a whole number of turns to lie within pi of `ref`."""
    a = np.asarray(a, dtype=float)
    return a + 2 * np.pi * np.round((ref - a) / (2 * np.pi))


def main(argv=None) -> int:
    ap = script_parser(__doc__)
    ap.add_argument("log", type=Path, help="a .flight log (<state dir>/logs/NNN.flight)")
    ap.add_argument("--out", type=Path, default=None, help="output directory")
    ap.add_argument("--csv", action="store_true", help="also export the records as CSV")
    a = ap.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    header, r = read_flight_log(a.log)
    if not len(r):
        print(f"{a.log}: no records", file=sys.stderr)
        return 1
    out = a.out or a.log.parent
    out.mkdir(parents=True, exist_ok=True)
    stem = a.log.name.split(".")[0]
    t = r["time_s"]
    written: list[Path] = []
    kind = r["sp_kind"]
    pos_mode = kind == POSITION
    sp_pos = r["sp_pos"].astype(float).copy()
    sp_pos[~pos_mode] = np.nan
    sp_pos[pos_mode & ~r["sp_use_pos_xy"], :2] = np.nan
    sp_pos[pos_mode & ~r["sp_use_pos_z"], 2] = np.nan
    armed = r["armed"]

    # -- position tracking
    fig, axs = plt.subplots(3, 1, sharex=True, figsize=(11, 8))
    for i, (ax, lab) in enumerate(zip(axs, ("North", "East", "Down"))):
        ax.plot(t, sp_pos[:, i], "k--", lw=1.2, label="setpoint")
        ax.plot(t, r["est_pos"][:, i], "C0", lw=1.0, label="estimate")
        ax.plot(t, r["true_pos"][:, i], "C1", lw=1.0, alpha=0.8, label="truth")
        shade(ax, t, ~armed, "0.7", "disarmed" if i == 0 else None)
        ax.set_ylabel(f"{lab} [m]")
        ax.grid(alpha=0.3)
    axs[2].invert_yaxis()
    legend_above(axs[0], ncol=4)
    axs[-1].set_xlabel("sim time [s]")
    fig.suptitle(f"{a.log.name}: position tracking (NED)")
    fig.tight_layout()
    p = out / f"{stem}_position.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    written.append(p)

    # -- attitude tracking
    e_est = quat_to_euler(r["est_q"])
    e_true = quat_to_euler(r["true_q"])
    tgt = r["att_target"].astype(float).copy()
    att_kinds = (kind == 1) | (kind == 2)
    tgt[att_kinds, 0] = r["sp_roll"][att_kinds]
    tgt[att_kinds, 1] = r["sp_pitch"][att_kinds]
    tgt[kind == 0] = np.nan
    # yaw unwrapped (a turn is a ramp, not a saw); truth and target put on the estimate's branch
    e_est[:, 2] = unwrap_finite(e_est[:, 2])
    e_true[:, 2] = near_branch(e_true[:, 2], e_est[:, 2])
    tgt[:, 2] = near_branch(tgt[:, 2], e_est[:, 2])
    fig, axs = plt.subplots(3, 1, sharex=True, figsize=(11, 8))
    for i, (ax, lab) in enumerate(zip(axs, ("roll", "pitch", "yaw"))):
        ax.plot(t, np.degrees(tgt[:, i]), "k--", lw=1.2, label="target")
        ax.plot(t, np.degrees(e_est[:, i]), "C0", lw=1.0, label="estimate")
        ax.plot(t, np.degrees(e_true[:, i]), "C1", lw=1.0, alpha=0.8, label="truth")
        ax.set_ylabel(f"{lab} [deg]")
        ax.grid(alpha=0.3)
    legend_above(axs[0], ncol=3)
    axs[-1].set_xlabel("sim time [s]")
    fig.suptitle(f"{a.log.name}: attitude tracking")
    fig.tight_layout()
    p = out / f"{stem}_attitude.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    written.append(p)

    # -- estimator error with +-3 sigma
    err_pos = r["est_pos"] - r["true_pos"]
    err_vel = r["est_vel"] - r["true_vel"]
    err_att = wrap(e_est - e_true)
    groups = (("position", err_pos, r["sigma_pos"], "m", ("N", "E", "D"), 1.0),
              ("velocity", err_vel, r["sigma_vel"], "m/s", ("N", "E", "D"), 1.0),
              ("attitude", err_att, r["sigma_att"], "deg", ("roll", "pitch", "yaw"),
               180 / math.pi))
    has_sigma = any(np.isfinite(g[2]).any() for g in groups)
    fig, axs = plt.subplots(3, 3, sharex=True, figsize=(14, 8))
    for row, (name, err, sig, unit, comps, k) in enumerate(groups):
        for col in range(3):
            ax = axs[row, col]
            ax.plot(t, err[:, col] * k, "C0", lw=0.8, label="estimate - truth")
            s3 = 3 * sig[:, col].astype(float) * k
            if np.isfinite(s3).any():
                ax.plot(t, s3, "r", lw=0.8, label="±3σ")
                ax.plot(t, -s3, "r", lw=0.8)
            ax.set_title(f"{name} {comps[col]} [{unit}]", fontsize=9)
            ax.grid(alpha=0.3)
    legend_above(axs[0, 0], ncol=2)
    for ax in axs[-1]:
        ax.set_xlabel("sim time [s]")
    fig.suptitle(f"{a.log.name}: estimator error"
                 + ("" if has_sigma else " (estimator reports no sigma)"))
    fig.tight_layout()
    p = out / f"{stem}_estimator.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    written.append(p)

    # -- actuators
    rs = r["rotor_speed"].astype(float)
    pwm = r["pwm"].astype(float)
    used = [c for c in range(rs.shape[1]) if np.isfinite(rs[:, c]).any()]
    used_pwm = [c for c in range(pwm.shape[1]) if np.isfinite(pwm[:, c]).any()]
    sat = r["saturated"]
    fig, axs = plt.subplots(2, 1, sharex=True, figsize=(11, 7))
    for c in used:
        axs[0].plot(t, rs[:, c], lw=0.9, label=f"rotor {c + 1}")
    for c in used_pwm:
        axs[1].plot(t, pwm[:, c], lw=0.9, label=f"ch {c + 1}")
    for ax in axs:
        shade(ax, t, sat, "r", "saturated" if ax is axs[0] else None)
        ax.grid(alpha=0.3)
    axs[0].set_ylabel("rotor speed [rad/s]")
    axs[1].set_ylabel("PWM [us]")
    legend_above(axs[0], ncol=8)
    axs[-1].set_xlabel("sim time [s]")
    fig.suptitle(f"{a.log.name}: actuator outputs (saturation shaded, "
                 f"{100 * sat.mean():.1f}% of frames)")
    fig.tight_layout()
    p = out / f"{stem}_actuators.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    written.append(p)

    if a.csv:
        written.append(export_csv(a.log, out / f"{stem}.csv"))

    for p in written:
        print(f"wrote {p}")
    dur = t[-1] - t[0]
    trk = np.linalg.norm(sp_pos - r["true_pos"], axis=1)
    trk_e = np.linalg.norm(sp_pos - r["est_pos"], axis=1)
    fin = np.isfinite(trk)
    print(f"records: {len(r)}  sim time {t[0]:.2f}..{t[-1]:.2f} s ({dur:.1f} s)  "
          f"estimator: {header.get('meta', {}).get('estimator', '?')}")
    if fin.any():
        print(f"max position tracking error (setpoint - truth): {np.nanmax(trk):.3f} m; "
              f"(setpoint - estimate): {np.nanmax(trk_e):.3f} m  [POSITION frames]")
    print(f"RMS estimator error: position {_rms(np.linalg.norm(err_pos, axis=1)):.3f} m, "
          f"velocity {_rms(np.linalg.norm(err_vel, axis=1)):.3f} m/s, attitude "
          f"{math.degrees(_rms(np.linalg.norm(err_att[:, :2], axis=1))):.2f} deg (roll/pitch), "
          f"{math.degrees(_rms(err_att[:, 2])):.2f} deg (yaw)")
    print(f"saturated: {100 * sat.mean():.1f}% of frames; armed {100 * armed.mean():.1f}%")
    return 0


if __name__ == "__main__":
    sys.exit(main())
