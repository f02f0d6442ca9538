# Extended Kalman filter (AHRS_EKF_TYPE 3, the default): 18-state error-state EKF, see docs/ekf.md.
EKF_GATE: {type: float, default: 5.0, min: 1.0, max: 20.0, unit: "sigma", description: "EKF innovation gate (all sensors)"}
EKF_GYRO_NOISE: {type: float, default: 0.004, min: 0.0001, max: 1.0, unit: "rad/s", description: "EKF gyro noise per IMU sample"}
EKF_ACC_NOISE: {type: float, default: 0.05, min: 0.001, max: 10.0, unit: "m/s/s", description: "EKF accelerometer noise per IMU sample"}
EKF_GBIAS_NOISE: {type: float, default: 5e-05, min: 0.0, max: 0.1, unit: "rad/s/sqrt(s)", description: "EKF gyro bias random walk"}
EKF_ABIAS_NOISE: {type: float, default: 0.0005, min: 0.0, max: 1.0, unit: "m/s/s/sqrt(s)", description: "EKF accel bias random walk"}
EKF_GPS_P_NOISE: {type: float, default: 0.3, min: 0.01, max: 20.0, unit: "m", description: "EKF GPS horizontal position noise (floor of eph)"}
EKF_GPS_V_NOISE: {type: float, default: 0.07, min: 0.01, max: 5.0, unit: "m/s", description: "EKF GPS velocity noise"}
EKF_BARO_NOISE: {type: float, default: 0.1, min: 0.01, max: 10.0, unit: "m", description: "EKF barometer height noise"}
EKF_MAG_NOISE: {type: float, default: 0.005, min: 0.0001, max: 0.5, unit: "gauss", description: "EKF magnetometer noise per axis per sample"}
EKF_MAGE_NOISE: {type: float, default: 1e-05, min: 0.0, max: 0.01, unit: "gauss/sqrt(s)", description: "EKF earth magnetic field random walk"}
EKF_POS_SIG_MAX: {type: float, default: 5.0, min: 0.5, max: 100.0, unit: "m", description: "EKF horizontal position sigma limit for a valid position"}
EKF_DR_TIMEOUT: {type: float, default: 30.0, min: 0.0, max: 300.0, unit: "s", description: "EKF dead reckoning time limit without GPS"}
EKF_COV_HZ: {type: float, default: 50.0, min: 10.0, max: 1000.0, unit: "Hz", description: "EKF covariance prediction rate"}
