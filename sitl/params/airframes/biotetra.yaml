# BioTetra, seed 000 (Li, Wang, Ma: "BioTetra: A Bioinspired Multi-Rotor Aerial Vehicle").
# Four 2-DOF tilting rotor modules at the vertices of a regular tetrahedron (eq. 1); each module
# turns its thrust about X_Pi (alpha) and Y_Pi (beta) (eq. 2, 9, 16), so force and attitude are
# independent (omnidirectional).
#
# Frame conversion, done once in sitl/tilt_modules.py: the seed's body frame is z-up (x forward,
# y left); FRD = diag(1, -1, -1) * seed. Module 1 is at +x below the CoM, 2 at +y_seed (left,
# so -y FRD) above, 3 at -x below, 4 at +y FRD above (eq. 1 columns). At alpha = beta = 0 every
# thrust axis is perpendicular to its arm and tilted by gamma = 35.26 deg from the vertical
# (cos gamma = sqrt(6)/3, eq. 2).
#
# Numbers. The seed prints none of mass, inertia, l or rotor constants; they are chosen for a
# vehicle of the size in Fig. 1 (a ~0.5 m tetrahedron with 9-inch propellers) and explained:
#   - l = 0.25 m, CoM to module centre (eq. 1);
#   - per module 0.15 kg: alpha stage 0.08 kg (motor 55 g, propeller 12 g, mount), the alpha
#     servo and its bracket 0.03 kg (beta stage), the beta servo and arm tip 0.04 kg (fixed);
#     hub 0.46 kg (4S 2200 mAh battery 0.24 kg, flight controller, ESCs, frame) and four 20 g
#     arms: total 1.15 kg;
#   - inertia: the seed's Sec. II argument (points at the vertices of a regular tetrahedron give
#     an isotropic tensor): 4 module masses m at l give (8/3) m l^2 = 0.0250, the arms (rods)
#     0.0011, the hub (0.1 m cube) 0.0008: J = 0.027 I kg m^2;
#   - rotors (eq. 3-4): k1 = 7.5e-6 N s^2 (7.5 N at 1000 rad/s: thrust-to-weight 2.7 with all
#     four vertical), k2 = 0.016 m (torque/thrust ratio of a 9x4.5 propeller), so
#     drag_coeff_d = k1 k2 = 1.2e-7 N m s^2; hover at 612 rad/s; J_r = 5e-5 kg m^2; first-order
#     motor lag 40 ms;
#   - servos: position servos with 400 deg/s slew and a 20 ms position loop, continuous rotation
#     (slip-ring modules: the seed's 360 deg manoeuvre, Fig. 5, turns beta of modules 1/3 and
#     alpha of modules 2/4 through a full turn); a finite range is given as range_deg: [lo, hi].
#   - spin: modules 1/3 +1, 2/4 -1 (eq. 6's drag torques cancel at hover). The seed writes
#     tau_i = c2 f_i without a sign; alternating spins are what a buildable vehicle has.
name: biotetra
description: BioTetra tetrahedral omnidirectional vehicle (seed 000), four 2-DOF tilting rotors
mav_type: QUADROTOR            # ArduCopter identity: ground stations fly it as a copter
frame_class: quad
omnidirectional: true          # attitude is independent of force (full-pose commands accepted)
controller: full_pose          # eq. 26-28 (autopilot/control/full_pose.py)
allocator: tilt_modules        # eq. 16-24 (autopilot/allocation/tilt_allocator.py)

mass_kg: 1.15
inertia_kg_m2: [0.027, 0.027, 0.027]

tilt_modules:
  layout: tetrahedron          # eq. 1
  arm_length_m: 0.25           # l
  spin: [1, -1, 1, -1]
  channels:                    # servo-packet channels (0-based)
    motor: [0, 1, 2, 3]
    alpha: [4, 5, 6, 7]
    beta: [8, 9, 10, 11]
  alpha_servo: {max_rate_deg_s: 400, time_constant_s: 0.02}          # no range_deg: continuous
  beta_servo: {max_rate_deg_s: 400, time_constant_s: 0.02}
  moving_mass:                 # what the servos move (reacts on the body, seed Sec. V error source)
    alpha_stage_kg: 0.08
    beta_stage_kg: 0.03
    alpha_stage_inertia_kg_m2: 4.0e-5
    beta_stage_inertia_kg_m2: 1.5e-5
  ideal_actuators: false       # true: servos and motors follow commands instantly (biotetra_ideal)

rotor:
  thrust_coeff_b: 7.5e-6       # k1 of eq. 3 [N s^2]
  drag_coeff_d: 1.2e-7         # k1 k2 of eq. 4 [N m s^2]
  rotor_inertia_kg_m2: 5.0e-5
  motor_time_constant_s: 0.040
  max_speed_rad_s: 1000.0
  min_speed_rad_s: 0.0
  idle_speed_rad_s: 100.0

# rotors: generated from tilt_modules at zero tilt (sitl/airframe.py)

body:
  drag_coeff_n_s2_m2: [0.02, 0.02, 0.02]     # a roughly spherical vehicle: isotropic
  # four legs below the two lower modules (z_FRD of modules 1/3 is +0.144 m)
  gear_points_frd_m:
    - [0.12, 0.12, 0.20]
    - [0.12, -0.12, 0.20]
    - [-0.12, 0.12, 0.20]
    - [-0.12, -0.12, 0.20]
  gear_radius_m: 0.01

battery:
  cells: 4
  capacity_mah: 2200
  cell_full_v: 4.2
  cell_empty_v: 3.3
  internal_resistance_ohm: 0.03
  avionics_current_a: 0.4
  motor_efficiency: 0.6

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

parameters: {}
