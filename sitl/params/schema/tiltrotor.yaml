# Tilt-rotor convertible (seed 002 §4.3; controller and allocator `tiltrotor`). ArduPlane's names
# and units where the meaning matches (AIRSPEED_*, Q_TILT_*, Q_ANGLE_MAX, Q_TRANSITION_MS); the
# law's own gains carry the TR_ prefix (SI, no ArduPilot equivalent).
AIRSPEED_MIN: {type: float, default: 10.0, min: 5.0, max: 100.0, unit: "m/s", description: "Minimum airspeed of fixed-wing flight: the forward transition completes above it; the tilt-rotor law counts on the wing from here"}
AIRSPEED_CRUISE: {type: float, default: 14.0, min: 5.0, max: 100.0, unit: "m/s", description: "Target airspeed of fixed-wing cruise"}
AIRSPEED_MAX: {type: float, default: 22.0, min: 5.0, max: 100.0, unit: "m/s", description: "Maximum airspeed commanded in fixed-wing flight"}
Q_TILT_RATE_UP: {type: float, default: 40.0, min: 10.0, max: 300.0, unit: "deg/s", description: "Tilt slew rate toward hover (vertical)"}
Q_TILT_RATE_DN: {type: float, default: 0.0, min: 0.0, max: 300.0, unit: "deg/s", description: "Tilt slew rate toward forward flight; 0: Q_TILT_RATE_UP"}
Q_ANGLE_MAX: {type: int16, default: 3000, min: 1000, max: 8000, unit: "cdeg", description: "Largest roll (and braking pitch) the tilt-rotor law commands"}
TR_POS_KP: {type: float, default: 1.0, min: 0.0, max: 20.0, unit: "1/s^2", description: "Horizontal position gain of the tilt-rotor law's acceleration demand"}
TR_POS_KD: {type: float, default: 1.8, min: 0.0, max: 20.0, unit: "1/s", description: "Horizontal velocity gain"}
TR_ALT_KP: {type: float, default: 1.5, min: 0.0, max: 20.0, unit: "1/s^2", description: "Vertical position gain"}
TR_ALT_KD: {type: float, default: 2.5, min: 0.0, max: 20.0, unit: "1/s", description: "Vertical velocity gain"}
TR_ALT_KI: {type: float, default: 0.3, min: 0.0, max: 5.0, unit: "1/s^3", description: "Vertical integral gain (model error of F_0 and of the thrust)"}
TR_ACC_MAX: {type: float, default: 3.0, min: 0.5, max: 10.0, unit: "m/s^2", description: "Largest horizontal acceleration demand"}
TR_ATT_W: {type: float, default: 6.0, min: 0.5, max: 30.0, unit: "rad/s", description: "Roll/pitch attitude loop natural frequency (K_R = w^2, K_w = 2 zeta w, times the inertia)"}
TR_YAW_W: {type: float, default: 3.0, min: 0.5, max: 30.0, unit: "rad/s", description: "Yaw attitude loop natural frequency"}
TR_ATT_ZETA: {type: float, default: 0.8, min: 0.2, max: 3.0, unit: "", description: "Attitude loop damping ratio"}
TR_ATT_KI: {type: float, default: 1.0, min: 0.0, max: 10.0, unit: "1/s", description: "Attitude integral gain (fraction of K_R per second): trims the aerodynamic moments the model misses"}
TR_AOA_MAX: {type: float, default: 8.0, min: 0.0, max: 20.0, unit: "deg", description: "Largest wing angle of attack the pitch law aims at (below the stall; the rotors carry the rest)"}
TR_AOA_MIN: {type: float, default: -3.0, min: -10.0, max: 0.0, unit: "deg", description: "Smallest wing angle of attack the pitch law aims at"}
TR_AERO_FF: {type: int8, default: 1, min: 0, max: 1, unit: "", description: "1: compensate F_0 and Gamma_0 from the controller's aerodynamic model; 0: feedback only"}
