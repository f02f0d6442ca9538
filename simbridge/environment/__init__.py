"""The world around the vehicle: wind, standard atmosphere, magnetic field."""
