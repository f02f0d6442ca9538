# Octocopter in X layout, ArduCopter's motor order and spin directions
# (AP_MotorsMatrix::setup_octa_matrix, MOTOR_FRAME_TYPE_X; FRAME_CLASS 3, FRAME_TYPE 1):
#   motor: 1      2       3      4      5      6       7      8
#   angle: 22.5  -157.5   67.5  157.5  -22.5  -112.5  -67.5  112.5   deg (from +x toward +y = right)
#   spin:  CW     CW      CCW    CCW    CCW    CCW     CW     CW     (seen from above)
# FRD: x = l cos(angle), y = l sin(angle), z = 0; CW seen from above is spin -1 (the rotor's
# angular velocity points down, against the thrust axis), CCW +1. Motor i on channel i-1.
#
# Numbers (a generic 650-class octocopter, chosen and explained):
#   - arm l = 0.30 m: neighbouring motors 2 l sin(22.5 deg) = 0.23 m apart, clear of two 8-inch
#     (0.20 m) propellers;
#   - mass 1.8 kg (frame 0.5, eight 70 g motor + ESC + propeller groups, 4S 5000 mAh battery
#     0.5, avionics 0.24): hover 17.7 N, 2.2 N per rotor;
#   - inertia: eight 70 g groups at 0.30 m give Izz = 8 m l^2 = 0.0504, Ixx = Iyy = 0.0252; the hub
#     (1.24 kg, 0.15 m box) and the arms (8 x 20 g rods) add ~0.005 / ~0.010:
#     J = (0.030, 0.030, 0.060) kg m^2;
#   - rotors: b = 4.0e-6 N s^2 (hover 743 rad/s, thrust-to-weight 2.2 at the 1100 rad/s limit; with
#     one motor out the seven others still give 1.9), d/b = 0.016 m, J_r = 2.5e-5 kg m^2, 35 ms lag.
name: octox
description: Octocopter X (ArduCopter octa-X motor order and spins)
vehicle: copter                 # mode table: ArduCopter
mav_type: OCTOROTOR
frame_class: octa               # ArduPilot FRAME_CLASS 3, FRAME_TYPE 1 (X)
controller: os4
allocator: fixed_rotor_mixer

mass_kg: 1.8
inertia_kg_m2: [0.030, 0.030, 0.060]

rotor_models:
  prop8:
    thrust_coeff_b: 4.0e-6
    drag_coeff_d: 6.4e-8
    rotor_inertia_kg_m2: 2.5e-5
    motor_time_constant_s: 0.035
    max_speed_rad_s: 1100.0
    min_speed_rad_s: 0.0
    idle_speed_rad_s: 100.0

rotors:
  - {name: m1, position_frd_m: [0.277164, 0.114805, 0.0], axis_frd: [0, 0, -1], spin: -1, channel: 0}   # +22.5 deg CW
  - {name: m2, position_frd_m: [-0.277164, -0.114805, 0.0], axis_frd: [0, 0, -1], spin: -1, channel: 1} # -157.5 deg CW
  - {name: m3, position_frd_m: [0.114805, 0.277164, 0.0], axis_frd: [0, 0, -1], spin: 1, channel: 2}    # +67.5 deg CCW
  - {name: m4, position_frd_m: [-0.277164, 0.114805, 0.0], axis_frd: [0, 0, -1], spin: 1, channel: 3}   # +157.5 deg CCW
  - {name: m5, position_frd_m: [0.277164, -0.114805, 0.0], axis_frd: [0, 0, -1], spin: 1, channel: 4}   # -22.5 deg CCW
  - {name: m6, position_frd_m: [-0.114805, -0.277164, 0.0], axis_frd: [0, 0, -1], spin: 1, channel: 5}  # -112.5 deg CCW
  - {name: m7, position_frd_m: [0.114805, -0.277164, 0.0], axis_frd: [0, 0, -1], spin: -1, channel: 6}  # -67.5 deg CW
  - {name: m8, position_frd_m: [-0.114805, 0.277164, 0.0], axis_frd: [0, 0, -1], spin: -1, channel: 7}  # +112.5 deg CW

body:
  drag_coeff_n_s2_m2: [0.03, 0.03, 0.06]
  gear_points_frd_m:
    - [0.12, 0.12, 0.15]
    - [0.12, -0.12, 0.15]
    - [-0.12, 0.12, 0.15]
    - [-0.12, -0.12, 0.15]
  gear_radius_m: 0.01

battery:                        # 4S 5000 mAh
  cells: 4
  capacity_mah: 5000
  cell_full_v: 4.2
  cell_empty_v: 3.3
  internal_resistance_ohm: 0.02
  avionics_current_a: 0.5
  motor_efficiency: 0.6

sensors:
  imu_rate_hz: 1000              # noise density applied per sample at the frame rate
  gyro_noise_rad_s: 0.003
  gyro_bias_rad_s: 0.002         # initial bias magnitude scale (seeded)
  accel_noise_m_s2: 0.03
  accel_bias_m_s2: 0.02
  baro_rate_hz: 50
  baro_noise_m: 0.05
  mag_rate_hz: 100
  mag_noise_gauss: 0.003
  gps_rate_hz: 5
  gps_latency_s: 0.1
  gps_noise_h_m: 0.3
  gps_noise_v_m: 0.5
  gps_vel_noise_m_s: 0.05

# Attitude damping for this vehicle's inertia and lever (params/schema/os4_control.yaml): the
# OS4 law's damping terms are l k1 rate (roll/pitch) and k3 rate (yaw) while the stiffness is
# I kp; the schema defaults give os4 a damping ratio of ~0.96 (roll/pitch) and ~1 (yaw), so
# k1 = 0.96 * 2 sqrt(OS4_ATT_KP_RP) Ixx / l and k3 = 2 sqrt(OS4_ATT_KP_Y) Izz keep those ratios
# here (with the defaults' k1 the damping ratio would be 0.16).
parameters:
  OS4_ATT_K1: 2.304
  OS4_ATT_K2: 2.304
  OS4_ATT_K3: 0.48
