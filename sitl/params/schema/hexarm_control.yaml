# Hexarm control (seed 001, Kobilarov): Prop. 2 (eq. 15, 20-25) on the CoM coordinates of Prop. 1,
# or the decoupled baseline (geometric base control + joint PD with gravity compensation).
# Used when the airframe's controller is `hexarm`. Gains are the notes' (HEXARM_NOTES 1.9) choices:
# the paper prints none. SI units throughout (the law's own gains, no ArduPilot equivalent).
ARM_COUPLING: {type: int8, default: 1, min: 0, max: 1, unit: "", description: "1: seed 001 Prop. 2 (arm coupling modelled); 0: baseline ignoring the coupling"}
ARM_MASS_SCALE: {type: float, default: 1.0, min: 0.2, max: 5.0, unit: "", description: "Factor on the link masses and inertias in the controller's model (model-mismatch studies; the plant is unchanged)"}
ARM_IK_ELBOW: {type: int8, default: -1, min: -1, max: 1, unit: "", description: "Elbow branch the tip IK takes when a tip target starts from a straight elbow (|r2| < 0.05 rad, e.g. hanging): -1 r2 < 0 (seed 001 Fig. 3), 1 r2 > 0 (0 counts as 1); otherwise the branch the arm is on"}
ARM_MOVE_T: {type: float, default: 1.0, min: 0.0, max: 30.0, unit: "s", description: "Duration of the 7th-order reference for a new CoM, yaw, joint or tip target (0: raw steps)"}
HXA_KX: {type: float, default: 12.6, min: 0.0, max: 200.0, unit: "N/m", description: "Position stiffness k_x of alpha (eq. 15)"}
HXA_KV: {type: float, default: 8.4, min: 0.0, max: 100.0, unit: "N s/m", description: "Velocity damping k_v of alpha (eq. 15)"}
HXA_KR: {type: float, default: 9.0, min: 0.01, max: 200.0, unit: "N m", description: "Cayley attitude-error gain k_R (Prop. 2)"}
HXA_KW: {type: float, default: 1.2, min: 0.0, max: 50.0, unit: "N m s", description: "Angular damping k_omega on the modified error (eq. 24)"}
HXA_KW_YAW: {type: float, default: -1.0, min: -1.0, max: 50.0, unit: "N m s", description: "Angular damping about the body z axis (K_w = diag(HXA_KW, HXA_KW, HXA_KW_YAW)); -1: HXA_KW"}
HXA_KJ: {type: float, default: 2.0, min: 0.0, max: 100.0, unit: "N m/rad", description: "Joint stiffness k_r (Prop. 2; the baseline's joint PD)"}
HXA_KJD: {type: float, default: 0.3, min: 0.0, max: 20.0, unit: "N m s/rad", description: "Joint damping k_rdot (Prop. 2; the baseline's joint PD)"}
HXA_KU: {type: float, default: 400.0, min: 1.0, max: 10000.0, unit: "1/s^2", description: "Thrust-state gain k_u of the dynamic extension (eq. 23)"}
HXA_KUD: {type: float, default: 40.0, min: 0.0, max: 1000.0, unit: "1/s", description: "Thrust-rate gain k_udot of the dynamic extension"}
HXA_U_MIN: {type: float, default: 0.5, min: 0.0, max: 20.0, unit: "N", description: "Floor of the thrust state u (the law needs u > 0)"}
