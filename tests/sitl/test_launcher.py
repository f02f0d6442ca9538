"""The `sitl` launcher contract: banner, --help, signals, a dying child, bad arguments."""
import os
import signal
import subprocess
import sys
import time

import pytest

from tests.sitl.conftest import REPO, Sitl

pytestmark = pytest.mark.sitl


def test_help_documents_every_flag():
    out = subprocess.run([sys.executable, "-m", "sitl.launcher", "--help"], capture_output=True,
                         text=True, cwd=REPO).stdout
    for flag in ("--airframe", "--speedup", "--mavlink", "--instance", "--home", "--state-dir",
                 "--count", "--offset-line"):
        assert flag in out
    assert "udpout" in out and "tcpin" in out


@pytest.mark.parametrize("args,msg", [(["--airframe", "nope"], "unknown airframe"),
                                      (["--speedup", "-1"], "speedup"),
                                      (["--mavlink", "serial:/dev/x"], "bad --mavlink"),
                                      (["--home", "91,0,0"], "home"),
                                      (["--count", "0"], "--count must be"),
                                      (["--count", "3", "--instance", "199"],
                                       "--instance must be 0..198 with --count 3"),
                                      (["--count", "2", "--offset-line", "90"],
                                       "--offset-line must be BEARING,DIST"),
                                      (["--mavlink", "udpin:999.1.1.1:14550"],
                                       "--mavlink udpin:999.1.1.1:14550: unknown host "
                                       "'999.1.1.1'")])
def test_bad_arguments_exit_nonzero_with_one_line(args, msg):
    r = subprocess.run([sys.executable, "-m", "sitl.launcher", *args], capture_output=True,
                       text=True, cwd=REPO, timeout=30)
    assert r.returncode != 0
    assert msg in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_banner_and_sigterm_stops_both_within_seconds(tmp_path, sitl_factory):
    s, g = sitl_factory(speedup=1)
    out = s.output()
    assert "os4" in out and "real time" in out and f"udpout:127.0.0.1:{s.gcs_port}" in out
    children = subprocess.run(["pgrep", "-P", str(s.proc.pid)], capture_output=True,
                              text=True).stdout.split()
    assert len(children) == 2
    t0 = time.monotonic()
    assert s.stop(signal.SIGTERM) == 0
    assert time.monotonic() - t0 < 5.0
    for pid in children:
        with pytest.raises(ProcessLookupError):
            os.kill(int(pid), 0)


def test_sigint_exits_zero(tmp_path, sitl_factory):
    s, g = sitl_factory(speedup=1)
    assert s.stop(signal.SIGINT) == 0


def test_dead_physics_stops_autopilot_and_exits_nonzero(tmp_path, sitl_factory):
    s, g = sitl_factory(speedup=1)
    children = subprocess.run(["pgrep", "-f", f"simbridge.cli.*--instance {s.instance} "],
                              capture_output=True, text=True).stdout.split()
    assert children
    os.kill(int(children[0]), signal.SIGKILL)
    s.proc.wait(10)
    assert s.proc.returncode != 0
    assert "simbridge exited" in s.output()


def test_parameters_persist_in_state_dir(tmp_path, sitl_factory):
    s, g = sitl_factory(speedup=0)
    for _ in range(5):                  # PARAM_SET is retried by clients until PARAM_VALUE
        g.m.mav.param_set_send(g.m.target_system, 1, b"WPNAV_SPEED", 750.0, 9)
        try:
            g.wait(lambda: g.last["PARAM_VALUE"].param_id == "WPNAV_SPEED"
                   and g.last["PARAM_VALUE"].param_value == 750.0, sim_s=1e9, wall_s=1.0,
                   what="PARAM_VALUE")
            break
        except AssertionError:
            continue
    assert g.last["PARAM_VALUE"].param_value == 750.0
    assert s.stop() == 0
    assert "WPNAV_SPEED 750" in (s.state_dir / "params.parm").read_text()


def test_two_instances_side_by_side(tmp_path, sitl_factory):
    """--instance N: system id 1+N and its own physics port, so vehicles run side by side."""
    s1, g1 = sitl_factory(speedup=0)
    s2, g2 = sitl_factory(speedup=0)
    assert g1.m.target_system == s1.instance + 1
    assert g2.m.target_system == s2.instance + 1
    g1.takeoff(3.0)                                # one flies, the other stays on the ground
    g2.pump(0.5)
    assert g1.armed() and not g2.armed()
    assert -g2.pos()[2] < 0.2
    assert f"9002" not in s2.output() and f"{9002 + 10 * s2.instance}" in s2.output()


@pytest.mark.parametrize("speedup", [1, 4])
def test_speedup_paces_simulated_time(tmp_path, sitl_factory, speedup):
    s, g = sitl_factory(speedup=speedup)
    g.pump(0.5)
    t_sim0, t_wall0 = g.t_sim, time.monotonic()
    while time.monotonic() - t_wall0 < 3.0:
        g.pump(0.1)
    ratio = (g.t_sim - t_sim0) / (time.monotonic() - t_wall0)
    assert ratio == pytest.approx(speedup, rel=0.15)


