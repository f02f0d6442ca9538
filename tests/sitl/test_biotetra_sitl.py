"""BioTetra (seed 000) experiments flown over UDP against `sitl`: the gcs_scripts run as a user
would run them, and the autopilot's own flight log (state dir) gives the truth-side figures."""
import re
import subprocess
import sys

import numpy as np
import pytest

from autopilot.logs.flight_log import read_flight_log
from tests.sitl.conftest import REPO, Sitl

pytestmark = pytest.mark.sitl


def _run(script, s, *args, timeout=400):
    r = subprocess.run([sys.executable, str(REPO / "gcs_scripts" / script),
                        "--connect", f"udpin:127.0.0.1:{s.gcs_port}", *args],
                       capture_output=True, text=True, timeout=timeout)
    print(r.stdout)
    return r


def _flight_log(s):
    logs = sorted((s.state_dir / "logs").glob("*.flight"))
    assert logs, "no flight log"
    return read_flight_log(logs[-1])[1]


def _mm(pattern, text):
    m = re.search(pattern, text)
    assert m, text
    return float(m.group(1))


def test_figure8_ideal_actuators_truth(tmp_path):
    """The seed's own figure: max position error <= 0.25 mm after the initial transient.
    In real time (1x, as the README's `sitl` runs): the script streams the setpoints as
    positions come in, and its latency in simulated time, not the control, sets the error on a
    loaded machine (0.47 mm as fast as possible and 0.41 mm at 4x beside parallel test runs;
    0.016 mm at 4x on a quiet one)."""
    s = Sitl(tmp_path, speedup=1, airframe="biotetra_ideal")
    try:
        r = _run("figure8.py", s, "--estimator", "truth", "--max-error", "0.00025",
                 "--plot", str(tmp_path / "figure8.png"))
        assert r.returncode == 0, r.stdout + r.stderr + s.output()
        assert (tmp_path / "figure8.png").stat().st_size > 10_000
        assert _mm(r"max ([0-9.]+) mm", r.stdout) <= 0.25
    finally:
        assert s.stop() == 0


def test_figure8_real_actuators_ekf(tmp_path):
    """Servo and motor dynamics, sensor noise and the EKF, on the RTK-class GNSS variant (1 cm):
    truth error from the autopilot's flight log, estimate error from the script.
    Measured here over one period after 10 s: truth vs eq. 29 max 16.6 mm, RMS 10.0 mm; estimate
    vs eq. 29 max 14.4 mm, RMS 6.2 mm (the EKF's own position error is 7.7 mm RMS). With
    biotetra.yaml's 0.3 m GPS the same run gives truth max 171 mm, RMS 83 mm: the estimator, not
    the control, decides (docs/biotetra.md)."""
    s = Sitl(tmp_path, speedup=0, airframe="biotetra_rtk")
    try:
        r = _run("figure8.py", s, "--estimator", "ekf", "--max-error", "0.03")
        assert r.returncode == 0, r.stdout + r.stderr + s.output()
        est_max = _mm(r"max ([0-9.]+) mm", r.stdout)
    finally:
        assert s.stop() == 0
    log = _flight_log(s)
    on8 = np.hypot(log["sp_vel"][:, 0], log["sp_vel"][:, 1]) > 1e-6   # never both 0 on the 8
    t = log["time_s"][on8]
    keep = (t >= t[0] + 10.0) & (t <= t[0] + 2 * np.pi / 0.135)     # after the transient
    fl = log[on8][keep]
    err = np.linalg.norm(fl["true_pos"] - fl["sp_pos"], axis=1)
    rms = float(np.sqrt((err ** 2).mean()))
    print(f"truth vs eq. 29: max {err.max() * 1000:.1f} mm, RMS {rms * 1000:.1f} mm;"
          f" script (estimate) max {est_max:.1f} mm")
    assert len(fl) > 30 * 200
    assert err.max() <= 0.02          # the target
    assert rms <= 0.015


def test_omni_rotate_full_turn(tmp_path):
    s = Sitl(tmp_path, speedup=0, airframe="biotetra")
    try:
        r = _run("omni_rotate.py", s, "--estimator", "truth", "--max-pos-error", "0.05",
                 "--plot", str(tmp_path / "rotate.png"))
        assert r.returncode == 0, r.stdout + r.stderr + s.output()
        assert _mm(r"within ([0-9.]+) cm", r.stdout) <= 5.0
        assert "attitude error: max" in r.stdout
        assert (tmp_path / "rotate.png").exists()
    finally:
        assert s.stop() == 0


@pytest.mark.parametrize("module", [1])          # module 2: the README sequence below
def test_module_failure_keeps_station_and_lands(tmp_path, module):
    s = Sitl(tmp_path, speedup=0, airframe="biotetra")
    try:
        r = _run("module_failure.py", s, "--estimator", "truth", "--module", str(module),
                 "--max-error", "0.3")
        assert r.returncode == 0, r.stdout + r.stderr + s.output()
        assert "landed and disarmed" in r.stdout
        assert f"Motor {module} failed" in r.stdout
    finally:
        assert s.stop() == 0


def test_readme_sequence_on_one_biotetra_sitl(tmp_path):
    """Issue #17: the README's BioTetra commands exactly as written, one after another on one
    `sitl --airframe biotetra` (the airframe's EKF on its 0.3 m GPS): each script's pass limit
    follows the estimator the vehicle reports (0.5 x EKF_GPS_P_NOISE for both;
    measured here 91-94 mm and 6.8-9.1 cm, against 150 mm and 15 cm) and says so.
    Paced at 4x (the README's `sitl` runs at 1x): as fast as possible with a core kept busy,
    the scripts' setpoint latency in simulated time gave 159 mm."""
    s = Sitl(tmp_path, speedup=4, airframe="biotetra")
    try:
        out = {}
        for script, args in (("figure8.py", ()), ("omni_rotate.py", ()),
                             ("module_failure.py", ("--module", "2"))):
            r = _run(script, s, *args, timeout=300)
            assert r.returncode == 0, script + ": " + r.stdout + r.stderr + s.output()
            assert "PASS" in r.stdout and "landed and disarmed" in r.stdout
            out[script] = r.stdout
        assert ("pass limit on the max error: 0.15 m = 0.5 x the GPS noise 0.3 m (estimator: "
                "ekf, EKF_GPS_P_NOISE)") in out["figure8.py"]
        assert "0.15 m = 0.5 x the GPS noise 0.3 m" in out["omni_rotate.py"]
        assert "Motor 2 failed" in out["module_failure.py"]
    finally:
        assert s.stop() == 0
