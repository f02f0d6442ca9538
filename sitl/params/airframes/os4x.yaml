# OS4 quadrotor (seed 003) in X layout: same vehicle as os4.yaml, rotors at 45 degrees in
# ArduPilot's X motor order (1 front-right CCW, 2 back-left CCW, 3 front-left CW, 4 back-right CW).
# The notes below are those of os4.yaml, seed 003 (Bouabdallah, Murrieri, Siegwart: "Design and control of an indoor
# micro quadrotor"). "+" layout exactly as the seed numbers it (Fig. 2, eq. 4/6):
#   rotor 1 front, 2 right, 3 back, 4 left; (1,3) and (2,4) turn in opposite directions.
#
# Frame conversion, done once here: the seed's body frame is z-up (x forward, y left, Fig. 3).
# We use FRD. Deriving eq. 4 from geometry in FRD (thrust along -z, torque = r x F - d w^2 s a):
#   tau_x = l b (W4^2 - W2^2)           (same as the seed: x is the same axis)
#   tau_y = l b (W1^2 - W3^2)           (seed: l b (W3^2 - W1^2); y_FRD = -y_seed)
#   tau_z = d (W1^2 + W3^2 - W2^2 - W4^2) (seed: d (W2^2+W4^2-W1^2-W3^2); z_FRD = -z_seed)
# so rotor 2 sits at +y_FRD (right), rotor 4 at -y_FRD, rotors 1/3 spin counter-clockwise seen from
# above (spin vector along the thrust axis: spin = +1), rotors 2/4 clockwise (spin = -1).
#
# Numbers. The seed prints only the mass (Sec. IV: "about 235 g for all the flying system"), the
# motor saturation (Sec. VI: 600 rad/s) and the 30 Hz loop. The rest is chosen and explained:
#   - arm length l = 0.20 m (a carbon-rod cross of that size, Fig. 4);
#   - b such that hover is at ~390 rad/s, i.e. thrust-to-weight 2.4 at the 600 rad/s saturation
#     (the seed's bench propeller with b = 3.13e-5 would hover at 136 rad/s, 20x over-powered);
#   - d/b = 0.024 m, the ratio of the OS4 propeller coefficients reported by the OS4 team;
#   - inertia: four ~41 g propulsion groups (29 g motor + 6 g gearbox + 6 g propeller) at 0.20 m
#     plus the IMU/centre hub: Ixx = Iyy = 2*0.041*0.2^2 + hub = 3.4e-3, Izz = 4*0.041*0.2^2 + hub;
#   - rotor+propeller inertia J_r (eq. 5) of a 6 g, 12 cm propeller + gear train ~ 1e-5 kg m^2;
#   - motor time constant 30 ms (eq. 9, tau = R J_t / k_m^2 for a 1724 motor with gearbox).
name: os4x
description: OS4 quadrotor in X layout (ArduPilot motor order 1 FR, 2 BL, 3 FL, 4 BR)
vehicle: copter                 # mode table: ArduCopter
mav_type: QUADROTOR            # MAVLink MAV_TYPE name
frame_class: quad               # ArduPilot FRAME_CLASS meaning: quad
controller: os4                 # autopilot control law family (registry in autopilot/control)
allocator: fixed_rotor_mixer    # autopilot allocation (registry in autopilot/allocation)

mass_kg: 0.235
inertia_kg_m2: [3.4e-3, 3.4e-3, 6.6e-3]   # principal, about the CoM, FRD
arm_length_m: 0.20

rotor_models:                    # one model, used by every rotor
  os4_prop:
    thrust_coeff_b: 3.79e-6        # N s^2   (f = b W^2, eq. 6)
    drag_coeff_d: 9.1e-8           # N m s^2 (tau = d W^2, eq. 4)
    rotor_inertia_kg_m2: 1.0e-5    # J_r of eq. 5 (gyroscopic and inertial counter-torque)
    motor_time_constant_s: 0.030   # tau of eq. 9
    max_speed_rad_s: 600.0         # seed Sec. VI saturation
    min_speed_rad_s: 0.0
    idle_speed_rad_s: 60.0         # spin when armed and idle (ArduPilot MOT_SPIN_ARM)

# rotors in motor order: {name, position_frd_m: [x, y, z], axis_frd: [0, 0, -1], spin: +1|-1,
#   channel (0-based, default: the index), model (a rotor_models name), mount (a hinge, or none)}
# spin = +1: rotor angular velocity along the thrust axis (CCW seen from above for a lifting rotor)
rotors:
  - {position_frd_m: [0.141421, 0.141421, 0.0], axis_frd: [0, 0, -1], spin: 1}    # 1 front-right CCW
  - {position_frd_m: [-0.141421, -0.141421, 0.0], axis_frd: [0, 0, -1], spin: 1}  # 2 back-left CCW
  - {position_frd_m: [0.141421, -0.141421, 0.0], axis_frd: [0, 0, -1], spin: -1}  # 3 front-left CW
  - {position_frd_m: [-0.141421, 0.141421, 0.0], axis_frd: [0, 0, -1], spin: -1}  # 4 back-right CW

body:
  # quadratic body drag F = -c * v_air * |v_air| per body axis (seed 002: F0(va) = -c0 va|va|)
  drag_coeff_n_s2_m2: [0.010, 0.010, 0.020]
  # landing gear contact points (FRD, m, from the CoM) with sphere radius
  gear_points_frd_m:
    - [0.10, 0.10, 0.08]
    - [0.10, -0.10, 0.08]
    - [-0.10, 0.10, 0.08]
    - [-0.10, -0.10, 0.08]
  gear_radius_m: 0.01

battery:
  cells: 3
  capacity_mah: 1300
  cell_full_v: 4.2
  cell_empty_v: 3.3
  internal_resistance_ohm: 0.05
  avionics_current_a: 0.3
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

# per-airframe overrides of the parameter schema defaults (params/schema/*.yaml)
parameters: {}
