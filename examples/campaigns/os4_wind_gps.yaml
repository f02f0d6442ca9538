# OS4 in three winds, with and without a 10 s GPS outage (end of the hover and the flight north), over 2 seeds (12 runs),
# each flying gcs_scripts/takeoff_land.py (5 m take-off, 10 s hover, 20 m north, land).
#   sitl-campaign run examples/campaigns/os4_wind_gps.yaml             # local Ray, all cores
#   sitl-campaign run examples/campaigns/os4_wind_gps.yaml --backend inline   # no Ray
#   sitl-campaign status campaigns/os4-wind-gps
#   sitl-campaign plot campaigns/os4-wind-gps --y hover_err_m --x wind_n --by fault
# Results and plot: docs/campaigns.md.
name: os4-wind-gps
runner: sitl
speedup: 0
timeout_s: 300
retries: 2
keep_logs: failed
matrix:
  airframe: [os4]
  wind: [[0, 0, 0], [-3, 0, 0], [5, 2, 0]]          # N, E, D m/s
  fault:
    - []
    - ["gps.mode=lost@15", "gps.clear@25"]          # sim time: hover ~8..18 s, then 20 m north
  seed: [0, 1]
script:
  module: gcs_scripts.takeoff_land
  args: ["--alt", "5", "--hold", "10", "--distance", "20", "--tolerance", "0.5"]
figures:
  hover_err_m:   {from: script, key: hover_max_error_m}
  arrival_err_m: {from: script, key: arrival_error_m}
  landed:        {from: script, key: landed}
  max_track_m:   {from: flight, fn: max_norm, a: sp_pos, b: true_pos, when: {sp_kind: 3, armed: true}}
  rms_est_pos_m: {from: flight, fn: rms_norm, a: est_pos, b: true_pos, when: {armed: true}}
  saturated:     {from: flight, fn: mean, field: saturated, when: {armed: true}}
  flight_s:      {from: flight, fn: duration, when: {armed: true}}
pass_if: "landed and hover_err_m < 0.5"
