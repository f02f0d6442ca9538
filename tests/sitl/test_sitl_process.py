"""sitl.testing.SitlProcess against a real `sitl`: stored params, seed and links, the client
connects, stop() ends it cleanly."""
import pytest

from gcs_scripts.client import Vehicle
from sitl.testing import SitlProcess

pytestmark = pytest.mark.sitl


def test_params_links_and_clean_stop(tmp_path):
    with SitlProcess(tmp_path, speedup=0, links=2, params={"WPNAV_SPEED": 750}, seed=7) as s:
        assert "--seed" in s.cmd and len(s.gcs_ports) == 2
        clients = [Vehicle(s.url(k)) for k in range(2)]
        try:
            for v in clients:
                assert v.connect(timeout=60, process=s) is not None
                assert v.sysid == s.sysid
            assert clients[1].read_param("WPNAV_SPEED") == 750
            s.wait_ready()
        finally:
            for v in clients:
                v.close()
        assert s.stop() == 0
    assert "sitl:" in s.output()
