"""Hostile MAVLink while hovering (issue #15 item 1): seeded, ~20 s of flood.

Three kinds of input, all built with pymavlink (never hand-encoded):
- random datagrams and mutated valid packets (flipped/truncated/extended bytes), from a socket of
  their own (the vehicle keeps a parser per peer: garbage that swallows the bytes after it cannot
  eat the requests whose answers are counted);
- well-formed messages with hostile values (NaN, +-inf, huge, negative, out-of-range ints) in the
  float and integer fields of every message the vehicle accepts: SET_POSITION_TARGET_*,
  SET_ATTITUDE_TARGET, COMMAND_LONG/INT of every supported command, MISSION_* with out-of-range
  seq/counts/types, PARAM_SET (known names with invalid values, unknown names), FTP with bad
  sessions/offsets/sizes/paths/opcodes, SETUP_SIGNING, MANUAL_CONTROL.

Each hostile value is chosen to be invalid for the request (a valid request, e.g. NAV_LAND or a
PARAM_SET in range, would legitimately change the flight or the stored state): LAND, RTL and
LOITER_UNLIM are left out because every form of them is a valid request.

Asserts: the vehicle keeps hovering within HOVER_BOUND_M of where it was, stays in GUIDED and
armed; every answerable request gets its protocol answer (COMMAND_ACK, PARAM_VALUE/PARAM_ERROR,
MISSION_ACK, FTP reply); params.parm, mission/fence/rally.json are byte-identical and the
parameters read back over MAVLink are unchanged; no signing key was stored; the STATUSTEXTs stay
within the shared limiter's bound (autopilot/mavlink/textlimit.py).

Knobs for a hand run: FUZZ_SEED (default 15), FUZZ_S (seconds of flood, default 20), FUZZ_ONLY (one generator, e.g.
`FUZZ_ONLY=target_local`, to find which kind of message moves the vehicle).
"""
from __future__ import annotations

import hashlib
import math
import os
import random
import socket
import struct
import time

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

from autopilot.mavlink import textlimit  # noqa: E402
from autopilot.params.store import load_schema  # noqa: E402

pytestmark = pytest.mark.sitl
M = mavutil.mavlink
NAN, INF = math.nan, math.inf

SEED = int(os.environ.get("FUZZ_SEED", 15))
FUZZ_S = float(os.environ.get("FUZZ_S", 20.0))
HOVER_BOUND_M = 1.0             # horizontal and vertical, from the hover point
ANSWERED_MIN = 0.99             # loopback UDP under a flood may drop a reply or two

# floats no command accepts as a meaningful value (0.5 and small numbers are left out: they are
# valid for several commands, e.g. a 0.5 deg CONDITION_YAW)
HOSTILE = (NAN, INF, -INF, 1e38, -1e38, 3.4e38, -3.4e38, -12345.5, 2147483648.0)
NO_NAN = tuple(v for v in HOSTILE if v == v)
# setpoints: -12345.5 m is a valid target 12 km away (the limit is 200 km): beyond every limit
TARGET = (NAN, INF, -INF, 1e38, -1e38, 3.4e38, -3.4e38, 2147483648.0, -1e6)
HOSTILE_I32 = (-2 ** 31, 2 ** 31 - 2, 1_000_000_000, -1_999_999_999)   # lat/lon > 90/180 deg
HOSTILE_FRAMES = (0, 1, 2, 3, 5, 6, 10, 11, 99, 255)
# (command, per-parameter pools p1..p7); None = HOSTILE
COMMANDS = {
    M.MAV_CMD_COMPONENT_ARM_DISARM: {},
    M.MAV_CMD_DO_SET_MODE: {},
    M.MAV_CMD_NAV_TAKEOFF: {},
    M.MAV_CMD_MISSION_START: {0: NO_NAN, 1: NO_NAN},                  # NaN = "from the start"
    M.MAV_CMD_DO_SET_MISSION_CURRENT: {},
    M.MAV_CMD_DO_REPOSITION: {4: NO_NAN, 5: NO_NAN},                  # NaN = "stay here"
    M.MAV_CMD_DO_CHANGE_SPEED: {},
    M.MAV_CMD_CONDITION_YAW: {},
    M.MAV_CMD_DO_SET_HOME: {},
    M.MAV_CMD_REQUEST_MESSAGE: {},
    M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: {},
    M.MAV_CMD_GET_HOME_POSITION: {},
    M.MAV_CMD_SET_MESSAGE_INTERVAL: {},
    M.MAV_CMD_GET_MESSAGE_INTERVAL: {},
    M.MAV_CMD_RUN_PREARM_CHECKS: {},
    M.MAV_CMD_PREFLIGHT_STORAGE: {},
    M.MAV_CMD_DO_FLIGHTTERMINATION: {0: (NAN, INF, -INF, -1e38, -12345.5)},   # > 0.5 terminates
    M.MAV_CMD_DO_SET_STANDARD_MODE: {},
    M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: {},
    M.MAV_CMD_INJECT_FAILURE: {},
    31999: {}, 0: {}, 65535: {},                                       # unknown
}
FTP_PATHS = (b"@PARAM/../../x", b"@PARAM/../params.parm", b"/etc/passwd", b"../../../../x",
             b"@PARAM/param.pck\xff\xfe", b"@PARAM//param.pck/..", b"@SYS/x", b"",
             b"@PARAM/param.pck?start=-5&count=99999999999999999999", b"A" * 239)
