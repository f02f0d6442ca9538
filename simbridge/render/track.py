"""A `.flight` log (autopilot.logs.flight_log) as the renderer reads it: the airframe it flew,
the video's frame times mapped onto log records, and PoseSamples of truth or estimate."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from autopilot.logs import read_flight_log
from simbridge.render.looks import PoseSample
from sitl.airframe import AirframeError, load_airframe
from sitl.components.surfaces import control_surfaces


def airframe_of(header: dict, override: str | None = None):
    """The airframe a log flew: `override` (NAME or PATH.yaml), else the log's meta
    `airframe_path` when that file still exists, else its `airframe` name."""
    if override:
        return load_airframe(override)
    meta = header.get("meta", {})
    p = meta.get("airframe_path")
    if p and Path(p).is_file():
        return load_airframe(p)
    name = meta.get("airframe")
    if not name:
        raise AirframeError("the log does not say its airframe: pass --airframe")
    return load_airframe(name)


@dataclass
class FramePlan:
    """Video frame k shows log time t0 + k * speed / fps (the last record at or before it)."""
    t0: float
    t1: float
    fps: float
    speed: float

    @property
    def n_frames(self) -> int:
        return max(1, int(math.floor((self.t1 - self.t0) * self.fps / self.speed + 1e-9)))

    def times(self) -> np.ndarray:
        return self.t0 + np.arange(self.n_frames) * (self.speed / self.fps)


class Track:
    def __init__(self, path, airframe: str | None = None):
        self.path = Path(path)
        self.header, rec = read_flight_log(self.path)
        if len(rec) == 0:
            raise ValueError(f"{self.path}: no records")
        self.rec = rec
        self.af = airframe_of(self.header, airframe)
        self.t = np.asarray(rec["time_s"], float)
        self.names = set(rec.dtype.names)
        n_servo = sum(h.dof for h in self.af.hinges)
        n_rot = self.af.n_rotors
        self.servo = (np.asarray(rec["servo_angle"][:, :n_servo], float)
                      if "servo_angle" in self.names else np.zeros((len(rec), n_servo)))
        if "rotor_speed_meas" in self.names:
            self.rotor = np.asarray(rec["rotor_speed_meas"][:, :n_rot], float)
        else:                                       # version-1 logs: the commanded speeds
            self.rotor = np.asarray(rec["rotor_speed"][:, :n_rot], float)
        self.rotor = np.where(np.isfinite(self.rotor), self.rotor, 0.0)
        arm = self.af.component("arm")
        n_joint = arm.n if arm is not None else 0
        self.joint = (np.asarray(rec["joint_angle"][:, :n_joint], float)   # version 3 on
                      if "joint_angle" in self.names and n_joint else None)
        n_surf = len(control_surfaces(self.af.component("surfaces") or ()))
        self.surface = (np.asarray(rec["surface_angle"][:, :n_surf], float)   # version 4 on
                        if "surface_angle" in self.names and n_surf else None)

    @property
    def t_start(self) -> float:
        return float(self.t[0])

    @property
    def t_end(self) -> float:
        return float(self.t[-1])

    def plan(self, start: float | None = None, end: float | None = None, fps: float = 30.0,
             speed: float = 1.0) -> FramePlan:
        t0 = self.t_start if start is None else max(self.t_start, float(start))
        t1 = self.t_end if end is None else min(self.t_end, float(end))
        if not t1 > t0:
            raise ValueError(f"empty time range {t0:g}..{t1:g} s (log: {self.t_start:g}.."
                             f"{self.t_end:g} s)")
        if not fps > 0 or not speed > 0:
            raise ValueError("fps and speed must be > 0")
        return FramePlan(t0, t1, float(fps), float(speed))

    def index(self, times) -> np.ndarray:
        """Record index per time: the last record at or before it."""
        return np.clip(np.searchsorted(self.t, np.asarray(times) + 1e-9, side="right") - 1,
                       0, len(self.t) - 1)

    def sample(self, k: int, source: str = "truth") -> PoseSample:
        r = self.rec[k]
        if source == "truth":
            pos, q = r["true_pos"], r["true_q"]
        elif source == "estimate":
            pos, q = r["est_pos"], r["est_q"]
        else:
            raise ValueError(f"unknown source {source!r}")
        kind_fields = {"record": r}
        if self.joint is not None:
            kind_fields["joint_angle_rad"] = self.joint[k]
        if self.surface is not None:
            kind_fields["surface_angle_rad"] = self.surface[k]
        return PoseSample(float(self.t[k]), tuple(float(x) for x in pos),
                          tuple(float(x) for x in q), self.servo[k], self.rotor[k],
                          kind_fields=kind_fields)
