"""A normal (non-editable) `pip install .`, used from outside the checkout, boots and flies.

The wheel is built once from a clean copy of the checkout (`pip wheel .`, what `pip install .`
does) and installed with --no-deps into a fresh venv that sees the dependencies already
installed here through a .pth file. A .pth adds plain directories: the .pth files inside them
(an editable install's import finder) are not run, so the venv imports `sitl`, `autopilot` and
`simbridge` from the wheel only, and the test checks that it does. The first two tests are quick
checks of the installed files; the flight is the SITL-marked one.
"""
from __future__ import annotations

import os
import shutil
import signal
import site
import subprocess
import sys
import sysconfig
import tomllib
from pathlib import Path

import pytest

from tests.sitl.conftest import REPO, free_udp_port, next_instance

_NOT_SHIPPED = shutil.ignore_patterns(".git", "tests", "sitl-state", "build", "*.egg-info",
                                      "__pycache__", ".venv*", ".pytest_cache", "bench-out")


def _dependency_dirs() -> list[str]:
    """This interpreter's site-packages directories (where numpy, pymavlink, mujoco... are)."""
    dirs = [*site.getsitepackages(), sysconfig.get_paths()["purelib"],
            sysconfig.get_paths()["platlib"]]
    out = []
    for d in dirs:
        if d not in out and Path(d).is_dir() and Path(d).resolve() != REPO.resolve():
            out.append(d)
    return out


def _clean_env() -> dict[str, str]:
    """The environment without anything that would point Python at the checkout."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONHOME", "SITL_PARAMS_DIR", "VIRTUAL_ENV")}
    env["PYTHONNOUSERSITE"] = "1"
    return env


@pytest.fixture(scope="module")
def venv(tmp_path_factory) -> Path:
    """A fresh venv with the wheel of this checkout installed (not editable)."""
    tmp = tmp_path_factory.mktemp("install")
    src = tmp / "src"
    shutil.copytree(REPO, src, ignore=_NOT_SHIPPED)
    wheels = tmp / "wheels"
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                        str(wheels), str(src)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    (wheel,) = wheels.glob("pysitl-*.whl")
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True,
                   timeout=120)
    vpy = venv / "bin" / "python"
    purelib = subprocess.run([str(vpy), "-c", "import sysconfig; print(sysconfig.get_paths()"
                              "['purelib'])"], capture_output=True, text=True, check=True,
                             env=_clean_env()).stdout.strip()
    Path(purelib, "_dependencies_of_the_test_env.pth").write_text(
        "\n".join(_dependency_dirs()) + "\n")
    r = subprocess.run([sys.executable, "-m", "pip", "--python", str(vpy), "install", "-q",
                        "--no-deps", "--no-index", str(wheel)], capture_output=True, text=True,
                       timeout=300, env=_clean_env())
    assert r.returncode == 0, r.stdout + r.stderr
    return venv


def _run(venv: Path, cwd: Path, *cmd: str) -> subprocess.CompletedProcess:
    exe = cmd[0] if cmd[0].startswith("/") else str(venv / "bin" / cmd[0])
    return subprocess.run([exe, *cmd[1:]], capture_output=True, text=True, cwd=cwd,
                          env=_clean_env(), timeout=120)


def test_installed_package_loads_airframes_and_schema_from_anywhere(venv, tmp_path):
    r = _run(venv, tmp_path, "python", "-c",
             "import sitl, autopilot, simbridge, sitl.airframe as a\n"
             "from autopilot.params.store import load_schema\n"
             "af = a.load_airframe('os4'); n = len(load_schema())\n"
             "print(sitl.__file__, autopilot.__file__, simbridge.__file__, af.source_path, n,"
             " *a.available_airframes())")
    assert r.returncode == 0, r.stderr
    files = r.stdout.split()
    site_dir = str(venv / "lib")
    assert all(f.startswith(site_dir) for f in files[:4]), files     # the wheel, not the checkout
    assert int(files[4]) > 100 and {"os4", "os4x", "biotetra"} <= set(files[5:])


def test_installed_console_scripts_have_version(venv, tmp_path):
    ver = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["version"]
    for prog in ("sitl", "autopilot", "simbridge", "sitl-takeoff-land", "sitl-mission"):
        r = _run(venv, tmp_path, prog, "--version")
        assert r.returncode == 0 and r.stdout.strip() == f"{prog} (pysitl) {ver}", r.stdout + r.stderr


def fly_takeoff_land(venv: Path, cwd: Path, gcs_port: int) -> None:
    """The flying step over MAVLink: the installed gcs_scripts.takeoff_land (GUIDED, arm, take
    off, hover, fly, land, auto-disarm), run from outside the checkout."""
    r = subprocess.run([str(venv / "bin" / "python"), "-m", "gcs_scripts.takeoff_land",
                        "--connect", f"udpin:127.0.0.1:{gcs_port}", "--alt", "5", "--hold", "3",
                        "--distance", "5"], capture_output=True, text=True, cwd=cwd,
                       env=_clean_env(), timeout=240)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "PASS: hover error" in r.stdout and "landed and disarmed" in r.stdout, r.stdout


@pytest.mark.sitl
def test_installed_sitl_boots_and_flies_from_outside_the_checkout(venv, tmp_path):
    run_dir = tmp_path / "anywhere"
    run_dir.mkdir()
    instance, port = next_instance(), free_udp_port()
    out_path = tmp_path / "sitl.log"
    with open(out_path, "w") as out:
        proc = subprocess.Popen([str(venv / "bin" / "sitl"), "--speedup", "0", "--instance",
                                 str(instance), "--mavlink", f"udpout:127.0.0.1:{port}"],
                                stdout=out, stderr=subprocess.STDOUT, cwd=run_dir,
                                env=_clean_env())
        try:
            fly_takeoff_land(venv, run_dir, port)
            children = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True,
                                      text=True).stdout.split()
            exes = {Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")[0].decode()
                    for pid in children}
            assert len(children) == 2 and exes == {str(venv / "bin" / "python")}, exes
        finally:
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
            code = proc.wait(15)
    assert code == 0, out_path.read_text()
    assert (run_dir / "sitl-state" / f"os4-{instance}").is_dir()      # state kept in the cwd
