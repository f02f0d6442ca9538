"""gcs_scripts/plot_log.py runs on a short OfflineLoop flight log and writes its PNGs."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from autopilot.logs import FlightLog, read_flight_log
from tests.unit.test_logs_replay import fly

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "gcs_scripts" / "plot_log.py"
PNGS = ("position", "attitude", "estimator", "actuators")


def _run(log, out, *extra):
    r = subprocess.run([sys.executable, str(SCRIPT), str(log), "--out", str(out), *extra],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_plot_script_on_an_offline_flight(tmp_path):
    _, logs = fly(tmp_path, {"AHRS_EKF_TYPE": 0}, 2.0, 3.0)
    out = tmp_path / "plots"
    stdout = _run(logs.paths()["flight"], out, "--csv")
    for k in PNGS:
        p = out / f"001_{k}.png"
        assert p.stat().st_size > 10_000 and p.read_bytes()[:4] == b"\x89PNG"
        assert str(p) in stdout
    assert (out / "001.csv").exists()
    assert "max position tracking error" in stdout and "RMS estimator error" in stdout


def test_plot_script_draws_sigma_bounds_and_saturation(tmp_path):
    """A log with estimator sigmas and saturated frames (synthetic: copied from a real one)."""
    _, logs = fly(tmp_path, {"AHRS_EKF_TYPE": 0}, 2.0, 2.0)
    h, r = read_flight_log(logs.paths()["flight"])
    r = r.copy()
    r["sigma_pos"] = 0.3
    r["sigma_vel"] = 0.1
    r["sigma_att"] = 0.01
    r["saturated"][len(r) // 2: len(r) // 2 + 100] = True
    p = tmp_path / "009.flight"
    FlightLog(p).close()                                  # header only, then raw records
    with open(p, "ab") as f:
        f.write(r.tobytes())
    assert np.array_equal(read_flight_log(p)[1]["sigma_pos"], r["sigma_pos"])
    stdout = _run(p, tmp_path / "p2")
    assert "saturated: " in stdout and "saturated: 0.0%" not in stdout
    for k in PNGS:
        assert (tmp_path / "p2" / f"009_{k}.png").exists()
