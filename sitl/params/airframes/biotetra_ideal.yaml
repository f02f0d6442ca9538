# BioTetra with ideal actuators: the servos reach their commanded angle and the motors their
# commanded speed within the physics substep (no slew, no lag, no moving servo masses), which is
# the model of the seed's eq. 12-13 and its "8" experiment (Sec. V-B). Everything else is
# biotetra.yaml.
inherit: biotetra
name: biotetra_ideal
description: BioTetra (seed 000) with ideal servos and motors, for reproducing the seed's figures
hinges:
  m1: {ideal: true}
  m2: {ideal: true}
  m3: {ideal: true}
  m4: {ideal: true}
rotor_models:
  prop9: {motor_time_constant_s: 1.0e-4}
