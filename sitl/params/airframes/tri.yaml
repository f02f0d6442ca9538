# Tricopter in ArduCopter's layout (AP_MotorsTri; FRAME_CLASS 7, MAV_TYPE_TRICOPTER = 15): motor 1
# front right at +60 deg, motor 2 front left at -60 deg, motor 4 at the rear (180 deg), on
# outputs 1, 2 and 4 (0-based channels 0, 1, 3); the rear motor is tilted by the tail servo on
# output 7 (AP_MOTORS_CH_TRI_YAW = CH_7: 0-based channel 6). Spins as ArduPilot's SITL tricopter
# (SIM_Frame tri_motors): 1 CCW (+1), 2 CW (-1), 4 CCW (+1) seen from above. The one unpaired
# CCW rotor's drag torque d W^2 is cancelled by tilting the tail thrust sideways:
# sin(theta) = d / (b l_tail) = 0.016 / 0.25, theta = 3.7 deg at hover.
#
# The tail servo is a 1-DOF hinge at the rear motor: it turns the motor about the boom (body x)
# axis. Axis (-1, 0, 0): a positive angle tilts the rear thrust toward -y (left), which yaws
# the nose right (positive FRD yaw torque x_tail F_y > 0) - our convention: PWM above 1500 us
# yaws right. PWM map as ArduCopter's with MOT_YAW_SV_ANGLE = 30 (its default): the servo
# output range 1000..2000 us is +-30 deg, pwm = 1500 + (500 / 30 deg) angle = 1500 + 954.93 angle.
# The mechanism allows +-40 deg (range_deg).
#
# Numbers (a generic 500-class tricopter, chosen and explained):
#   - arms l = 0.25 m; front motors at (l cos 60, +-l sin 60) = (0.125, +-0.2165), the rear at
#     (-0.25, 0): the three are 120 deg apart, so equal thrusts balance pitch about the CoM;
#   - mass 1.1 kg: hover 10.8 N, 3.6 N per rotor;
#   - inertia: three 90 g motor groups at 0.25 m give Ixx = Iyy = 0.0084, Izz = 0.0169; the hub
#     (0.83 kg, 0.12 m x 0.12 m x 0.05 m) and the arms add ~0.0025 / ~0.003:
#     J = (0.011, 0.011, 0.020) kg m^2;
#   - rotors: 10-inch propellers, b = 8.5e-6 N s^2 (hover 651 rad/s, thrust-to-weight 2.4 at the
#     1000 rad/s limit), d/b = 0.016 m, J_r = 6e-5 kg m^2, 40 ms motor lag;
#   - tail servo: a digital servo of 0.1 s / 60 deg (600 deg/s slew) with a 20 ms position loop;
#     it moves the motor and propeller (70 g, 6e-5 kg m^2 about the boom axis).
name: tri
description: Tricopter (ArduCopter layout, rear motor on the yaw tail servo)
vehicle: copter                 # mode table: ArduCopter
mav_type: TRICOPTER
frame_class: tri                # ArduPilot FRAME_CLASS 7
controller: os4
allocator: effectiveness        # the generic effectiveness allocation (the tail servo is a hinge)

mass_kg: 1.1
inertia_kg_m2: [0.011, 0.011, 0.020]

rotor_models:
  prop10:
    thrust_coeff_b: 8.5e-6
    drag_coeff_d: 1.36e-7
    rotor_inertia_kg_m2: 6.0e-5
    motor_time_constant_s: 0.040
    max_speed_rad_s: 1000.0
    min_speed_rad_s: 0.0
    idle_speed_rad_s: 100.0

rotors:
  - {name: m1, position_frd_m: [0.125, 0.216506, 0.0], axis_frd: [0, 0, -1], spin: 1, channel: 0}    # front right, CCW
  - {name: m2, position_frd_m: [0.125, -0.216506, 0.0], axis_frd: [0, 0, -1], spin: -1, channel: 1}  # front left, CW
  - {name: m4, position_frd_m: [-0.25, 0.0, 0.0], axis_frd: [0, 0, -1], spin: 1, channel: 3, mount: tail}  # rear, CCW

hinges:
  tail:
    pivot_frd_m: [-0.25, 0.0, 0.0]
    axes:
      yaw:
        axis_frd: [-1.0, 0.0, 0.0]
        channel: 6              # SERVO7
        servo: {max_rate_deg_s: 600, time_constant_s: 0.02, range_deg: [-40, 40]}
        pwm: {center_us: 1500, us_per_rad: 954.9296585513721}
        stage: {mass_kg: 0.07, inertia_kg_m2: 6.0e-5}

body:
  drag_coeff_n_s2_m2: [0.015, 0.015, 0.03]
  gear_points_frd_m:
    - [0.10, 0.10, 0.10]
    - [0.10, -0.10, 0.10]
    - [-0.10, 0.10, 0.10]
    - [-0.10, -0.10, 0.10]
  gear_radius_m: 0.01

battery:                        # 4S 2200 mAh
  cells: 4
  capacity_mah: 2200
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
# here (with the defaults' k1 the damping ratio would be 0.37).
parameters:
  OS4_ATT_K1: 1.014
  OS4_ATT_K2: 1.014
  OS4_ATT_K3: 0.16
