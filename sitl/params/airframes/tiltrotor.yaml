# Quad tilt-rotor convertible, the FW-VTOL class of seed 002 (§2, Fig. 11; §4.3 "Tilt-rotors"):
# a wing, four rotors whose thrust axes tilt together by one angle s_0 from hover (vertical) to
# cruise (forward), and control surfaces for torque in wing-borne flight (ailerons, elevator,
# rudder). Seed §4.3: F = F_0(R, v^a) - T_c R Q(s_0) e_3 with Q(s_0^*) = I at hover.
#
# STATUS (issue #11, part 1): the physics side is in (wing and tails over +-180 deg, control
# surfaces, slipstream, wind, gusts, pitot, thrust and torque falling with the advance ratio,
# power from the torque); the autopilot flies it with the tilt-rotor law of §4.3 (controller and
# allocator `tiltrotor`: body pitch held for best lift, s_0 and T_c giving the force, surfaces
# allocated with the dynamic pressure), still under the copter mode table. In-process
# (tests/unit/test_tiltrotor_control.py) it hovers, steps 2 m, and goes from hover to 14 m/s
# wing-borne cruise at constant altitude; braking from 14 m/s at 2 m/s^2 ends in hover but the
# wing balloons ~5.6 m meanwhile (the issue's back transition within 3 m is not met yet), and
# ArduPlane's QuadPlane modes and transitions come next. The
# quadrotor flight of before: `controller: os4`, `allocator: effectiveness` (tilt held at 0).
#
# Q(s_0), the tilt. Each rotor sits on a 1-DOF hinge about -y (FRD): Rot(-e_y, s_0) turns the
# thrust axis -e_3 (up) into (sin s_0, 0, -cos s_0): forward as s_0 goes 0 -> 90 deg, i.e.
# Q(s_0) = R_y(-s_0) and -T Q(s_0) e_3 = T (sin s_0, 0, -cos s_0) (seed eq. 3's Q e_3 in FRD).
# Four hinges on four outputs (SERVO9..12), all sent the same s_0: ArduPilot drives every tilt
# servo from one output function (41, motor tilt) the same way, and the loader/link contract is
# one servo per output channel; four physical servos also keep each one's own lag (and a failing
# one possible). The rotors do not sit on one shaft, and a hinge carries only rotors on its pivot.
# PWM as ArduPilot's tilt output: 1000 us = vertical (hover, and what an unset channel reads),
# 2000 us = 90 deg forward; pwm = 1000 + (1000 us / 90 deg) s_0 = 1000 + 636.62 s_0 [rad].
# Servo: 120 deg/s, 50 ms (a metal-gear tilt servo; ArduPlane limits the rate further with
# Q_TILT_RATE_UP/DN, 40 deg/s by default).
#
# Outputs as ArduPlane's QuadPlane: SERVO1 aileron (both ailerons on one lead, the right one
# reversed), SERVO2 elevator, SERVO4 rudder, SERVO5..8 motors 1..4 (quad X: 1 front-right CCW,
# 2 rear-left CCW, 3 front-left CW, 4 rear-right CW), SERVO9..12 tilt. Surface PWM: above 1500 us
# rolls right, pitches nose up, yaws right (ArduPilot's servo-function senses), full deflection
# at 1000/2000 us.
#
# Numbers (notes VTOL_NOTES.md §3.7: the derived "tilt-rotor (FW-VTOL-like, 4 x 10 in)" design
# point; ArduPilot SITL's plane wing, SIM_Plane.h: S 0.45 m^2, b 1.88 m, c 0.24 m; PX4's gz
# tiltrotor 5 kg on 2 x 0.5 m^2):
#   - mass 2.5 kg, wing S = 0.45 m^2, b = 1.88 m, c = 0.24 m, AR 7.85: wing loading 54 N/m^2,
#     stall 8.5 m/s at the model's C_L,max 1.21 (12.4 deg), cruise 12-15 m/s (C_L 0.75-0.45);
#   - inertia: wing 0.4 kg (Ixx = m b^2/12 = 0.118), four 100 g motor groups at (+-0.35, +-0.45)
#     (0.081 / 0.049 / 0.130), 1.2 kg fuselage and battery (Iyy ~0.05), 150 g tail at -0.8 m
#     (Iyy, Izz +0.084): J = (0.21, 0.19, 0.38) kg m^2 (PX4's 5 kg models scaled by mass: 0.24 /
#     0.17 / 0.41);
#   - rotors: 10 x 5 in (R = 0.127 m), b = 1.2e-5 N s^2 (C_T = 0.093), hover 714 rad/s (6800
#     rpm), 1100 rad/s max: thrust-to-weight 2.4; d = 2.0e-7 N m s^2, i.e. figure of merit 0.60
#     in hover (ideal power T^1.5 / sqrt(2 rho A) = 43 W per rotor, shaft d W^3 = 73 W); with the
#     0.8 motor+ESC efficiency the hover draws ~365 W electrical (notes: 359 W), ~25 A at 4S;
#   - wing: cambered section, C_L0 0.3, C_La = 2 pi/(1 + 2/AR) = 5.0 /rad, stall 12 deg, C_D0
#     0.02, e 0.85, C_m0 -0.05 about its quarter chord; 3 deg dihedral; the quarter chord 2 cm
#     ahead of the CoM; outer halves carry 25 %-chord ailerons (+-20 deg);
#   - tail: horizontal 0.45 x 0.15 m (volume 0.5) at -0.8 m, incidence -2 deg (trim at ~14 m/s:
#     wing lift and C_m0 against the tail), 35 % elevator (+-25 deg); fin 0.22 x 0.16 m, 35 %
#     rudder; the tail is outside the rotors' wakes in hover and cruise;
#   - body drag F_0 (fuselage, booms, nacelles, stopped propellers): C_D A = 0.012 m^2 along x,
#     0.06 m^2 sideways, 0.08 m^2 vertically (the wing's own normal-flow drag is the surfaces');
#   - the front rotors' wakes wash the wing at y = +-0.45 m once tilted forward (slipstream).
name: tiltrotor
description: Quad tilt-rotor convertible (seed 002 FW-VTOL class), tilt-rotor law under the copter modes for now
vehicle: copter                 # QuadPlane mode table comes with the tilt-rotor law (issue #11)
mav_type: QUADROTOR             # VTOL_TILTROTOR (21) with the QuadPlane mode table: pymavlink, MAVProxy
                                # and QGC read type 21 as a plane and send ArduPlane mode numbers
                                # (GUIDED 15), which the copter table refuses
