"""Parameter file import/export: MAVProxy and QGroundControl formats, round trips, garbage."""
import math

from autopilot.params import files
from autopilot.params.store import ParamStore, load_schema


def _store(tmp_path=None):
    return ParamStore(load_schema(), storage_path=(tmp_path / "params.parm") if tmp_path else None)


def test_mavproxy_export_is_mavparm_format_and_round_trips():
    s = _store()
    s.set("WPNAV_SPEED", 812.5)
    s.set("EST_GYRO_KI", 0.0000123)
    text = files.export_mavproxy(files.store_items(s))
    lines = text.splitlines()
    assert len(lines) == len(s)
    assert "ANGLE_MAX        3000" in lines                       # "%-16.16s %d"
    assert "WPNAV_SPEED      812.500000" in lines                 # "%-16.16s %f"
    pf = files.parse(text)
    assert pf.format == "mavproxy" and not pf.errors
    for n in s.names():
        assert math.isclose(pf.values[n], s.get(n), rel_tol=1e-6, abs_tol=1e-9), n
    # and pymavlink's own reader accepts it
    from pymavlink import mavparm
    import tempfile, os
    with tempfile.NamedTemporaryFile("w", suffix=".parm", delete=False) as f:
        f.write(text)
    try:
        d = mavparm.MAVParmDict()
        d.load(f.name)
        assert d["WPNAV_SPEED"] == 812.5 and len(d) == len(s)
    finally:
        os.unlink(f.name)


def test_mavproxy_reader_variants():
    text = ("# saved by MAVProxy\n"
            "WPNAV_SPEED      600.000000\n"
            "RTL_ALT,2500   # Mission Planner style, comment after\n"
            "ANGLE_MAX 0xBB8 extra columns ignored\n"
            "\n   \n")
    pf = files.parse(text)
    assert pf.values == {"WPNAV_SPEED": 600.0, "RTL_ALT": 2500.0, "ANGLE_MAX": 3000.0}
    assert not pf.errors


def test_qgc_export_format_and_round_trip():
    s = _store()
    s.set("WPNAV_SPEED", 0.3 + 500)
    text = files.export_qgc(files.store_items(s), sysid=7, compid=1)
    lines = text.splitlines()
    assert lines[0] == "# Onboard parameters for Vehicle 7"
    assert "# Vehicle-Id Component-Id Name Value Type" in lines
    assert "7\t1\tANGLE_MAX\t3000\t4" in lines
    assert "7\t1\tEST_ATT_KP\t0.500000000000000000\t9" in lines
    assert "7\t1\tEST_GYRO_KI\t0.050000000745058060\t9" in lines      # the float32, 18 decimals
    assert "7\t1\tFENCE_ENABLE\t0\t2" in lines and "7\t1\tARMING_CHECK\t1\t6" in lines
    pf = files.parse(text)
    assert pf.format == "qgc" and not pf.errors and len(pf.values) == len(s)
    for n in s.names():
        assert math.isclose(pf.values[n], s.get(n), rel_tol=1e-6), n
        assert pf.types[n] == s.meta(n).mav_type
    s2 = _store()
    n, errs = files.apply(s2, pf, persist=False)
    assert n == len(s) and not errs and math.isclose(s2["WPNAV_SPEED"], 500.3, rel_tol=1e-6)


def test_qgc_reader_skips_other_components_and_bad_lines():
    text = ("# Onboard parameters for Vehicle 1\n#\n# Vehicle-Id Component-Id Name Value Type\n"
            "1\t1\tACRO_BAL_PITCH\t1.000000000000000000\t9\n"
            "1\t154\tCAM_TRIGG_TYPE\t1\t2\n"
            "1\t1\tBROKEN\n"
            "1\t1\tPARAM_X\tnot_a_number\t9\n"
            "1\t1\tPARAM_Y\t1.0\t123\n"
            "1\t1\tPARAM_I\t1.5\t6\n"
            "1\t1\tSTAT_RUNTIME\t246444\t6\n")
    pf = files.parse(text)
    assert pf.values == {"ACRO_BAL_PITCH": 1.0, "STAT_RUNTIME": 246444.0}
    assert len(pf.errors) == 5
    assert all(e.startswith("line ") for e in pf.errors)


def test_garbage_never_raises():
    for junk in (b"\x00\xff\xfe garbage \x81\n\x00", "A" * 100 + " 1\n", "NAME_ONLY\n",
                 "X nan\nY inf\nZ 1e999\n", "1\t1\tA\t1\n", None, 12345, "\t\t\t\t\n",
                 "# Onboard parameters for Vehicle 1\n" + "\x00" * 50):
        pf = files.parse(junk)
        assert isinstance(pf.values, dict) and isinstance(pf.errors, list)
    pf = files.parse("X nan\nY inf\nGOOD 1\n")
    assert pf.values == {"GOOD": 1.0} and len(pf.errors) == 2
    assert files.read_file("/nonexistent/dir/file.parm").errors


def test_apply_reports_rejections_and_leaves_values(tmp_path):
    s = _store(tmp_path)
    pf = files.parse("ANGLE_MAX 99999\nNO_SUCH_PARAM 1\nWPNAV_SPEED 700\nFENCE_TYPE 2.5\n")
    n, errs = files.apply(s, pf)
    assert n == 1 and len(errs) == 3
    assert s["ANGLE_MAX"] == s.default("ANGLE_MAX") and s["WPNAV_SPEED"] == 700
    assert "WPNAV_SPEED 700.0" in (tmp_path / "params.parm").read_text()


def test_export_files_are_detected():
    s = _store()
    items = files.store_items(s)
    assert files.detect_format(files.export_qgc(items)) == "qgc"
    assert files.detect_format(files.export_mavproxy(items)) == "mavproxy"
    assert files.export(items, "qgc") == files.export_qgc(items)
