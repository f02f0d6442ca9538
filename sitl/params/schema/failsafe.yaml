# Failsafes, ArduCopter names and value meanings (QGroundControl's Safety page, users' habits).
# Actions this vehicle lacks map to the nearest it has (no SmartRTL, no brake mode):
# autopilot/commander/failsafe.py carries them out.
FS_GCS_ENABLE: {type: int8, default: 0, min: 0, max: 6, unit: "", description: "GCS heartbeat-loss failsafe when flying: 0 off, 1 RTL, 2 RTL (ArduPilot's continue-in-auto is gone), 3 SmartRTL->RTL (RTL), 4 SmartRTL->Land (Land), 5 Land, 6 DO_LAND_START->RTL (RTL)"}
FS_GCS_TIMEOUT: {type: float, default: 5.0, min: 2.0, max: 120.0, unit: "s", description: "Wall-clock silence of a once-heard ground station that triggers FS_GCS_ENABLE"}
FS_THR_ENABLE: {type: int8, default: 0, min: 0, max: 7, unit: "", description: "RC throttle failsafe (ArduPilot meaning); informational, not used: this vehicle has no RC receiver"}
FS_THR_VALUE: {type: int16, default: 975, min: 910, max: 1100, unit: "PWM", description: "RC throttle failsafe PWM; informational, not used: this vehicle has no RC receiver"}
BATT_FS_LOW_ACT: {type: int8, default: 0, min: 0, max: 7, unit: "", description: "Low-battery action: 0 warn only, 1 Land, 2 RTL, 3 SmartRTL->RTL (RTL), 4 SmartRTL->Land (Land), 5 terminate, 6 DO_LAND_START->RTL (RTL), 7 Brake->Land (Land)"}
BATT_FS_CRT_ACT: {type: int8, default: 0, min: 0, max: 7, unit: "", description: "Critical-battery action, values as BATT_FS_LOW_ACT"}
BATT_LOW_MAH: {type: float, default: 0.0, min: 0.0, max: 1000000.0, unit: "mAh", description: "Remaining capacity below which the low-battery action runs (0 disables)"}
BATT_CRT_MAH: {type: float, default: 0.0, min: 0.0, max: 1000000.0, unit: "mAh", description: "Remaining capacity below which the critical-battery action runs (0 disables)"}
FS_EKF_ACTION: {type: int8, default: 1, min: 0, max: 3, unit: "", description: "Position-estimate loss (1 s) while flying a position mode: 0 report only, 1 Land, 2 AltHold, 3 Land even in STABILIZE"}
