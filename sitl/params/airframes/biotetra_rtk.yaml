# BioTetra (biotetra.yaml) with an RTK-class GNSS receiver: 1 cm horizontal, 2 cm vertical,
# 2 cm/s velocity 1-sigma (a u-blox F9P-class fixed RTK solution), 10 Hz. Precision flight of an
# omnidirectional research vehicle (seed 000's 0.25 mm "8") needs centimetre positioning; with
# the default 0.3 m GPS of biotetra.yaml the EKF's position error, not the controller, decides
# the tracking (docs/biotetra.md has both figures). The EKF is told the receiver's noise.
inherit: biotetra
name: biotetra_rtk
description: BioTetra (seed 000) with RTK-class GNSS (1 cm) for precision flight
sensors:
  gps_rate_hz: 10
  gps_noise_h_m: 0.01
  gps_noise_v_m: 0.02
  gps_vel_noise_m_s: 0.02
parameters:
  EKF_GPS_P_NOISE: 0.01
  EKF_GPS_V_NOISE: 0.02
