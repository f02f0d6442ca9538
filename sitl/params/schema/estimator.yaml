# Complementary estimator (AHRS_EKF_TYPE 0): Mahony attitude filter + GPS/baro blending.
EST_ATT_KP: {type: float, default: 0.5, min: 0.0, max: 5.0, unit: "1/s", description: "Accelerometer (gravity, GPS-aided) roll/pitch correction gain"}
EST_MAG_KP: {type: float, default: 0.3, min: 0.0, max: 5.0, unit: "1/s", description: "Magnetometer heading correction gain (horizontal field only)"}
EST_GYRO_KI: {type: float, default: 0.05, min: 0.0, max: 1.0, unit: "1/s/s", description: "Gyro bias learning gain"}
EST_ACC_GATE: {type: float, default: 0.3, min: 0.01, max: 2.0, unit: "g", description: "Specific-force mismatch at which the accel correction fades to zero"}
EST_POS_TC: {type: float, default: 1.0, min: 0.05, max: 20.0, unit: "s", description: "GPS horizontal position blending time constant"}
EST_VEL_TC: {type: float, default: 0.5, min: 0.02, max: 20.0, unit: "s", description: "GPS velocity blending time constant"}
EST_BARO_TC: {type: float, default: 2.0, min: 0.05, max: 20.0, unit: "s", description: "Barometer altitude blending time constant"}
EST_MAG_DEC: {type: float, default: 11.94, min: -180.0, max: 180.0, unit: "deg", description: "Magnetic declination, east positive (simbridge's default field: Canberra)"}
