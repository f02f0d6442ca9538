# Simulation parameters applied in the physics process (simbridge) at run time, with ArduPilot
# SITL's names and units (libraries/SITL/SITL.cpp, SIM_GPS.cpp, AP_Compass_SITL.cpp). Every name here
# is forwarded to simbridge when it changes (and all of them when the physics link starts); the
# application is simbridge/sim_params.py, the user's view docs/sim_params.md. Noise parameters add
# to the airframe's own sensor model (in quadrature), so 0 leaves the airframe's sensors as they are.
SIM_WIND_SPD: {type: float, default: 0.0, min: 0.0, max: 100.0, unit: "m/s", description: "Simulated wind speed (adds to simbridge --wind)"}
SIM_WIND_DIR: {type: float, default: 180.0, min: 0.0, max: 360.0, unit: "deg", description: "Direction the simulated wind is coming from (true)"}
SIM_WIND_DIR_Z: {type: float, default: 0.0, min: -90.0, max: 90.0, unit: "deg", description: "Simulated wind vertical direction: 0 horizontal, 90 pure updraft"}
SIM_WIND_TURB: {type: float, default: 0.0, min: 0.0, max: 50.0, unit: "m/s", description: "Simulated wind variation: 1-sigma turbulence per axis (Gauss-Markov, with the correlation time of simbridge --turbulence, default 2 s)"}
SIM_WIND_TC: {type: float, default: 5.0, min: 0.1, max: 1000.0, unit: "s", description: "Wind variation time constant: the time over which wind changes take effect (first-order lag)"}
SIM_GPS1_ENABLE: {type: int8, default: 1, min: 0, max: 1, unit: "", description: "Simulated GPS enable: 0 = the GPS delivers no fix"}
SIM_GPS1_NUMSATS: {type: int8, default: 12, min: 0, max: 50, unit: "", description: "Satellites the simulated GPS reports (with a 3D fix)"}
SIM_GPS1_NOISE: {type: float, default: 0.0, min: 0.0, max: 1000.0, unit: "m", description: "Amplitude of the GPS altitude error (a slow sine, sin(0.5 t), as ArduPilot)"}
SIM_GPS1_ALT_OFS: {type: float, default: 0.0, min: -10000.0, max: 10000.0, unit: "m", description: "GPS altitude error (offset)"}
SIM_GPS1_GLTCH_X: {type: float, default: 0.0, min: -10.0, max: 10.0, unit: "deg", description: "GPS glitch: latitude offset"}
SIM_GPS1_GLTCH_Y: {type: float, default: 0.0, min: -10.0, max: 10.0, unit: "deg", description: "GPS glitch: longitude offset"}
SIM_GPS1_GLTCH_Z: {type: float, default: 0.0, min: -10000.0, max: 10000.0, unit: "m", description: "GPS glitch: altitude offset"}
SIM_BARO_RND: {type: float, default: 0.0, min: 0.0, max: 1000.0, unit: "m", description: "Barometer noise in height (1 sigma, added to the airframe's baro noise in quadrature)"}
SIM_BARO_DRIFT: {type: float, default: 0.0, min: -100.0, max: 100.0, unit: "m/s", description: "Barometer altitude drifts at this rate (from the moment it is set)"}
SIM_BARO_GLITCH: {type: float, default: 0.0, min: -10000.0, max: 10000.0, unit: "m", description: "Barometer glitch: altitude offset"}
SIM_BARO_DISABLE: {type: int8, default: 0, min: 0, max: 1, unit: "", description: "1: the barometer delivers no samples"}
SIM_MAG_RND: {type: float, default: 0.0, min: 0.0, max: 10000.0, unit: "mGauss", description: "Magnetometer noise (1 sigma per axis, added to the airframe's in quadrature)"}
SIM_MAG1_OFS_X: {type: float, default: 0.0, min: -10000.0, max: 10000.0, unit: "mGauss", description: "Magnetometer offset injected into the simulation (subtracted from the field, as ArduPilot), body X"}
SIM_MAG1_OFS_Y: {type: float, default: 0.0, min: -10000.0, max: 10000.0, unit: "mGauss", description: "Magnetometer offset injected into the simulation (subtracted from the field, as ArduPilot), body Y"}
SIM_MAG1_OFS_Z: {type: float, default: 0.0, min: -10000.0, max: 10000.0, unit: "mGauss", description: "Magnetometer offset injected into the simulation (subtracted from the field, as ArduPilot), body Z"}
SIM_MAG1_FAIL: {type: int8, default: 0, min: 0, max: 1, unit: "", description: "Simulated failure of MAG1: 1 = no samples"}
SIM_GYR1_RND: {type: float, default: 0.0, min: 0.0, max: 1000.0, unit: "deg/s", description: "Gyro noise (1 sigma per sample, added to the airframe's in quadrature)"}
SIM_ACC1_RND: {type: float, default: 0.0, min: 0.0, max: 1000.0, unit: "m/s/s", description: "Accelerometer noise (1 sigma per sample, added to the airframe's in quadrature)"}
SIM_GYR1_BIAS_X: {type: float, default: 0.0, min: -10.0, max: 10.0, unit: "rad/s", description: "Gyro bias, body X"}
SIM_GYR1_BIAS_Y: {type: float, default: 0.0, min: -10.0, max: 10.0, unit: "rad/s", description: "Gyro bias, body Y"}
SIM_GYR1_BIAS_Z: {type: float, default: 0.0, min: -10.0, max: 10.0, unit: "rad/s", description: "Gyro bias, body Z"}
SIM_ACC1_BIAS_X: {type: float, default: 0.0, min: -100.0, max: 100.0, unit: "m/s/s", description: "Accelerometer bias, body X"}
SIM_ACC1_BIAS_Y: {type: float, default: 0.0, min: -100.0, max: 100.0, unit: "m/s/s", description: "Accelerometer bias, body Y"}
SIM_ACC1_BIAS_Z: {type: float, default: 0.0, min: -100.0, max: 100.0, unit: "m/s/s", description: "Accelerometer bias, body Z"}
SIM_BATT_VOLTAGE: {type: float, default: 0.0, min: 0.0, max: 1000.0, unit: "V", description: "Simulated battery resting voltage: sets the state of charge (0 or above full: full)"}
SIM_BATT_CAP_AH: {type: float, default: 0.0, min: 0.0, max: 10000.0, unit: "Ah", description: "Simulated battery capacity (0: the airframe's); a change re-initialises the charge"}
