SYSID_THISMAV: {type: int16, default: 1, min: 1, max: 255, unit: "", description: "MAVLink system id of this vehicle (the launcher sets 1+instance)"}
SYSID_MYGCS: {type: int16, default: 255, min: 1, max: 255, unit: "", description: "System id of the ground station whose heartbeat counts for failsafes"}
FRAME_CLASS: {type: int8, default: 1, min: 0, max: 15, unit: "", description: "Frame class (ArduPilot meaning: 1 quad); informational, the airframe file decides"}
FRAME_TYPE: {type: int8, default: 0, min: 0, max: 1, unit: "", description: "Frame layout: 0 plus, 1 X (informational, the airframe file decides)"}
SCHED_LOOP_RATE: {type: int16, default: 250, min: 50, max: 1000, unit: "Hz", description: "Main loop and lockstep frame rate (one actuator frame per loop)"}
AHRS_EKF_TYPE: {type: int8, default: 3, min: 0, max: 10, unit: "", description: "Estimator: 3 EKF on sensors (default), 10 simulator truth (paper reproduction), 0 complementary filter on sensors; changes apply while disarmed"}
ARMING_CHECK: {type: int32, default: 1, min: 0, max: 1048575, unit: "", description: "Pre-arm checks: 0 none, 1 all"}
DISARM_DELAY: {type: int8, default: 10, min: 0, max: 127, unit: "s", description: "Auto-disarm after this long landed and idle (0 disables)"}
LOG_DISARMED: {type: int8, default: 0, min: 0, max: 1, unit: "", description: "Log while disarmed"}
