"""Flight modes, one class per mode (ArduCopter's mode.h); tables: commander/vehicles/."""
