"""MAVSDK-Python Param plugin against sitl: C-cast float and int parameters, types, refusals."""
import math

import pytest

pytest.importorskip("mavsdk")
from mavsdk.plugins.param import ParamError, ParamResult  # noqa: E402

pytestmark = pytest.mark.sitl


def test_float_and_int_params_read_write_and_refusals(drone):
    p = drone.param
    # floats (sitl/params/schema/position.yaml: WPNAV_SPEED float 20..2000, RTL_ALT float 200..300000)
    assert p.get_param_float("WPNAV_SPEED") == pytest.approx(500.0)
    p.set_param_float("WPNAV_SPEED", 750.0)
    assert p.get_param_float("WPNAV_SPEED") == pytest.approx(750.0)
    p.set_param_float("RTL_ALT", 1200.0)
    assert p.get_param_float("RTL_ALT") == pytest.approx(1200.0)

    # ints (ANGLE_MAX int16 1000..8000, RTL_LOIT_TIME int32 0..60000)
    assert p.get_param_int("ANGLE_MAX") == 3000
    p.set_param_int("ANGLE_MAX", 3500)
    assert p.get_param_int("ANGLE_MAX") == 3500
    p.set_param_int("RTL_LOIT_TIME", 2000)
    assert p.get_param_int("RTL_LOIT_TIME") == 2000

    # out of range: the set fails and the value stays
    with pytest.raises(ParamError):
        p.set_param_float("WPNAV_SPEED", 99999.0)
    assert p.get_param_float("WPNAV_SPEED") == pytest.approx(750.0)
    with pytest.raises(ParamError):
        p.set_param_int("ANGLE_MAX", 9000)   # int16 on the wire: 99999 would wrap
    assert p.get_param_int("ANGLE_MAX") == 3500
    # the reason comes as a STATUSTEXT on the requesting link (MAVSDK's status_text)
    drone.wait(lambda: "ANGLE_MAX" in drone.telemetry.status_text().text,
               "STATUSTEXT explaining the refusal", wall_s=5)

    # wrong type and unknown names are told apart
    with pytest.raises(ParamError) as e:
        p.get_param_int("WPNAV_SPEED")
    assert e.value.result == ParamResult.WRONG_TYPE
    with pytest.raises(ParamError) as e:
        p.get_param_float("NO_SUCH_PARAM")
    assert e.value.result == ParamResult.DOES_NOT_EXIST      # PARAM_ERROR from the vehicle

    # the whole list
    allp = p.get_all_params()
    names = {x.name: x.value for x in allp.float_params}
    ints = {x.name: x.value for x in allp.int_params}
    assert names["WPNAV_SPEED"] == pytest.approx(750.0) and ints["ANGLE_MAX"] == 3500
    assert len(names) + len(ints) > 40

    assert drone.rig.stop() == 0
    text = (drone.rig.sitl.state_dir / "params.parm").read_text()
    assert "WPNAV_SPEED 750" in text and "ANGLE_MAX 3500" in text
