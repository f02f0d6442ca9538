MOT_SPIN_ARM: {type: float, default: 0.10, min: 0.0, max: 0.3, unit: "", description: "Throttle (fraction of max rotor speed) when armed and idle"}
MOT_SPIN_MIN: {type: float, default: 0.15, min: 0.0, max: 0.3, unit: "", description: "Lowest throttle in flight (keeps attitude authority)"}
MOT_SPIN_MAX: {type: float, default: 1.0, min: 0.8, max: 1.0, unit: "", description: "Highest throttle the mixer commands"}
MOT_PWM_MIN: {type: int16, default: 1000, min: 0, max: 2000, unit: "PWM", description: "PWM for motor stopped"}
MOT_PWM_MAX: {type: int16, default: 2000, min: 0, max: 2200, unit: "PWM", description: "PWM for full throttle"}
SIM_PWM16: {type: int8, default: 0, min: 0, max: 1, unit: "", description: "1: send ArduPilot's 16-bit PWM servo packet instead of the float variant"}
