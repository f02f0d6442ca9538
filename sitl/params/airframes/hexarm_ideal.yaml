# hexarm.yaml in the paper's setting (seed 001 Sec. IV's simulation; the prototype of
# design/HEXARM_NOTES.md 1.11): truth state (AHRS_EKF_TYPE 10), ideal motors (0.1 ms lag, no
# rotor inertia: the seed's model has no rotor gyroscopics), no body drag (none in the seed's
# model), noiseless encoders and an unsaturated arm (50 N m stall torque, far above the
# manoeuvre's ~1 N m, no back-EMF speed limit; torque = (pwm - 1500) / 10 us/N m so the
# 1000..2000 us span is +-50 N m; the float servo packet keeps ~1e-5 N m resolution).
# Everything else is hexarm.yaml.
inherit: hexarm
name: hexarm_ideal
description: hexarm with truth state, ideal motors and an unsaturated arm (seed 001's simulation)
rotor_models:
  prop8: {motor_time_constant_s: 1.0e-4, rotor_inertia_kg_m2: 0.0}
body:
  drag_coeff_n_s2_m2: [0.0, 0.0, 0.0]
arm:
  links:
    - name: upper
      mass_kg: 0.2
      length_m: 0.3
      box_m: [0.05, 0.05]
      joint:
        range_deg: [-171.887, 171.887]
        torque_limit_nm: 50.0
        damping_nm_s_rad: 0.01
        channel: 6
        pwm: {center_us: 1500, us_per_nm: 10}
    - name: fore
      mass_kg: 0.2
      length_m: 0.3
      box_m: [0.05, 0.05]
      joint:
        range_deg: [-171.887, 171.887]
        torque_limit_nm: 50.0
        damping_nm_s_rad: 0.01
        channel: 7
        pwm: {center_us: 1500, us_per_nm: 10}
parameters:
  AHRS_EKF_TYPE: 10
  HXA_KW: 1.2                   # the notes' k_omega (ideal motors) on all three axes,
  HXA_KW_YAW: -1.0              # not hexarm's lag-tuned yaw 0.3
  LAND_SPEED: 50                # ArduPilot's default (hexarm's 30 is for its rotor lag)
