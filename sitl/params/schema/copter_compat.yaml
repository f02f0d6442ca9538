# ArduCopter parameters that QGroundControl's copter setup pages and MAVSDK/MAVProxy read, kept
# for compatibility. Each says what it does here; most are informational.
RTL_ALT_FINAL: {type: float, default: 0.0, min: 0.0, max: 1000.0, unit: "cm", description: "Altitude RTL ends at (0 lands); informational, not used: RTL always lands"}
ATC_RATE_Y_MAX: {type: float, default: 0.0, min: 0.0, max: 1080.0, unit: "deg/s", description: "Yaw rate limit (0 none); informational, not used: the OS4 law and PILOT_Y_RATE set yaw rates"}
GPS_TYPE: {type: int8, default: 1, min: 0, max: 30, unit: "", description: "GPS receiver type (1 auto); informational, not used: simbridge supplies the GPS"}
STAT_BOOTCNT: {type: int16, default: 0, min: 0, max: 32767, unit: "", description: "Boot counter; informational, not counted yet"}
STAT_FLTTIME: {type: int32, default: 0, min: 0, max: 2147483647, unit: "s", description: "Total flight time; informational, not counted yet"}
STAT_RUNTIME: {type: int32, default: 0, min: 0, max: 2147483647, unit: "s", description: "Total powered-on time; informational, not counted yet"}
# Calibration offsets: simulated sensors need none. Non-zero so QGroundControl's Sensors page and
# MAVSDK v2's ArduPilot fallback (INS_*OFFS_*, COMPASS_OFS_* != 0) report "calibrated".
INS_ACCOFFS_X: {type: float, default: 0.001, min: -3.5, max: 3.5, unit: "m/s/s", description: "Accelerometer X offset; informational, not used (simulated sensors need no calibration)"}
INS_ACCOFFS_Y: {type: float, default: 0.001, min: -3.5, max: 3.5, unit: "m/s/s", description: "Accelerometer Y offset; informational, not used (simulated sensors need no calibration)"}
INS_ACCOFFS_Z: {type: float, default: 0.001, min: -3.5, max: 3.5, unit: "m/s/s", description: "Accelerometer Z offset; informational, not used (simulated sensors need no calibration)"}
INS_GYROFFS_X: {type: float, default: 0.0001, min: -1.0, max: 1.0, unit: "rad/s", description: "Gyro X offset; informational, not used (simulated sensors need no calibration)"}
INS_GYROFFS_Y: {type: float, default: 0.0001, min: -1.0, max: 1.0, unit: "rad/s", description: "Gyro Y offset; informational, not used (simulated sensors need no calibration)"}
INS_GYROFFS_Z: {type: float, default: 0.0001, min: -1.0, max: 1.0, unit: "rad/s", description: "Gyro Z offset; informational, not used (simulated sensors need no calibration)"}
COMPASS_OFS_X: {type: float, default: 5.0, min: -400.0, max: 400.0, unit: "mGauss", description: "Compass X offset; informational, not used (simulated sensors need no calibration)"}
COMPASS_OFS_Y: {type: float, default: 5.0, min: -400.0, max: 400.0, unit: "mGauss", description: "Compass Y offset; informational, not used (simulated sensors need no calibration)"}
COMPASS_OFS_Z: {type: float, default: 5.0, min: -400.0, max: 400.0, unit: "mGauss", description: "Compass Z offset; informational, not used (simulated sensors need no calibration)"}