frame_class: quad
controller: tiltrotor           # seed 002 §4.3 thrust-vector law (autopilot/control/tiltrotor)
allocator: tiltrotor            # one tilt s_0, four rotors, surfaces by dynamic pressure

mass_kg: 2.5
inertia_kg_m2: [0.21, 0.19, 0.38]

rotor_models:
  prop10:
    thrust_coeff_b: 1.2e-5
    drag_coeff_d: 2.0e-7
    rotor_inertia_kg_m2: 8.0e-5
    motor_time_constant_s: 0.050
    max_speed_rad_s: 1100.0
    min_speed_rad_s: 0.0
    idle_speed_rad_s: 110.0
    radius_m: 0.127
    # advance ratio J = V/(n D): FAST-UAV's regression of APC multirotor propellers (Budinger et
    # al., fastuav PropellerAerodynamicsModel.aero_coefficients_axial) at pitch/diameter 0.5
    # (10 x 5), as ratios to its J = 0: C_T(0) 0.1195, C_P(0) 0.0466 (this model's static
    # 0.093 / 0.038 stay, hover unchanged). Thrust falls to 0.45 at J 0.5 and 0 at J 0.74 (its
    # zero-thrust J, 0.197 + 1.094 P/D); torque and power to 0.78 at J 0.5, 0 at J 0.80. With this
    # model's C_T(0)/C_P(0) the propulsive efficiency J C_T / C_P peaks at 0.72 near J 0.6.
    thrust_advance: [-0.5475, -1.1852, 0.1760]
    torque_advance: [0.8835, -2.6501, 0.0]

