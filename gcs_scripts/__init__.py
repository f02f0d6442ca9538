"""Ground-station scripts over MAVLink only (pymavlink): the acceptance flight, missions,
parameters, the seed experiments, the flight-log plots, and the one client they share
(`gcs_scripts.client.Vehicle`). Each script is a module with `main(argv=None) -> int`, run as
`python -m gcs_scripts.NAME`, as its console entry point (`sitl-takeoff-land`, ...) or as
`python gcs_scripts/NAME.py`."""
