"""The one output mapper: named actuator values -> servo-packet channels (PWM, microseconds).

Rotor i goes to its own `channel` as throttle PWM of W_i / W_max,i (1000 us = stopped); servo j
to `servo_channels[j]` through its own PwmMap (center + us_per_rad * wrap(angle), the
convention simbridge decodes); arm joint k to its channel through its TorquePwm (center +
us_per_nm * torque, sitl/components/arm.py). Channels nobody drives are 0 (unset), as
ArduPilot's SITL packet. Later actuator kinds (surfaces) add their lists here.
"""
from __future__ import annotations

from autopilot.allocation.blocks import EffectivenessLayout
from sitl.components import PwmMap
from sitl.jsonlink import throttle_to_pwm


class OutputMapper:
    def __init__(self, layout: EffectivenessLayout):
        self.rotor_channels = tuple(r.channel for r in layout.rotors)
        self.servo_channels = tuple(layout.servo_channels)
        self.joint_channels = tuple(j.channel for j in layout.joints)
        self.w_max = tuple(r.max_speed_rad_s for r in layout.rotors)
        used = self.rotor_channels + self.servo_channels + self.joint_channels
        if len(set(used)) != len(used) or min(used, default=0) < 0:
            raise ValueError(f"output channels must be distinct and >= 0: {used}")
        self.n_channels = max(used) + 1 if used else 0
        self.names = tuple(r.name for r in layout.rotors) + tuple(
            f"servo{j + 1}" for j in range(len(self.servo_channels))) + tuple(
            f"joint{k + 1}" for k in range(len(self.joint_channels)))
        self._rotors = tuple(zip(range(len(self.rotor_channels)), self.rotor_channels, self.w_max))
        maps = tuple(layout.servo_pwm) or (PwmMap(),) * len(self.servo_channels)
        self._servos = tuple((j, ch, maps[j].angle_to_pwm)
                             for j, ch in enumerate(self.servo_channels))
        self._joints = tuple((k, j.channel, j.pwm.torque_to_pwm)
                             for k, j in enumerate(layout.joints))

        # rotors on channels 0..n-1 in order, one max speed, no servos: the common multirotor
        self._plain = (self.rotor_channels == tuple(range(len(self.rotor_channels)))
                       and not self.servo_channels and not self.joint_channels
                       and len(set(self.w_max)) == 1)
        self._wmax = self.w_max[0] if self.w_max else 1.0

    def pwm(self, rotor_speed_rad_s, servo_angle_rad=(), joint_torque_nm=()
            ) -> tuple[float, ...]:
        """Servo-packet channels; joints without a torque given get 0 N m (their center)."""
        if self._plain:
            wm = self._wmax
            return tuple([throttle_to_pwm(w / wm) if w > 0 else 1000.0 for w in rotor_speed_rad_s])
        out = [0.0] * self.n_channels
        for i, ch, wm in self._rotors:
            w = rotor_speed_rad_s[i]
            out[ch] = throttle_to_pwm(w / wm) if w > 0 else 1000.0
        if servo_angle_rad:
            for j, ch, to_pwm in self._servos:
                out[ch] = to_pwm(servo_angle_rad[j])
        if self._joints:
            n = len(joint_torque_nm)
            for k, ch, to_pwm in self._joints:
                out[ch] = to_pwm(joint_torque_nm[k] if k < n else 0.0)
        return tuple(out)