rotors:
  - {name: m1, position_frd_m: [0.35, 0.45, -0.03], axis_frd: [0, 0, -1], spin: 1, channel: 4, mount: t1}    # front right, CCW
  - {name: m2, position_frd_m: [-0.35, -0.45, -0.03], axis_frd: [0, 0, -1], spin: 1, channel: 5, mount: t2}  # rear left, CCW
  - {name: m3, position_frd_m: [0.35, -0.45, -0.03], axis_frd: [0, 0, -1], spin: -1, channel: 6, mount: t3}  # front left, CW
  - {name: m4, position_frd_m: [-0.35, 0.45, -0.03], axis_frd: [0, 0, -1], spin: -1, channel: 7, mount: t4}  # rear right, CW

hinges:                          # one 1-DOF tilt hinge per rotor, all sent the same s_0
  t1:
    pivot_frd_m: [0.35, 0.45, -0.03]
    axes:
      tilt:
        axis_frd: [0.0, -1.0, 0.0]
        channel: 8               # SERVO9 (motor tilt)
        servo: {max_rate_deg_s: 120, time_constant_s: 0.05, range_deg: [0, 90]}
        pwm: {center_us: 1000, us_per_rad: 636.6197723675814}
        stage: {mass_kg: 0.10, inertia_kg_m2: 1.5e-4}
  t2:
    pivot_frd_m: [-0.35, -0.45, -0.03]
    axes:
      tilt:
        axis_frd: [0.0, -1.0, 0.0]
        channel: 9               # SERVO10 (motor tilt)
        servo: {max_rate_deg_s: 120, time_constant_s: 0.05, range_deg: [0, 90]}
        pwm: {center_us: 1000, us_per_rad: 636.6197723675814}
        stage: {mass_kg: 0.10, inertia_kg_m2: 1.5e-4}
  t3:
    pivot_frd_m: [0.35, -0.45, -0.03]
    axes:
      tilt:
        axis_frd: [0.0, -1.0, 0.0]
        channel: 10               # SERVO11 (motor tilt)
        servo: {max_rate_deg_s: 120, time_constant_s: 0.05, range_deg: [0, 90]}
        pwm: {center_us: 1000, us_per_rad: 636.6197723675814}
        stage: {mass_kg: 0.10, inertia_kg_m2: 1.5e-4}
  t4:
    pivot_frd_m: [-0.35, 0.45, -0.03]
    axes:
      tilt:
        axis_frd: [0.0, -1.0, 0.0]
        channel: 11               # SERVO12 (motor tilt)
        servo: {max_rate_deg_s: 120, time_constant_s: 0.05, range_deg: [0, 90]}
        pwm: {center_us: 1000, us_per_rad: 636.6197723675814}
        stage: {mass_kg: 0.10, inertia_kg_m2: 1.5e-4}

aero_models:
  wing:
    aspect_ratio: 7.85           # b^2 / S of the whole wing (each half uses it)
    cl0: 0.30
    cl_alpha_per_rad: 5.01       # 2 pi / (1 + 2 / AR)
    stall_deg: 16                # the blend's alpha_0: C_L,max 1.21 at 12.4 deg (the blend softens it)
    blend_m: 30
    cd0: 0.020
    oswald: 0.85
    cm0: -0.05
    cm_alpha_per_rad: 0.0
    # cd_flat_plate: default 2 / (1 + exp(-0.224 - 0.115 AR)) = 1.51 (C_D(90 deg) = 1.53)
  tail:
    aspect_ratio: 3.0
    cl0: 0.0
    stall_deg: 15
    cd0: 0.020
    oswald: 0.8
  fin:
    aspect_ratio: 2.0            # 1.4 geometric, end-plated by the fuselage and tailplane
    cl0: 0.0
    stall_deg: 16
    cd0: 0.020
    oswald: 0.8

