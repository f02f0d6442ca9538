"""Every console script: `--version` from the installed metadata, `--log-level`, one log format."""
import subprocess
import sys
from importlib.metadata import version

import pytest

from tests.sitl.conftest import REPO

MODULES = {"sitl": "sitl.launcher", "autopilot": "autopilot.cli", "simbridge": "simbridge.cli"}


def _py(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=REPO,
                          timeout=60)


@pytest.mark.parametrize("prog", sorted(MODULES))
def test_version(prog):
    r = _py("-m", MODULES[prog], "--version")
    assert r.returncode == 0 and r.stdout == f"{prog} (pysitl) {version('pysitl')}\n", r.stderr


@pytest.mark.parametrize("prog", sorted(MODULES))
def test_bad_log_level_is_a_one_line_usage_error(prog):
    r = _py("-m", MODULES[prog], "--log-level", "loud")
    assert r.returncode == 2
    assert "--log-level" in r.stderr.strip().splitlines()[-1] and "loud" in r.stderr


def test_log_format_and_levels():
    code = ("import logging\n"
            "from sitl.cli_common import setup_logging\n"
            "setup_logging('prog', '{level}')\n"
            "own, other = logging.getLogger('autopilot.x'), logging.getLogger('otherlib')\n"
            "own.debug('d'); own.info('i'); own.warning('w'); own.error('e')\n"
            "other.info('other i'); other.warning('other w')\n")
    assert _py("-c", code.format(level="warning")).stderr == "prog: w\nprog: e\nprog: other w\n"
    assert _py("-c", code.format(level="info")).stderr == \
        "prog: i\nprog: w\nprog: e\nprog: other w\n"
    assert _py("-c", code.format(level="error")).stderr == "prog: e\nprog: other w\n"
    assert _py("-c", code.format(level="debug")).stderr.splitlines() == [
        "prog: DEBUG autopilot.x: d", "prog: INFO autopilot.x: i", "prog: WARNING autopilot.x: w",
        "prog: ERROR autopilot.x: e", "prog: WARNING otherlib: other w"]


def test_simbridge_import_skips_the_gl_context_without_leaking_mujoco_gl():
    """simbridge's MuJoCo import skips the OpenGL context (start-up), and MUJOCO_GL is gone
    again after it: a process importing simbridge.cli (the test suite) must not hand
    MUJOCO_GL=disable to the children it starts (sitl-render could not render)."""
    code = ("import os, sys; os.environ.pop('MUJOCO_GL', None); import simbridge.cli; "
            "gl = sys.modules['mujoco.rendering.classic.gl_context']; "
            "print(os.environ.get('MUJOCO_GL'), hasattr(gl, 'GLContext'))")
    r = _py("-c", code)
    assert r.returncode == 0 and r.stdout.split() == ["None", "False"], r.stderr
