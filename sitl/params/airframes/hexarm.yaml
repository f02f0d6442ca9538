# Seed 001's articulated aerial robot (Kobilarov, "Trajectory Control of a Class of Articulated
# Aerial Robots", Sec. IV): the Y6 hexrotor of hexa.yaml with a 2-link arm hanging from the base
# that reaches forward between the two front spokes (the front, +x, is open between the +-60 deg
# spokes). Realistic actuators and sensors: 35 ms motor lag, the hexa's IMU/baro/mag/GPS noise,
# the EKF, joint motors with a stall torque and a no-load speed, encoder noise.
# hexarm_ideal.yaml is the paper's setting (truth state, ideal motors, unsaturated arm).
#
# Numbers (the paper prints none; design/HEXARM_NOTES.md sec. 1.9, the "recommended set"):
#   - base m0 = 0.8 kg, J0 = gcop Airm's per-kg base inertia (4.32e-3, 4.32e-3, 8.41e-3) x 0.8;
#   - links: l1 = l2 = 0.3 m, m1 = m2 = 0.2 kg, solid 0.05 x 0.05 x 0.3 m boxes (gcop Airm's arm),
#     inertia from the box (sitl/components/arm.py): (1.5417e-3, 1.5417e-3, 8.33e-5) kg m^2;
#   - total m = 1.2 kg: hover thrust m g = 11.77 N, inside Fig. 3's 11-13 N "u" axis (gcop's
#     1 kg base would give 13.73 N, outside it);
#   - shoulder at the base CoM (the seed's geometry, l0 = 0 in gcop);
#   - joints: range +-3 rad (gcop Airbot's joint limits, here +-171.9 deg), stall torque 2 N m
#     (Fig. 3's tau_r1 axis is -2..2 N m), no-load speed 10 rad/s (gcop Airbot), viscous damping
#     0.01 N m s/rad (gcop Airm), 14-bit magnetic encoders (2 pi / 2^14 = 3.8e-4 rad steps: white
#     noise 1e-4 rad; rate from the encoder's differentiation, 0.005 rad/s).
#   - channels: rotors on 0..5 (ArduCopter Y6B order, hexa.yaml), joint 1 (shoulder) torque on
#     0-based channel 6, joint 2 (elbow) on 7 (SERVO7/SERVO8 in 1-based numbering; SERVO9/10 are
#     the joint-angle view of DO_SET_SERVO and SERVO_OUTPUT_RAW, autopilot/mavlink arm side);
#     torque = (pwm - 1500 us) / 250 us/N m: the 1000..2000 us span is +-2 N m, the stall torque.
#
# Ground contact (landing gear, not a stowed pose): the arm hangs straight down at rest (r = 0,
# the pose the vehicle starts in and the reaching manoeuvre of Fig. 2-3 starts near) and is
# 0.6 m long, so the base stands on four tall legs whose feet are 0.65 m below the base CoM,
# 0.25 m out along x and y: the tip clears the ground by 5 cm when hanging, the vehicle tips
# over only past ~24 deg, and take-off and landing need no arm manoeuvre (the arm's links
# collide with the ground, so a misplaced arm touches it rather than passing through). The
# legs' mass is part of the base.
inherit: hexa
name: hexarm
description: Y6 hexrotor with a 2-link arm (seed 001 Sec. IV, Kobilarov's articulated aerial robot)
controller: hexarm              # autopilot/control/hexarm (Prop. 2; ARM_COUPLING 0 = baseline)

mass_kg: 1.2                    # the whole vehicle: base 0.8 + links 2 x 0.2
inertia_kg_m2: [3.456e-3, 3.456e-3, 6.728e-3]   # the BASE's, about its CoM (the body origin)

body:
  gear_points_frd_m:            # four tall legs (see above)
    - [0.25, 0.25, 0.64]
    - [0.25, -0.25, 0.64]
    - [-0.25, 0.25, 0.64]
    - [-0.25, -0.25, 0.64]
  gear_radius_m: 0.01

arm:
  shoulder_frd_m: [0.0, 0.0, 0.0]
  links:
    - name: upper
      mass_kg: 0.2
      length_m: 0.3
      box_m: [0.05, 0.05]
      joint:
        range_deg: [-171.887, 171.887]        # +-3 rad
        torque_limit_nm: 2.0
        rate_limit_rad_s: 10.0
        damping_nm_s_rad: 0.01
        channel: 6
        pwm: {center_us: 1500, us_per_nm: 250}
        encoder: {noise_rad: 1.0e-4, rate_noise_rad_s: 0.005}
    - name: fore
      mass_kg: 0.2
      length_m: 0.3
      box_m: [0.05, 0.05]
      joint:
        range_deg: [-171.887, 171.887]
        torque_limit_nm: 2.0
        rate_limit_rad_s: 10.0
        damping_nm_s_rad: 0.01
        channel: 7
        pwm: {center_us: 1500, us_per_nm: 250}
        encoder: {noise_rad: 1.0e-4, rate_noise_rad_s: 0.005}

parameters:
  AHRS_EKF_TYPE: 3
  # Prop. 2's angular damping K_w = diag(HXA_KW, HXA_KW, HXA_KW_YAW) for the 35 ms motor lag:
  # about z the base alone turns (Jzz 6.7e-3 kg m^2; the hanging arm adds little), so the
  # notes' k_omega = 1.2 N m s makes the yaw rate loop k_omega / Jzz ~ 180 rad/s, far beyond the
  # rotors' 1/0.035 = 28 rad/s: the yaw rings at the mixer's limits (top rotors at MOT_SPIN_MIN,
  # bottom ones at full) and the hover sits 0.52 m low. A scalar 0.3 for all axes cures the yaw
  # but leaves roll/pitch (locked J ~ 0.04 kg m^2 about the CoM with the arm hanging) at damping
  # ratio k_w / (2 sqrt(k_R J)) ~ 0.25 (1.0 with 1.2; yaw 0.6 with 0.3): on EKF estimates
  # the roll then oscillates and the vehicle flips in the take-off. Roll/pitch keep 1.2, yaw 0.3.
  HXA_KW: 1.2
  HXA_KW_YAW: 0.3
  # Touchdown at ArduPilot's default LAND_SPEED 50 cm/s on the tall gear tips this airframe over
  # (35 ms rotor lag; truth state and EKF alike, tests/unit/test_hexarm_realistic_flight.py);
  # at 30 cm/s (the parameter's minimum) it lands and disarms. hexarm_ideal keeps 50.
  LAND_SPEED: 30