# panels: aerodynamic centre (quarter chord) of each; normal (0, -+sin 3deg, cos 3deg): dihedral
surfaces:
  - {name: wing_l_in, model: wing, position_frd_m: [0.02, -0.235, -0.0123], span_m: 0.47, chord_m: 0.24,
     normal_frd: [0.0, -0.052336, 0.998630]}
  - name: wing_l_out
    model: wing
    position_frd_m: [0.02, -0.705, -0.0369]
    span_m: 0.47
    chord_m: 0.24
    normal_frd: [0.0, -0.052336, 0.998630]
    control: {channel: 0, chord_fraction: 0.25, range_deg: [-20, 20],
              servo: {max_rate_deg_s: 400, time_constant_s: 0.02}, pwm: {center_us: 1500, us_per_rad: 1432.39}}
  - {name: wing_r_in, model: wing, position_frd_m: [0.02, 0.235, -0.0123], span_m: 0.47, chord_m: 0.24,
     normal_frd: [0.0, 0.052336, 0.998630]}
  - name: wing_r_out
    model: wing
    position_frd_m: [0.02, 0.705, -0.0369]
    span_m: 0.47
    chord_m: 0.24
    normal_frd: [0.0, 0.052336, 0.998630]
    control: {channel: 0, chord_fraction: 0.25, range_deg: [-20, 20],   # reversed on the Y lead
              servo: {max_rate_deg_s: 400, time_constant_s: 0.02}, pwm: {center_us: 1500, us_per_rad: -1432.39}}
  - name: htail
    model: tail
    position_frd_m: [-0.80, 0.0, -0.05]
    span_m: 0.45
    chord_m: 0.15
    incidence_deg: -2.0
    control: {channel: 1, chord_fraction: 0.35, range_deg: [-25, 25],   # PWM up: trailing edge up
              servo: {max_rate_deg_s: 400, time_constant_s: 0.02}, pwm: {center_us: 1500, us_per_rad: -1145.92}}
  - name: fin
    model: fin
    position_frd_m: [-0.80, 0.0, -0.16]
    span_m: 0.22
    chord_m: 0.16
    normal_frd: [0.0, 1.0, 0.0]
    control: {channel: 3, chord_fraction: 0.35, range_deg: [-25, 25],   # PWM up: trailing edge right
              servo: {max_rate_deg_s: 400, time_constant_s: 0.02}, pwm: {center_us: 1500, us_per_rad: 1145.92}}

airspeed:                        # pitot on the nose
  position_frd_m: [0.40, 0.0, 0.0]
  axis_frd: [1, 0, 0]
  rate_hz: 20
  noise_pa: 2.0                  # ArduPilot SITL's SIM_ARSPD_RND default
  ratio: 1.9936                  # ARSPD_RATIO default
  min_healthy_m_s: 3.0

body:
  drag_coeff_n_s2_m2: [0.0074, 0.037, 0.049]   # 0.5 rho C_D A
  gear_points_frd_m:
    - [0.20, 0.30, 0.10]
    - [0.20, -0.30, 0.10]
    - [-0.25, 0.30, 0.10]
    - [-0.25, -0.30, 0.10]
  gear_radius_m: 0.01

battery:                         # 4S 5000 mAh
  cells: 4
  capacity_mah: 5000
  cell_full_v: 4.2
  cell_empty_v: 3.3
  internal_resistance_ohm: 0.02
  avionics_current_a: 0.5
  motor_efficiency: 0.8          # motor + ESC (the propeller's losses are in drag_coeff_d)

sensors:
  imu_rate_hz: 1000
  gyro_noise_rad_s: 0.003
  gyro_bias_rad_s: 0.002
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

# OS4 attitude damping scaled to this inertia and lever (l = 0.57 m) as tri.yaml explains:
# k1 = 0.96 * 2 sqrt(144) Ixx / l, k2 likewise with Iyy, k3 = 2 sqrt(16) Izz.
parameters:
  OS4_ATT_K1: 8.49
  OS4_ATT_K2: 7.68
  OS4_ATT_K3: 3.04
