# The arm's joints as ground stations address them (issue #10; docs/mavlink.md "Arm"), read by
# autopilot/commander/arm.py. Joint 1 is output channel 9, joint 2 channel 10 (1-based, ArduPilot's
# first AUX outputs): MAV_CMD_DO_SET_SERVO, mission "Set servo" items and the SERVO_OUTPUT_RAW view.
# PWM map as ArduPilot's SERVOn_*: MIN <-> the joint range's lower end, TRIM <-> its middle, MAX <->
# its upper end (piecewise linear); REVERSED swaps the ends. MAV_CMD_DO_SET_ACTUATOR: -1..1 over the
# same range. Only airframes with an arm use these.
ARM_J1_MIN: {type: float, default: -3.0, min: -3.14159, max: 3.14159, unit: "rad", description: "Arm joint 1 (shoulder) lowest commandable angle (0 = hanging down, positive swings aft)"}
ARM_J1_MAX: {type: float, default: 3.0, min: -3.14159, max: 3.14159, unit: "rad", description: "Arm joint 1 (shoulder) highest commandable angle"}
ARM_J2_MIN: {type: float, default: -3.0, min: -3.14159, max: 3.14159, unit: "rad", description: "Arm joint 2 (elbow) lowest commandable angle (relative to link 1)"}
ARM_J2_MAX: {type: float, default: 3.0, min: -3.14159, max: 3.14159, unit: "rad", description: "Arm joint 2 (elbow) highest commandable angle"}
SERVO9_MIN: {type: int16, default: 1000, min: 500, max: 2200, unit: "PWM", description: "Output 9 (arm joint 1) PWM at the joint's lowest angle ARM_J1_MIN"}
SERVO9_MAX: {type: int16, default: 2000, min: 800, max: 2500, unit: "PWM", description: "Output 9 (arm joint 1) PWM at the joint's highest angle ARM_J1_MAX"}
SERVO9_TRIM: {type: int16, default: 1500, min: 800, max: 2200, unit: "PWM", description: "Output 9 (arm joint 1) PWM at the middle of the joint range"}
SERVO9_REVERSED: {type: int8, default: 0, min: 0, max: 1, unit: "", description: "Output 9 (arm joint 1): 1 = MIN maps to the highest angle"}
SERVO10_MIN: {type: int16, default: 1000, min: 500, max: 2200, unit: "PWM", description: "Output 10 (arm joint 2) PWM at the joint's lowest angle ARM_J2_MIN"}
SERVO10_MAX: {type: int16, default: 2000, min: 800, max: 2500, unit: "PWM", description: "Output 10 (arm joint 2) PWM at the joint's highest angle ARM_J2_MAX"}
SERVO10_TRIM: {type: int16, default: 1500, min: 800, max: 2200, unit: "PWM", description: "Output 10 (arm joint 2) PWM at the middle of the joint range"}
SERVO10_REVERSED: {type: int8, default: 0, min: 0, max: 1, unit: "", description: "Output 10 (arm joint 2): 1 = MIN maps to the highest angle"}
ARM_STEP_MAX: {type: float, default: 3.0, min: 0.0, max: 20.0, unit: "m", description: "Arm airframes, GUIDED: a position target within this distance of the current one reaches the controller as a step (its ARM_MOVE_T reference shapes the move); farther ones go through WPNAV shaping"}
