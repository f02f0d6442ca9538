# BioTetra, seed 000 (Li, Wang, Ma: "BioTetra: A Bioinspired Multi-Rotor Aerial Vehicle").
# Four 2-DOF tilting rotor modules at the vertices of a regular tetrahedron (eq. 1); each module
# turns its thrust about X_Pi (alpha) and Y_Pi (beta) (eq. 2, 9, 16), so force and attitude are
# independent (omnidirectional).
#
# Frame conversion (seed z-up body frame -> FRD = diag(1, -1, -1) * seed), written out below
# as numbers; tests/unit/test_tilt_geometry.py checks them against eq. 1/2 computed by
# sitl/tilt_modules.py. Each module is one 2-DOF hinge carrying one rotor:
#   pivot_frd_m  p_i = C l P_i                      (eq. 1, l = 0.25 m: |p_i| = l)
#   beta  (outer) axis B_i e_y,  alpha (inner) axis -B_i e_x, rotor axis B_i e_z at zero angles,
#   B_i = C R_Z((i-1) pi/2) R_Y((-1)^(i-1) gamma)    (eq. 2/9), so the thrust direction is
#   B_i R_Y(beta) R_X(-alpha) e_z = B_i (cos a sin b, sin a, cos a cos b)   (eq. 16)
# with cos(gamma) = sqrt(6)/3 = 0.816496580927726, sin(gamma) = sqrt(3)/3 = 0.5773502691896258.
# Module 1 is at +x below the CoM, 2 at +y_seed (left, so -y FRD) above, 3 at -x below, 4 at
# +y FRD above (eq. 1 columns). At alpha = beta = 0 every thrust axis is perpendicular to its arm
# and tilted by gamma = 35.26 deg from the vertical.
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
vehicle: copter                # mode table: ArduCopter
mav_type: QUADROTOR            # ArduCopter identity: ground stations fly it as a copter
frame_class: quad
omnidirectional: true          # attitude is independent of force (full-pose commands accepted)
controller: full_pose          # eq. 26-28 (autopilot/control/full_pose.py)
allocator: tilt_modules        # eq. 16-24 (autopilot/allocation/tilt_allocator.py)

mass_kg: 1.15
inertia_kg_m2: [0.027, 0.027, 0.027]

rotor_models:
  prop9:
    thrust_coeff_b: 7.5e-6       # k1 of eq. 3 [N s^2]
    drag_coeff_d: 1.2e-7         # k1 k2 of eq. 4 [N m s^2]
    rotor_inertia_kg_m2: 5.0e-5
    motor_time_constant_s: 0.040
    max_speed_rad_s: 1000.0
    min_speed_rad_s: 0.0
    idle_speed_rad_s: 100.0

# One rotor per module, on the module's pivot, turned by its hinge (spin: modules 1/3 +1, 2/4 -1).
rotors:
  - {name: m1, mount: m1, channel: 0, spin: 1, position_frd_m: [0.20412414523193148, 0.0, 0.14433756729740643], axis_frd: [0.5773502691896258, 0.0, -0.816496580927726]}
  - {name: m2, mount: m2, channel: 1, spin: -1, position_frd_m: [0.0, -0.20412414523193148, -0.14433756729740643], axis_frd: [0.0, 0.5773502691896258, -0.816496580927726]}
  - {name: m3, mount: m3, channel: 2, spin: 1, position_frd_m: [-0.20412414523193148, 0.0, 0.14433756729740643], axis_frd: [-0.5773502691896258, 0.0, -0.816496580927726]}
  - {name: m4, mount: m4, channel: 3, spin: -1, position_frd_m: [0.0, 0.20412414523193148, -0.14433756729740643], axis_frd: [0.0, -0.5773502691896258, -0.816496580927726]}

# Servos: position servos with 400 deg/s slew and a 20 ms position loop, continuous rotation (no
# range_deg: slip-ring modules); PWM 1500 + (500/pi) * angle. Stages (what each servo moves,
# reacting on the body, the seed's Sec. V error source): alpha the motor + rotor (0.08 kg),
# beta additionally the alpha servo (0.03 kg); CoM on the pivot, isotropic inertia.
# Channels (0-based): motors 0-3, alpha servos 4-7, beta servos 8-11.
hinges:
  m1:
    pivot_frd_m: [0.20412414523193148, 0.0, 0.14433756729740643]
    axes:
      beta: {axis_frd: [0.0, -1.0, 0.0], channel: 8, servo: &servo {max_rate_deg_s: 400, time_constant_s: 0.02}, stage: &beta_stage {mass_kg: 0.03, inertia_kg_m2: 1.5e-5}}
      alpha: {axis_frd: [-0.816496580927726, 0.0, -0.5773502691896258], channel: 4, servo: *servo, stage: &alpha_stage {mass_kg: 0.08, inertia_kg_m2: 4.0e-5}}
  m2:
    pivot_frd_m: [0.0, -0.20412414523193148, -0.14433756729740643]
    axes:
      beta: {axis_frd: [-1.0, 0.0, 0.0], channel: 9, servo: *servo, stage: *beta_stage}
      alpha: {axis_frd: [0.0, 0.816496580927726, 0.5773502691896258], channel: 5, servo: *servo, stage: *alpha_stage}
  m3:
    pivot_frd_m: [-0.20412414523193148, 0.0, 0.14433756729740643]
    axes:
      beta: {axis_frd: [0.0, 1.0, 0.0], channel: 10, servo: *servo, stage: *beta_stage}
      alpha: {axis_frd: [0.816496580927726, 0.0, -0.5773502691896258], channel: 6, servo: *servo, stage: *alpha_stage}
  m4:
    pivot_frd_m: [0.0, 0.20412414523193148, -0.14433756729740643]
    axes:
      beta: {axis_frd: [1.0, 0.0, 0.0], channel: 11, servo: *servo, stage: *beta_stage}
      alpha: {axis_frd: [0.0, -0.816496580927726, 0.5773502691896258], channel: 7, servo: *servo, stage: *alpha_stage}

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
