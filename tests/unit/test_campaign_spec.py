"""sitl-campaign's file: schema errors name file:line and the key; expansion is a pure function of
the file (order, exclude, seeded draws, content ids); the pass condition; the results store."""
from __future__ import annotations

import json

import pytest

from sitl.campaign.spec import CampaignError, evaluate, parse_campaign
from sitl.campaign.store import Store

BASE = """\
name: t
runner: sitl
matrix:
  airframe: [os4]
  wind: [[0, 0, 0], [-3, 0, 0]]
  fault: [[], ["gps.mode=lost@30"]]
  seed: {range: [0, 3]}
script:
  module: gcs_scripts.takeoff_land
  args: ["--alt", "3", "--json-out", "{run_dir}/script.json"]
figures:
  hover: {from: script, key: hover_max_error_m}
  landed: {from: script, key: landed}
  track: {from: flight, fn: max_norm, a: sp_pos, b: true_pos, when: {sp_kind: 3}}
pass_if: "landed and hover < 0.2"
"""


def err(text: str) -> str:
    with pytest.raises(CampaignError) as e:
        parse_campaign(text, "c.yaml")
    return str(e.value)


@pytest.mark.parametrize("bad, where, what", [
    (BASE.replace("runner: sitl", "runner: sitl\nspeed: 3"), "c.yaml:3:", "speed: unknown key"),
    (BASE.replace("  seed: {range", "  seeds: {range"), "c.yaml:7:", "matrix.seeds: unknown key"),
    (BASE.replace("key: landed}", "key: landed, extra: 1}"), "c.yaml:13:",
     "figures.landed.extra: unknown key"),
    (BASE.replace("fn: max_norm", "fn: maxnorm"), "c.yaml:14:", "unknown flight-log function"),
    (BASE.replace("a: sp_pos", "a: sp_posn"), "c.yaml:14:", "no flight-log field 'sp_posn'"),
    (BASE.replace("gps.mode=lost@30", "gps.mode=lost"), "c.yaml:6:", "missing @TIME"),
    (BASE.replace("[-3, 0, 0]", "[-3, 0]"), "c.yaml:5:", "a wind is [north, east, down]"),
    (BASE.replace('"landed and hover < 0.2"', '"landed and hovr < 0.2"'), "c.yaml:15:",
     "unknown name 'hovr'"),
    (BASE.replace('"landed and hover < 0.2"', '"__import__(1)"'), "c.yaml:15:",
     "only abs(), min(), max()"),
    (BASE.replace("{run_dir}", "{rundir}"), "c.yaml:10:", "unknown substitution"),
    (BASE.replace("[os4]", "[os4, nosuch]"), "c.yaml:4:", "matrix.airframe.1:"),
    (BASE.replace("runner: sitl", "runner: gazebo"), "c.yaml:2:", "runner: must be one of"),
    (BASE.replace("name: t\n", ""), "c.yaml:1:", "missing key 'name'"),
    (BASE.replace("runner: sitl", "runner: offline"), "c.yaml:", "needs an `offline` section"),
])
def test_schema_errors_name_file_line_and_key(bad, where, what):
    msg = err(bad)
    assert msg.startswith(where) and what in msg, msg


def test_expansion_order_count_and_content_ids():
    c = parse_campaign(BASE, "c.yaml")
    s = c.scenarios()
    assert len(s) == 2 * 2 * 3
    assert [x["seed"] for x in s[:3]] == [0, 1, 2]               # last axis varies fastest
    assert s[0]["wind"] == [0.0, 0.0, 0.0] and s[6]["wind"] == [-3.0, 0.0, 0.0]
    assert len({x["run_id"] for x in s}) == len(s)
    # ids come from content: another seed list keeps the common runs' ids
    c2 = parse_campaign(BASE.replace("{range: [0, 3]}", "[2, 7]"), "c.yaml")
    ids2 = {(x["seed"], tuple(x["wind"]), tuple(x["fault"])): x["run_id"] for x in c2.scenarios()}
    for x in s:
        if x["seed"] == 2:
            assert ids2[(2, tuple(x["wind"]), tuple(x["fault"]))] == x["run_id"]


def test_exclude_and_seeded_sampling_are_reproducible():
    text = BASE + """\
exclude:
  - {wind: [-3, 0, 0], fault: ["gps.mode=lost@30"]}
sample:
  n: 2
  wind_e: {uniform: [-2, 2]}
  params.WPNAV_SPEED: {normal: [500, 20]}
"""
    a = parse_campaign(text, "c.yaml").scenarios()
    b = parse_campaign(text, "c.yaml").scenarios()
    assert len(a) == (4 - 1) * 3 * 2
    assert a == b
    assert all(-2 <= x["wind"][1] <= 2 and "WPNAV_SPEED" in x["params"] for x in a)
    assert len({x["wind"][1] for x in a}) == len(a)               # independent draws
    other = parse_campaign(text.replace("name: t", "name: t\nseed: 9"), "c.yaml").scenarios()
    assert [x["wind"][1] for x in other] != [x["wind"][1] for x in a]


def test_pass_condition_missing_figures_are_false():
    assert evaluate("landed and hover < 0.2", {"landed": True, "hover": 0.1})
    assert not evaluate("landed and hover < 0.2", {"landed": True, "hover": None})
    assert not evaluate("hover < 0.2 or abs(hover) > 5", {"hover": None})
    assert evaluate("max(a, b) <= 2", {"a": 1, "b": 2})


def test_store_ignores_a_truncated_last_line_and_exports_csv(tmp_path):
    st = Store(tmp_path)
    st.prepare("name: t\n", {})
    for i, status in enumerate(("ok", "fail")):
        st.append({"run_id": f"r{i}", "index": i, "status": status, "fault": [],
                   "figures": {"hover": 0.1 * (i + 1), "nan": float("nan")}})
    with open(st.results, "a") as f:
        f.write('{"run_id": "r2", "status": "o')              # the driver died mid-write
    assert set(st.latest()) == {"r0", "r1"}
    assert json.loads(st.results.read_text().splitlines()[0])["figures"]["nan"] is None
    text = st.export_csv().read_text().splitlines()
    assert text[0].startswith("run_id,index,") and "hover" in text[0]
    assert len(text) == 3 and ",0.2," in text[2]