FTP_OPCODES = (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 99, 128, 129, 255)
STATE_FILES = ("params.parm", "mission.json", "fence.json", "rally.json", "signing.json")


def _digest(state_dir):
    out = {}
    for name in STATE_FILES:
        p = state_dir / name
        out[name] = hashlib.sha256(p.read_bytes()).hexdigest() if p.exists() else None
    return out


def _bad_param_values(meta, rng):
    """Values that PARAM_SET must refuse for this parameter."""
    span = max(1.0, meta.max - meta.min)
    vals = [NAN, INF, -INF, meta.max + span + 1.0, meta.min - span - 1.0, 3.4e38, -3.4e38,
            struct.unpack("<f", struct.pack("<i", rng.randint(1, 2 ** 20)))[0]]   # bytewise int
    if meta.is_int:
        vals.append(math.floor(meta.min) + 0.5 if meta.min + 0.5 <= meta.max else meta.max + 7)
    return vals


class Fuzzer:
    def __init__(self, rng, sysid, names, metas):
        self.rng, self.sysid = rng, sysid
        self.names, self.metas = names, metas
        self.enc = M.MAVLink(None, 250, 190)                 # the judge's own ids
        self.junk_enc = M.MAVLink(None, 251, 191)
        self.sent = {"command": 0, "param": 0, "mission": 0, "ftp": 0, "silent": 0}
        self.ftp_seq = 0

    def f(self, pool=None):
        return self.rng.choice(HOSTILE if pool is None else pool)

    def i32(self):
        return self.rng.choice(HOSTILE_I32)

    # -- well-formed hostile messages: (category, message) ------------------------------------
    def command(self):
        r, cmd = self.rng, self.rng.choice(list(COMMANDS))
        pools = COMMANDS[cmd]
        p = [self.f(pools.get(i)) for i in range(7)]
        if r.random() < 0.5:
            return "command", M.MAVLink_command_long_message(self.sysid, 1, cmd, r.randint(0, 255),
                                                             *p)
        return "command", M.MAVLink_command_int_message(
            self.sysid, 1, r.choice(HOSTILE_FRAMES), cmd, r.randint(0, 1), r.randint(0, 1),
            p[0], p[1], p[2], p[3], self.i32(), self.i32(), p[6])

    def target_local(self):
        r = self.rng
        return "silent", M.MAVLink_set_position_target_local_ned_message(
            r.choice((0, 2 ** 32 - 1, r.randint(0, 2 ** 32 - 1))), self.sysid, 1,
            r.choice((1, 7, 8, 9, 0, 21, 255)), r.randint(0, 0xFFFF),
            *(self.f(TARGET) for _ in range(11)))

    def target_global(self):
        r = self.rng
        return "silent", M.MAVLink_set_position_target_global_int_message(
            r.randint(0, 2 ** 32 - 1), self.sysid, 1, r.choice(HOSTILE_FRAMES),
            r.randint(0, 0xFFFF), self.i32(), self.i32(), self.f(TARGET),
            *(self.f(TARGET) for _ in range(8)))

    def attitude(self):
        r = self.rng
        return "silent", M.MAVLink_set_attitude_target_message(
            r.randint(0, 2 ** 32 - 1), self.sysid, 1, r.randint(0, 255),
            [self.f() for _ in range(4)], self.f(), self.f(), self.f(), self.f())

    def manual(self):
        r = self.rng
        v = lambda: r.choice((-32768, 32767, -1001, 1001, r.randint(-32768, 32767)))  # noqa: E731
        return "silent", M.MAVLink_manual_control_message(self.sysid, v(), v(), v(), v(),
                                                          r.randint(0, 0xFFFF))

    def param(self):
        r = self.rng
        if r.random() < 0.3:
            raw = bytes(r.choice(b"ABCDEFGHIJKLMNOPQRSTUVWXYZ_0123456789\xff")
                        for _ in range(r.randint(1, 16)))
            if raw.decode("ascii", errors="replace").split("\0", 1)[0].strip() in self.metas:
                raw = b"NO_" + raw[:13]
            return "param", M.MAVLink_param_set_message(self.sysid, 1, raw, self.f(),
                                                        r.randint(0, 255))
        name = r.choice(self.names)
        value = r.choice(_bad_param_values(self.metas[name], r))
        return "param", M.MAVLink_param_set_message(self.sysid, 1, name.encode(), value,
                                                    r.randint(0, 255))

    def param_read(self):
        r = self.rng
        return "param", M.MAVLink_param_request_read_message(
            self.sysid, 1, b"NO_SUCH_" + bytes([r.randint(65, 90)]), r.choice((32767, 5000, 1000)))

    def mission(self):
        r = self.rng
        k = r.randrange(5)
        mtype = r.choice((0, 1, 2, 3, 77, 255))
        if k == 0:                                                   # counts beyond the store
            return "mission", M.MAVLink_mission_count_message(
                self.sysid, 1, r.choice((2001, 5000, 65535)), r.choice((0, 1, 2)))
        if k == 1:
            return "mission", M.MAVLink_mission_count_message(self.sysid, 1, r.randint(1, 9),
                                                              r.choice((3, 77, 255)))
        if k == 2:                                                   # seq beyond the plan
            cls = r.choice((M.MAVLink_mission_request_int_message,
                            M.MAVLink_mission_request_message))
            return "mission", cls(self.sysid, 1, r.choice((1000, 5000, 65535)), r.choice((0, 1, 2)))
        if k == 3:
            start, end = r.choice(((-5, 3), (1000, 2000), (3, 1), (-1, -1), (32767, 32767),
                                   (-32768, 5)))
            return "mission", M.MAVLink_mission_write_partial_list_message(
                self.sysid, 1, start, end, r.choice((0, 1, 2)))
        # an item no upload asked for, with hostile values everywhere; at least one field
        # invalid for any plan, in case an upload is open (inf param, bad frame or command)
        bad = r.randrange(3)
        p = [self.f() for _ in range(4)]
        if bad == 0:
            p[r.randrange(4)] = r.choice((INF, -INF))
        frame = 99 if bad == 1 else r.choice(HOSTILE_FRAMES)
        cmd = 65000 if bad == 2 else r.choice((16, 22, 177, 5000, 5001, 5100))
        return "silent", M.MAVLink_mission_item_int_message(
            self.sysid, 1, r.choice((0, 1, 2, 1000, 65535)), frame, cmd, r.randint(0, 255),
            r.randint(0, 255), *p, self.i32(), self.i32(), self.f(), mtype)

    def ftp(self):
        r = self.rng
        op = r.choice(FTP_OPCODES)
        data = r.choice(FTP_PATHS) if op in (3, 4, 6, 7, 8, 9, 10, 11, 13, 14, 16) else \
            bytes(r.getrandbits(8) for _ in range(r.randint(0, 20)))
        self.ftp_seq = (self.ftp_seq + r.choice((1, 1, 1, 0, 7))) & 0xFFFF
        hdr = struct.pack("<HBBBBBBI", self.ftp_seq, r.choice((0, 1, 7, 200, 255)), op,
                          r.choice((0, len(data), 239, 240, 255)), r.randint(0, 255),
                          r.randint(0, 1), r.randint(0, 255),
                          r.choice((0, 239, 2 ** 31, 2 ** 32 - 1, r.randint(0, 2 ** 32 - 1))))
        payload = list((hdr + data[:239]).ljust(251, b"\0"))
        cat = "silent" if op in (128, 129) else "ftp"                 # ACK/NAK: not requests
        return cat, M.MAVLink_file_transfer_protocol_message(0, self.sysid, 1, payload)

    def signing(self):
        r = self.rng
        now = int((time.time() - 1420070400) * 100_000)
        key, ts = r.choice(((bytes(32), now), (os.urandom(32), 1 << 48),
                            (os.urandom(32), 2 ** 64 - 1),
                            (os.urandom(32), now + 400 * 86400 * 100_000)))
        return "silent", M.MAVLink_setup_signing_message(self.sysid, 1, list(key), ts)

    def wrong_target(self):
        return "silent", M.MAVLink_command_long_message(
            (self.sysid % 254) + 1, 1, M.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0, 0)

    def next(self, enc=None):
        r = self.rng.random()
        gens = ((0.30, self.command), (0.40, self.param), (0.48, self.param_read),
                (0.60, self.mission), (0.72, self.ftp), (0.80, self.target_local),
                (0.86, self.target_global), (0.92, self.attitude), (0.96, self.manual),
                (0.98, self.signing), (1.01, self.wrong_target))
        only = os.environ.get("FUZZ_ONLY")
        if only:
            gens = [(1.01, getattr(self, only))]
        for p, g in gens:
            if r < p:
                cat, msg = g()
                self.sent[cat] += 1
                return msg.pack(enc or self.enc)

    # -- garbage, from its own socket ---------------------------------------------------------
    def junk(self, valid_pool):
        r = self.rng
        if r.random() < 0.4:
            return bytes(r.getrandbits(8) for _ in range(r.randint(1, 280)))
        b = bytearray(r.choice(valid_pool))
        k = r.randrange(4)
        if k == 0:
            for _ in range(r.randint(1, 3)):
                b[r.randrange(len(b))] ^= 1 << r.randrange(8)
        elif k == 1:
            b = b[:r.randint(1, len(b) - 1)]
        elif k == 2:
            b[1] = r.randint(0, 255)                               # length byte
        else:                                   # broken packet, garbage, a stray STX
            b[r.randrange(1, len(b))] ^= 0xFF
            b += bytes(r.getrandbits(8) for _ in range(r.randint(1, 40)))
            b[r.randrange(len(b))] = 0xFD
        return bytes(b)


