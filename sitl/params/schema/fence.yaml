# Geofence, ArduCopter names and meanings; the polygon/circle items come from the fence plan
# (MISSION_TYPE_FENCE). autopilot/commander/geofence.py checks, failsafe.py acts.
FENCE_ENABLE: {type: int8, default: 0, min: 0, max: 1, unit: "", description: "Geofence: 0 disabled, 1 enabled"}
FENCE_TYPE: {type: int8, default: 7, min: 0, max: 15, unit: "", description: "Fence kinds, bitmask: 1 max altitude, 2 circle around home, 4 polygon (fence plan), 8 min altitude"}
FENCE_ACTION: {type: int8, default: 1, min: 0, max: 5, unit: "", description: "Breach action: 0 report only, 1 RTL or Land, 2 Land, 3 SmartRTL->RTL (RTL), 4 Brake->Land, 5 SmartRTL->Land (RTL)"}
FENCE_ALT_MAX: {type: float, default: 100.0, min: 10.0, max: 1000.0, unit: "m", description: "Maximum altitude above home"}
FENCE_ALT_MIN: {type: float, default: -10.0, min: -100.0, max: 100.0, unit: "m", description: "Minimum altitude above home (FENCE_TYPE bit 8)"}
FENCE_RADIUS: {type: float, default: 300.0, min: 30.0, max: 10000.0, unit: "m", description: "Circular fence radius around home"}
FENCE_MARGIN: {type: float, default: 2.0, min: 1.0, max: 10.0, unit: "m", description: "Distance inside the fence at which the breach action starts"}
