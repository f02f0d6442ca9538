BATT_MONITOR: {type: int8, default: 4, min: 0, max: 30, unit: "", description: "Battery monitor type (4: analog voltage and current)"}
BATT_CAPACITY: {type: int32, default: 1300, min: 0, max: 1000000, unit: "mAh", description: "Battery capacity"}
BATT_LOW_VOLT: {type: float, default: 10.5, min: 0.0, max: 100.0, unit: "V", description: "Low battery voltage (warning)"}
BATT_CRT_VOLT: {type: float, default: 10.0, min: 0.0, max: 100.0, unit: "V", description: "Critical battery voltage"}
BATT_ARM_VOLT: {type: float, default: 10.8, min: 0.0, max: 100.0, unit: "V", description: "Minimum voltage to arm"}
