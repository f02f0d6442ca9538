# Position loop by thrust vectoring (seed 002 eq. 6-8): beta = m (kp e_p + kv e_v) as a
# cascade v_cmd = P_pos e_p (limited), a_cmd = P_vel (v_cmd - v) + I_vel int(...).
PSC_POSXY_P: {type: float, default: 1.0, min: 0.0, max: 10.0, unit: "1/s", description: "Horizontal position error to velocity gain"}
PSC_VELXY_P: {type: float, default: 3.0, min: 0.0, max: 20.0, unit: "1/s", description: "Horizontal velocity error to acceleration gain"}
PSC_VELXY_I: {type: float, default: 0.5, min: 0.0, max: 10.0, unit: "1/s^2", description: "Horizontal velocity error integrator gain"}
PSC_VELXY_IMAX: {type: float, default: 200.0, min: 0.0, max: 1000.0, unit: "cm/s/s", description: "Horizontal velocity integrator limit"}
PSC_POSZ_P: {type: float, default: 1.0, min: 0.0, max: 10.0, unit: "1/s", description: "Vertical position error to climb-rate gain"}
PSC_VELZ_I: {type: float, default: 0.5, min: 0.0, max: 10.0, unit: "1/s^2", description: "Vertical velocity integrator gain (trims hover-thrust model errors)"}
PSC_ACCZ_IMAX: {type: float, default: 300.0, min: 0.0, max: 1000.0, unit: "cm/s/s", description: "Vertical integrator limit"}
ANGLE_MAX: {type: int16, default: 3000, min: 1000, max: 8000, unit: "cdeg", description: "Maximum lean angle in all modes"}
WPNAV_SPEED: {type: float, default: 500.0, min: 20.0, max: 2000.0, unit: "cm/s", description: "Horizontal speed in GUIDED/AUTO/RTL"}
WPNAV_SPEED_UP: {type: float, default: 250.0, min: 10.0, max: 1000.0, unit: "cm/s", description: "Climb speed in GUIDED/AUTO/RTL"}
WPNAV_SPEED_DN: {type: float, default: 150.0, min: 10.0, max: 500.0, unit: "cm/s", description: "Descent speed in GUIDED/AUTO/RTL"}
WPNAV_ACCEL: {type: float, default: 250.0, min: 50.0, max: 500.0, unit: "cm/s/s", description: "Horizontal acceleration limit of the position loop"}
WPNAV_RADIUS: {type: float, default: 200.0, min: 5.0, max: 1000.0, unit: "cm", description: "Waypoint acceptance radius"}
LOIT_SPEED: {type: float, default: 1250.0, min: 20.0, max: 3500.0, unit: "cm/s", description: "Horizontal speed at full stick in LOITER"}
PILOT_SPEED_UP: {type: float, default: 250.0, min: 50.0, max: 500.0, unit: "cm/s", description: "Climb rate at full stick in ALT_HOLD/LOITER"}
PILOT_SPEED_DN: {type: float, default: 150.0, min: 50.0, max: 500.0, unit: "cm/s", description: "Descent rate at full stick in ALT_HOLD/LOITER"}
PILOT_TKOFF_ALT: {type: float, default: 100.0, min: 0.0, max: 1000.0, unit: "cm", description: "Take-off altitude when a take-off command gives none"}
PILOT_Y_RATE: {type: float, default: 202.5, min: 1.0, max: 500.0, unit: "deg/s", description: "Yaw rate at full stick"}
LAND_SPEED: {type: float, default: 50.0, min: 30.0, max: 200.0, unit: "cm/s", description: "Final descent rate in LAND/RTL"}
LAND_SPEED_HIGH: {type: float, default: 0.0, min: 0.0, max: 500.0, unit: "cm/s", description: "Descent rate above LAND_ALT_LOW (0: WPNAV_SPEED_DN)"}
LAND_ALT_LOW: {type: float, default: 1000.0, min: 100.0, max: 10000.0, unit: "cm", description: "Altitude below which LAND descends at LAND_SPEED"}
RTL_ALT: {type: float, default: 1500.0, min: 200.0, max: 300000.0, unit: "cm", description: "Altitude RTL climbs to before it returns"}
RTL_SPEED: {type: float, default: 0.0, min: 0.0, max: 2000.0, unit: "cm/s", description: "RTL return speed (0: WPNAV_SPEED)"}
RTL_LOIT_TIME: {type: int32, default: 5000, min: 0, max: 60000, unit: "ms", description: "Hover time above home before RTL descends"}
