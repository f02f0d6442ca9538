# Full-pose control of omnidirectional airframes (BioTetra, seed 000): PD position law with
# feed-forward (eq. 26), quaternion attitude error law (eq. 27-28), tilt-module allocation
# (eq. 16-24). Used when the airframe's controller is `full_pose`.
# Defaults: position Kp = 12, Kd = 6, Ki = 8: closed-loop poles at -2, -2, -2 (a triple pole;
# Ki = 0 leaves the PD of eq. 26 with poles -3 +- 1.7i), attitude
# 8 rad/s (delta-eta = sin(angle/2) ~ angle/2, so K1 = 2 * 8^2 = 128, K2 = 2 * 8 = 16).
OMNI_POS_KP: {type: float, default: 12.0, min: 0.0, max: 400.0, unit: "1/s^2", description: "Position stiffness Kp of eq. 26 (all three axes)"}
OMNI_POS_KD: {type: float, default: 6.0, min: 0.0, max: 100.0, unit: "1/s", description: "Velocity damping Kd of eq. 26"}
OMNI_POS_KI: {type: float, default: 8.0, min: 0.0, max: 100.0, unit: "1/s^3", description: "Position integral gain, active within 1 m of the target (not in eq. 26; 0 = the seed)"}
OMNI_POS_IMAX: {type: float, default: 2.0, min: 0.0, max: 20.0, unit: "m/s/s", description: "Limit of the position integrator's acceleration"}
OMNI_ACC_MAX: {type: float, default: 8.0, min: 0.5, max: 50.0, unit: "m/s/s", description: "Limit of the commanded acceleration y_p (eq. 26) before feed-forward"}
OMNI_ATT_K1: {type: float, default: 128.0, min: 0.0, max: 5000.0, unit: "1/s^2", description: "Quaternion error gain K1 of eq. 28 (per unit of delta-eta)"}
OMNI_ATT_K2: {type: float, default: 16.0, min: 0.0, max: 200.0, unit: "1/s", description: "Body-rate damping K2 of eq. 28"}
TILT_ALLOC_DRAG: {type: int8, default: 1, min: 0, max: 1, unit: "", description: "1: rotor drag torque (eq. 6 second term) in the allocation matrix; 0: dropped as in the seed"}
TILT_ALLOC_PROJ: {type: int8, default: 1, min: 0, max: 1, unit: "", description: "1: thrust = force projected on the measured (lagging) tilt axis; 0: |u| as eq. 16"}
TILT_LOCK_DEG: {type: float, default: 3.0, min: 0.0, max: 30.0, unit: "deg", description: "Near alpha = +-90 deg (gimbal lock) by less than this, beta is held"}
TILT_FAIL_DETECT: {type: int8, default: 1, min: 0, max: 1, unit: "", description: "1: a motor whose measured speed stays far below its command is taken as failed"}
TILT_FAIL_TIME: {type: float, default: 0.1, min: 0.02, max: 2.0, unit: "s", description: "How long a motor must under-perform before it is taken as failed"}
TILT_SERVO_LEAD: {type: int8, default: 1, min: 0, max: 1, unit: "", description: "1: servos are sent target + time constant x target rate (removes the ramp lag)"}
