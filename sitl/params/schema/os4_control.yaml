# OS4 Lyapunov attitude law (seed 003 eq. 13-16) and height control (eq. 17-18).
# eq. 13 weights the angle errors by 1; OS4_ATT_KP generalises it to V = 1/2 sum(kp e^2 + rate^2)
# (kp = 1 reproduces the seed exactly: closed loop phi'' = -kp (phi - phi_d) - (l k1 / Ix) phi').
OS4_ATT_KP_RP: {type: float, default: 144.0, min: 0.1, max: 1000.0, unit: "1/s^2", description: "Roll/pitch angle weight kp of the Lyapunov function (seed eq. 13 uses 1)"}
OS4_ATT_KP_Y: {type: float, default: 16.0, min: 0.1, max: 1000.0, unit: "1/s^2", description: "Yaw angle weight of the Lyapunov function (seed eq. 13 uses 1)"}
OS4_ATT_K1: {type: float, default: 0.39, min: 0.0, max: 10.0, unit: "kg m/s", description: "Roll damping k1 of eq. 15 (U2 = -Ix/l kp e - k1 rate)"}
OS4_ATT_K2: {type: float, default: 0.39, min: 0.0, max: 10.0, unit: "kg m/s", description: "Pitch damping k2 of eq. 15"}
OS4_ATT_K3: {type: float, default: 0.053, min: 0.0, max: 10.0, unit: "kg m^2/s", description: "Yaw damping k3 of eq. 15 (U4 = -Iz kp e - k3 rate)"}
OS4_ALT_K4: {type: float, default: 4.0, min: 0.0, max: 100.0, unit: "1/s^2", description: "Height stiffness k4 of eq. 18 (U1hat = -k4 e_z - k5 e_vz)"}
OS4_ALT_K5: {type: float, default: 4.0, min: 0.0, max: 100.0, unit: "1/s", description: "Height damping k5 of eq. 18"}
OS4_SEED_MODE: {type: int8, default: 0, min: 0, max: 1, unit: "", description: "1 reproduces the seed's 30 Hz loop with one-step feedback and actuator delays"}
OS4_SEED_HZ: {type: float, default: 30.0, min: 5.0, max: 500.0, unit: "Hz", description: "Control rate in seed mode (seed Sec. VI: 30 Hz)"}
