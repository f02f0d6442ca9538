# Airspeed estimate (autopilot/estimation/airspeed.py), airframes with wings or a pitot.
ARSPD_USE: {type: int8, default: 1, min: 0, max: 1, unit: "", description: "Use the airspeed sensor: 1 the pitot when healthy, 0 never (synthetic airspeed: ground velocity minus the wind estimate). ArduPilot's 2 (use at zero throttle) is not offered"}
ARSPD_WIND_TAU: {type: float, default: 5.0, min: 0.5, max: 120.0, unit: "s", description: "Time constant of the wind estimate's correction by the pitot (ours; the wind is held while the pitot is unused)"}
