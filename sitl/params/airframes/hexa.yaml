# Hexrotor of seed 001 (Kobilarov: "Trajectory Control of a Class of Articulated Aerial Robots"),
# Sec. IV: "three pairs of propellers fixed onto three spokes at 120 degrees"; the 2-link arm
# "can extend forward between the two forward-facing spokes" (the arm itself is issue #10).
#
# Coaxial pairs (a Y6), not side by side. Why: (1) the author's own model of this vehicle,
# gcop's hexrotor drawing (jhu-asco/gcop lib/views/hrotorgeom3dview.cc; design/HEXARM_NOTES.md
# sec. 1.8), puts two rotor disks one above the other at each spoke end; (2) "a pair on a spoke"
# with the 0.099 m propellers on 0.171 m spokes leaves no room for two disks side by side at
# a spoke end without overlapping (they would need >= 0.2 m across); (3) it is a frame ArduCopter
# flies as is: FRAME_CLASS 5 (Y6), FRAME_TYPE 10 (Y6B), MAV_TYPE_HEXAROTOR. Spokes at 60, 180
# and 300 deg (the front, +x, open between the two forward spokes, for the arm).
#
# ArduCopter Y6B (AP_MotorsMatrix::setup_y6_matrix): motors 1/2 on the front-right spoke
# (roll factor -1, pitch +0.5), 3/4 on the rear spoke (pitch -1), 5/6 on the front-left spoke;
# odd motors on top spinning clockwise seen from above (spin -1), even motors below, CCW (+1).
# FRD positions: spoke angle psi (from +x toward +y = right), x = l cos psi, y = l sin psi; top
# rotors 3 cm above the spoke plane (z = -0.03), bottom ones 3 cm below (z = +0.03).
#
# Numbers (the seed prints none; HEXARM_NOTES sec. 1.9):
#   - l = 0.171 m, propeller radius 0.099 m (gcop Hrotor);
#   - mass 1.2 kg: hover thrust m g = 11.77 N, inside Fig. 3's 11-13 N "u" axis. Issue #10
#     splits it into a 0.8 kg base and the 0.4 kg arm (the notes' recommended set), keeping the
#     total and so the hover thrust;
#   - inertia: gcop's per-kg base inertia (4.32e-3, 4.32e-3, 8.41e-3) x 1.2 kg; check: six ~60 g
#     motor groups at 0.171 m give Izz = 6 * 0.06 * 0.171^2 = 0.0105 (+ hub), consistent;
#   - rotors: 8-inch propellers, b = 4.0e-6 N s^2 (hover 700 rad/s, thrust-to-weight 2.5 at the
#     1100 rad/s limit), d/b = 0.016 m, J_r = 2.5e-5 kg m^2, 35 ms motor lag. One rotor model for
#     all six: the lower rotors' loss in the upper rotors' wake (~20 % on a real Y6) is not
#     modelled (b is an average figure).
name: hexa
description: Y6 hexrotor of seed 001 Sec. IV (three coaxial pairs on three spokes at 120 deg)
vehicle: copter                 # mode table: ArduCopter
mav_type: HEXAROTOR
frame_class: y6                 # ArduPilot FRAME_CLASS 5 (Y6), FRAME_TYPE 10 (Y6B)
controller: os4
allocator: fixed_rotor_mixer

mass_kg: 1.2
inertia_kg_m2: [5.184e-3, 5.184e-3, 1.0092e-2]

rotor_models:
  prop8:
    thrust_coeff_b: 4.0e-6
    drag_coeff_d: 6.4e-8
    rotor_inertia_kg_m2: 2.5e-5
    motor_time_constant_s: 0.035
    max_speed_rad_s: 1100.0
    min_speed_rad_s: 0.0
    idle_speed_rad_s: 100.0

rotors:                         # ArduCopter Y6B motor order, motor i on channel i-1
  - {name: m1, position_frd_m: [0.0855, 0.14809, -0.03], axis_frd: [0, 0, -1], spin: -1, channel: 0}   # front-right top, CW
  - {name: m2, position_frd_m: [0.0855, 0.14809, 0.03], axis_frd: [0, 0, -1], spin: 1, channel: 1}     # front-right bottom, CCW
  - {name: m3, position_frd_m: [-0.171, 0.0, -0.03], axis_frd: [0, 0, -1], spin: -1, channel: 2}       # rear top, CW
  - {name: m4, position_frd_m: [-0.171, 0.0, 0.03], axis_frd: [0, 0, -1], spin: 1, channel: 3}         # rear bottom, CCW
  - {name: m5, position_frd_m: [0.0855, -0.14809, -0.03], axis_frd: [0, 0, -1], spin: -1, channel: 4}  # front-left top, CW
  - {name: m6, position_frd_m: [0.0855, -0.14809, 0.03], axis_frd: [0, 0, -1], spin: 1, channel: 5}    # front-left bottom, CCW

body:
  drag_coeff_n_s2_m2: [0.02, 0.02, 0.04]
  gear_points_frd_m:            # four legs 0.12 m below the spoke plane
    - [0.10, 0.10, 0.12]
    - [0.10, -0.10, 0.12]
    - [-0.10, 0.10, 0.12]
    - [-0.10, -0.10, 0.12]
  gear_radius_m: 0.01

battery:                        # 4S 3300 mAh
  cells: 4
  capacity_mah: 3300
  cell_full_v: 4.2
  cell_empty_v: 3.3
  internal_resistance_ohm: 0.03
  avionics_current_a: 0.4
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
# here (with the defaults' k1 the damping ratio would be 0.54).
parameters:
  OS4_ATT_K1: 0.698
  OS4_ATT_K2: 0.698
  OS4_ATT_K3: 0.081
