"""@PARAM/param.pck packing, checked with MAVProxy's own decoder."""
import struct

import pytest

from autopilot.params import param_pck as P
from autopilot.params.store import ParamStore, load_schema

param_ftp = pytest.importorskip("MAVProxy.modules.lib.param_ftp")


def _store():
    s = ParamStore(load_schema())
    s.set("WPNAV_SPEED", 812.5)
    s.set("ANGLE_MAX", 4500)
    s.set("FENCE_ENABLE", 1)
    return s


@pytest.mark.parametrize("block", [239, 110, 80, 27])
@pytest.mark.parametrize("with_defaults", [False, True])
def test_mavproxy_decodes_what_we_pack(block, with_defaults):
    s = _store()
    data = P.build(P.snapshot(s), len(s), with_defaults, block)
    magic, num, total = struct.unpack_from("<HHH", data)
    assert magic == (P.MAGIC_DEFAULTS if with_defaults else P.MAGIC) and num == total == len(s)
    pd = param_ftp.ftp_param_decode(data)
    assert pd is not None and len(pd.params) == len(s)
    for (name, value, ptype), want in zip(pd.params, s.names()):
        assert name.decode() == want
        assert ptype == P.PCK_TYPES[s.meta(want).type][0]
        assert abs(value - s.get(want)) <= 1e-6 * max(1.0, abs(value))
        if s.meta(want).is_int:
            assert isinstance(value, int)
    if with_defaults:
        d = {n.decode(): v for n, v, _ in pd.defaults}
        assert d["WPNAV_SPEED"] == 500.0 and d["ANGLE_MAX"] == 3000 and d["FENCE_ENABLE"] == 0
        assert d["RTL_ALT"] == s.default("RTL_ALT")
    else:
        assert pd.defaults is None


@pytest.mark.parametrize("block", [239, 80, 27])
def test_no_entry_crosses_a_block_boundary(block):
    s = _store()
    data = P.build(P.snapshot(s), len(s), True, block)
    # walk the file the way a decoder does, recording each entry's extent
    pos, spans = 6, []
    while pos < len(data):
        if data[pos] == 0:
            pos += 1
            continue
        t, plen = data[pos], data[pos + 1]
        size = {1: 1, 2: 2, 3: 4, 4: 4}[t & 0xF]
        n = 2 + (plen >> 4) + 1 + size * (2 if t >> 4 & 1 else 1)
        spans.append((pos, pos + n))
        pos += n
    assert len(spans) == len(s)
    for a, b in spans:
        assert a // block == (b - 1) // block, (a, b)


def test_prefix_compression_and_own_decoder():
    s = _store()
    data = P.build(P.snapshot(s), len(s))
    names = s.names()
    # shared prefixes make the file smaller than the names alone
    assert len(data) < 6 + sum(2 + len(n) + 4 for n in names)
    magic, num, total, entries = P.decode(data)
    assert [e[0] for e in entries] == names


def test_request_paths():
    assert P.PckRequest.parse("@PARAM/param.pck").with_defaults is False
    r = P.PckRequest.parse("@PARAM/param.pck?withdefaults=1")
    assert r.with_defaults and r.start == 0 and r.count is None
    r = P.PckRequest.parse("@PARAM/param.pck?start=5&count=3")
    s = _store()
    entries = P.snapshot(s, r)
    assert [e[0] for e in entries] == s.names()[5:8]
    assert P.PckRequest.parse("@SYS/threads.txt") is None
    assert P.PckRequest.parse("/etc/passwd") is None
