# Simulation-only switches (the physics process, simbridge). See docs/faults.md.
SIM_FAULT_ENABLE: {type: int8, default: 0, min: 0, max: 1, unit: "", description: "Accept MAV_CMD_INJECT_FAILURE (sensor faults in the simulated physics): 0 = DENIED, 1 = enabled"}
