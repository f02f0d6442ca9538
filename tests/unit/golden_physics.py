"""Fixed actuator sequences for the physics golden test (tests/unit/test_physics_golden.py).

`record(name)` flies airframe `name` open loop for 2.5 s at 250 frames/s under a deterministic
PWM sequence (rotors around hover with a roll/pitch/yaw wobble, tilt servos sweeping, one motor
off at 2 s) and returns the per-frame state as arrays. The .npz next to this file was written by
`python -m tests.unit.golden_physics` on the code before the one-step-loop refactor; its
`accel` and `imu_accel` arrays were re-recorded when the accelerometer became the frame's mean
specific force instead of the last substep's (issue #17 item 11: a touchdown impulse in an
earlier substep was invisible to the IMU); every other array is the original recording.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sitl.airframe import load_airframe
from simbridge.simulator import Simulator

GOLDEN = Path(__file__).parent / "data" / "physics_golden.npz"
AIRFRAMES = ("os4", "os4x", "biotetra", "biotetra_ideal")
RATE = 250
SECONDS = 2.5
EVERY = 5          # keep every 5th frame (the file stays small)
KEYS = ("position", "velocity", "quaternion", "gyro", "accel", "rpm", "servos", "imu_gyro",
        "imu_accel", "battery")


def pwm_sequence(name: str, k: int) -> list[float]:
    """Frame k's 16 PWM values [us]."""
    t = k / RATE
    pwm = [0.0] * 16
    if name.startswith("biotetra"):
        for i in range(4):
            pwm[i] = 1615.0 + 20.0 * math.sin(2.0 * t + i)
            pwm[4 + i] = 1500.0 + 120.0 * math.sin(1.3 * t + 0.5 * i)              # alpha
            pwm[8 + i] = 1500.0 + (-1) ** i * 100.0 + 150.0 * math.sin(0.9 * t + i)  # beta
    else:
        for i in range(4):
            pwm[i] = 1680.0 + 4.0 * math.sin(3.0 * t + 1.7 * i) + (0.5 if i % 2 else -0.5)
    return pwm


def record(name: str) -> dict[str, np.ndarray]:
    sim = Simulator(load_airframe(name), seed=7)
    sim.faults.add_scheduled(2.0, {"motor": {"instance": 2, "mode": "off"}})
    out: dict[str, list] = {k: [] for k in KEYS}
    for k in range(1, int(SECONDS * RATE) + 1):
        s = sim.step_frame(pwm_sequence(name, k), RATE)
        out["position"].append(s["position"])
        out["velocity"].append(s["velocity"])
        out["quaternion"].append(s["quaternion"])
        out["gyro"].append(s["imu"]["gyro"])
        out["accel"].append(s["imu"]["accel_body"])
        out["rpm"].append(s["rpm"])
        out["servos"].append(s.get("servos", []))
        out["imu_gyro"].append(s["sensors"]["imu"]["gyro"])
        out["imu_accel"].append(s["sensors"]["imu"]["accel"])
        b = s["battery"]
        out["battery"].append([b["voltage"], b["current"], b["consumed_mah"]])
    return {k: np.array(v[EVERY - 1::EVERY], float) for k, v in out.items()}


if __name__ == "__main__":
    np.savez_compressed(GOLDEN, **{f"{n}/{k}": v for n in AIRFRAMES
                                   for k, v in record(n).items()})
    print(f"wrote {GOLDEN}")
