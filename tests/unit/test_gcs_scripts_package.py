"""gcs_scripts is a package: every script runs as `python -m gcs_scripts.NAME`, as
`python gcs_scripts/NAME.py` and through its console entry point; nothing edits sys.path; the
scripts talk MAVLink and share only format code with the vehicle."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCRIPTS = ["takeoff_land", "mission", "params", "plot_log", "figure8", "omni_rotate",
           "module_failure", "arm_reach"]
ENTRY_POINTS = {k: v for k, v in tomllib.loads((REPO / "pyproject.toml").read_text())
                ["project"]["scripts"].items() if v.startswith("gcs_scripts.")}


def _help(cmd, cwd):
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.startswith("usage:"), r.stdout
    return r.stdout


@pytest.mark.parametrize("name", SCRIPTS)
def test_module_and_file_help(name, tmp_path):
    by_module = _help([sys.executable, "-m", f"gcs_scripts.{name}", "--help"], REPO)
    by_file = _help([sys.executable, str(REPO / "gcs_scripts" / f"{name}.py"), "--help"],
                    tmp_path)
    assert by_module.split("\n", 1)[1] == by_file.split("\n", 1)[1]    # same options


def test_every_script_has_an_entry_point():
    assert sorted(ENTRY_POINTS) == sorted(["sitl-takeoff-land", "sitl-mission", "sitl-params",
                                           "sitl-plot-log", "sitl-figure8", "sitl-omni-rotate",
                                           "sitl-module-failure", "sitl-arm-reach"])
    assert sorted(v.split(":")[0].split(".")[1] for v in ENTRY_POINTS.values()) == sorted(SCRIPTS)


@pytest.mark.parametrize("script", sorted(ENTRY_POINTS))
def test_entry_point_help(script, tmp_path):
    """What the console-script wrapper does (import module, call main); and the installed
    wrapper itself when this environment has it (after `pip install -e .`)."""
    mod, fn = ENTRY_POINTS[script].split(":")
    _help([sys.executable, "-c", f"import sys; from {mod} import {fn}; sys.exit({fn}(['--help']))"],
          tmp_path)
    exe = Path(sys.executable).with_name(script)
    if exe.exists() or shutil.which(script):
        _help([str(exe if exe.exists() else shutil.which(script)), "--help"], tmp_path)


@pytest.mark.parametrize("script", sorted(ENTRY_POINTS))
def test_entry_point_version(script, tmp_path):
    """Every console script answers --version with the distribution's version."""
    ver = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["version"]
    mod, fn = ENTRY_POINTS[script].split(":")
    r = subprocess.run([sys.executable, "-c",
                        f"import sys; from {mod} import {fn}; sys.exit({fn}(['--version']))"],
                       capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.strip().endswith(f"(pysitl) {ver}"), r.stdout


def test_no_sys_path_edits_in_scripts_or_tests():
    edit = re.compile(r"sys\.path\s*(\.\s*(insert|append|extend)\s*\(|\[[^\]]*\]\s*=|\+=|=)")
    me = Path(__file__).resolve()
    hits = [f"{p.relative_to(REPO)}:{i}" for folder in ("gcs_scripts", "tests")
            for p in (REPO / folder).rglob("*.py") if p.resolve() != me
            for i, line in enumerate(p.read_text().splitlines(), 1) if edit.search(line)]
    assert hits == []


def test_scripts_import_only_format_code_from_the_vehicle():
    """MAVLink only: from the vehicle packages, the scripts share the param-file and flight-log
    formats and the shared geometry module (sitl.geometry), nothing else (no estimator or
    control code)."""
    allowed = {"autopilot.params.files", "autopilot.logs.flight_log", "sitl.geometry"}
    rx = re.compile(r"^\s*from\s+((?:autopilot|simbridge|sitl)[\w.]*)\s+import\s+([\w, ]+)"
                    r"|^\s*import\s+((?:autopilot|simbridge|sitl)[\w.]*)", re.M)
    bad = []
    for p in sorted((REPO / "gcs_scripts").glob("*.py")):
        for m in rx.finditer(p.read_text()):
            if m.group(3):
                bad += [] if m.group(3) in allowed else [f"{p.name}: {m.group(3)}"]
                continue
            for name in (n.strip() for n in m.group(2).split(",")):
                if m.group(1) not in allowed and f"{m.group(1)}.{name}" not in allowed:
                    bad.append(f"{p.name}: {m.group(1)}.{name}")
    assert bad == []