def _read_params(g):
    got, count = g.fetch_all_params(timeout=20.0)
    assert count is not None and len(got) == count
    return {m.param_id: m.param_value for m in got.values()}


def test_fuzz_while_hovering(sitl_factory):
    s, g = sitl_factory()
    # stored state to protect: a changed parameter, a mission and a rally plan
    g.set_param("WPNAV_SPEED", 650.0)
    lat0, lon0 = -35.363262, 149.165237

    class It:
        def __init__(self, seq, cmd, frame, x, y, z, params=(0.0, 0.0, 0.0, 0.0)):
            self.seq, self.command, self.frame, self.autocontinue = seq, cmd, frame, 1
            self.params, self.x, self.y, self.z = params, x, y, z
    mission = [It(0, 16, 0, int(lat0 * 1e7), int(lon0 * 1e7), 584.0),
               It(1, 22, 6, 0, 0, 10.0)] + [
        It(i, 16, 6, int((lat0 + 1e-4 * i) * 1e7), int(lon0 * 1e7), 10.0 + i) for i in range(2, 6)]
    g.upload_mission(mission)
    g.upload_mission([It(0, M.MAV_CMD_NAV_RALLY_POINT, 6, int(lat0 * 1e7), int(lon0 * 1e7), 30.0)],
                     M.MAV_MISSION_TYPE_RALLY)
    g.takeoff(5.0)
    g.sleep_sim(2.0)
    hover = g.pos()
    params_before = _read_params(g)
    files_before = _digest(s.state_dir)
    assert files_before["params.parm"] and files_before["mission.json"]

    metas = load_schema()
    rng = random.Random(SEED)
    fz = Fuzzer(rng, g.sysid, sorted(metas), metas)
    valid_pool = [fz.next(fz.junk_enc) for _ in range(200)]    # answers would go to 251
    fz.sent = dict.fromkeys(fz.sent, 0)
    vehicle_addr = next(iter(g.m.clients))             # the autopilot's udpout socket
    junk_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    got = {"COMMAND_ACK": 0, "PARAM_VALUE": 0, "PARAM_ERROR": 0, "MISSION_ACK": 0,
           "FILE_TRANSFER_PROTOCOL": 0, "STATUSTEXT": 0}
    junk = 0
    worst = 0.0
    modes, armed = set(), True
    t0 = t_hb = time.monotonic()
    try:
        while time.monotonic() - t0 < FUZZ_S:
            if time.monotonic() - t_hb > 0.5:                    # we are still here (GCS failsafe)
                g.send_heartbeat()
                t_hb = time.monotonic()
            for _ in range(8):
                g.m.write(fz.next())
                junk_sock.sendto(fz.junk(valid_pool), vehicle_addr)
                junk += 1
            end = time.monotonic() + 0.004
            while time.monotonic() < end:
                m = g.m.recv_match(blocking=False)
                if m is None:
                    time.sleep(0.0005)
                    continue
                t = m.get_type()
                if t in got:
                    got[t] += getattr(m, "target_system", 250) == 250
                elif t == "LOCAL_POSITION_NED":
                    worst = max(worst, abs(m.x - hover[0]), abs(m.y - hover[1]),
                                abs(m.z - hover[2]))
                elif t == "HEARTBEAT" and m.get_srcSystem() == g.sysid:
                    modes.add(m.custom_mode)
                    armed = armed and bool(m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
        dt_fuzz = time.monotonic() - t0
        tail = time.monotonic() + 1.0                         # the last answers
        while time.monotonic() < tail:
            m = g.m.recv_match(blocking=True, timeout=0.05)
            if m is not None and m.get_type() in got:
                got[m.get_type()] += getattr(m, "target_system", 250) == 250
    finally:
        junk_sock.close()
    assert s.running(), s.output()[-3000:]
    sent = fz.sent
    n_sent = sum(sent.values())
    print(f"\nfuzz {dt_fuzz:.1f} s: {n_sent} hostile messages ({n_sent / dt_fuzz:.0f}/s, {sent}), "
          f"{junk} junk datagrams ({junk / dt_fuzz:.0f}/s); replies {got} "
          f"({sum(got.values()) / dt_fuzz:.0f}/s); STATUSTEXT {got['STATUSTEXT']} "
          f"({got['STATUSTEXT'] / dt_fuzz:.1f}/s); worst hover deviation {worst:.2f} m")
    # kept flying, where it was, in GUIDED
    assert armed and modes == {g.mode_number("GUIDED")}, modes
    assert worst < HOVER_BOUND_M, worst
    g.pump(0.5)
    p = g.pos()
    assert max(abs(p[i] - hover[i]) for i in range(3)) < HOVER_BOUND_M
    # every request answered by the protocol
    assert got["COMMAND_ACK"] >= ANSWERED_MIN * sent["command"], (got, sent)
    assert got["PARAM_VALUE"] + got["PARAM_ERROR"] >= ANSWERED_MIN * sent["param"], (got, sent)
    assert got["MISSION_ACK"] >= ANSWERED_MIN * sent["mission"], (got, sent)
    assert got["FILE_TRANSFER_PROTOCOL"] >= ANSWERED_MIN * sent["ftp"], (got, sent)
    # texts bounded by the shared limiter (its bursts, its rates, its reports, plus the
    # vehicle's own few)
    bound = (2 * textlimit.BURST + 2 * textlimit.RATE_PER_S * (dt_fuzz + 1.0)
             + (dt_fuzz + 1.0) / textlimit.REPORT_S + 5)
    assert got["STATUSTEXT"] <= bound, (got["STATUSTEXT"], bound)
    # stored state: byte-identical files, the same values read back, no signing key
    assert _digest(s.state_dir) == files_before
    assert files_before["signing.json"] is None
    assert _read_params(g) == params_before
    r = g.command(M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert r is not None and r.result == M.MAV_RESULT_ACCEPTED