def test_scripted_fault_reaches_simbridge(tmp_path, sitl_factory):
    """sitl --fault passes scripted faults to simbridge: GPS lost from t = 0 means no fix."""
    s, g = sitl_factory(speedup=0, extra=("--fault", "gps.mode=lost@0"))
    g.pump(1.0)
    g.wait(lambda: "GPS_RAW_INT" in g.last, what="GPS_RAW_INT")
    t0 = g.t_sim
    g.wait(lambda: g.t_sim - t0 > 5.0, what="5 s of sim time")
    assert g.last["GPS_RAW_INT"].fix_type < 3


def test_negative_wind_is_passed_through(tmp_path, sitl_factory):
    s, g = sitl_factory(speedup=0, extra=("--wind=-3,0,0",))     # "=" for a leading minus
    g.pump(0.5)
    assert s.proc.poll() is None


def test_a_second_sitl_on_taken_ports_says_what_to_do(tmp_path):
    """Issue #17 item 5: a second `sitl` on an instance whose ports are taken prints no banner
    and one line naming --instance; without --instance it takes the first free instance and
    says which; the banner comes once both processes are up."""
    from sitl.testing import free_udp_port
    first = Sitl(tmp_path / "a", speedup=0)
    try:
        first.wait_ready()
        out = first.output()
        assert out.index("simbridge: first frame") < out.index("sitl: os4")   # both up first
        r = subprocess.run([sys.executable, "-m", "sitl.launcher", "--instance",
                            str(first.instance), "--speedup", "0", "--state-dir",
                            str(tmp_path / "b"), "--mavlink", f"udpout:127.0.0.1:{free_udp_port()}"],
                           capture_output=True, text=True, cwd=REPO, timeout=30)
        assert r.returncode == 2 and r.stdout == ""
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert (f"sitl: physics port udp 127.0.0.1:{9002 + 10 * first.instance} (instance "
                f"{first.instance}) is in use: another sitl is running here? use --instance "
                ) in r.stderr
    finally:
        assert first.stop() == 0
    import socket
    hold = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)      # instance 0's physics port
    try:
        try:
            hold.bind(("127.0.0.1", 9002))
        except OSError:
            pass                                  # someone else's sitl holds it: as good
        p = subprocess.Popen([sys.executable, "-m", "sitl.launcher", "--speedup", "0",
                              "--state-dir", str(tmp_path / "c"), "--mavlink",
                              f"udpout:127.0.0.1:{free_udp_port()}"], stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True, cwd=REPO)
        try:
            lines = []
            while not any(ln.startswith("sitl: os4") for ln in lines):
                ln = p.stdout.readline()
                assert ln, "".join(lines)
                lines.append(ln)
            text = "".join(lines)
            assert "sitl: physics port udp 127.0.0.1:9002 (instance 0) is in use: another sitl " \
                   "is running here; using --instance " in text, text
            n = int(text.split("using --instance ")[1].split()[0])
            assert n > 0 and f"sysid {n + 1} | physics udp 127.0.0.1:{9002 + 10 * n}" in text
        finally:
            p.send_signal(signal.SIGTERM)
            assert p.wait(15) == 0
    finally:
        hold.close()


def test_banner_warns_of_unsigned_listeners_after_each_vehicles_links(tmp_path):
    """Issue #15 item 5: a listening link bound to every interface without signing gets one
    warning line in the banner, after the URL lines of the vehicle it belongs to (`--count 2`:
    vehicle k listens on the port + 10 k); a loopback listener gets none."""
    from sitl.testing import claim_block, free_udp_port
    slots = claim_block(2)
    try:
        base = slots[0].instance
        wide, lo = slots[0].gcs_port(0), slots[0].gcs_port(1)
        s = Sitl(tmp_path, instance=base, speedup=0, links=[free_udp_port()],
                 mavlink_urls=[f"udpin:0.0.0.0:{wide}", f"udpin:127.0.0.1:{lo}"],
                 extra=["--count", "2"])
        try:
            s.wait_ready(timeout=90, text="Ctrl-C stops")
            lines = s.output().splitlines()
        finally:
            assert s.stop() == 0
    finally:
        for slot in slots:
            slot.release()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("sitl: 2 x os4"))
    end = next(i for i, ln in enumerate(lines) if "Ctrl-C stops all vehicles" in ln)
    blocks, cur = [], None
    for ln in lines[start + 1:end]:
        if ln.startswith("  vehicle "):
            cur = []
            blocks.append(cur)
        elif cur is not None and ln.startswith("    "):
            cur.append(ln.strip())
    assert len(blocks) == 2, lines[start:end + 1]
    for k, block in enumerate(blocks):
        warns = [ln for ln in block if ln.startswith("WARNING:")]
        assert len(warns) == 1, block
        assert warns[0].startswith(f"WARNING: udpin:0.0.0.0:{wide + 10 * k} listens on every "
                                   "interface without signing"), block
        assert block.index(warns[0]) == len(block) - 1, block          # after the URL lines
        assert any(ln.startswith(f"udpin:127.0.0.1:{lo + 10 * k}") for ln in block), block
