"""Lifting surfaces: named aerodynamic models and the panels (wing halves, tails) that use them,
with optional control surfaces (aileron, elevon, elevator, rudder) on servo channels.

    aero_models:                        # one or more; surfaces pick one by name
      wing: {aspect_ratio: 7.8, cl0: 0.3, cl_alpha_per_rad: 4.9, stall_deg: 14, blend_m: 30,
             cd0: 0.025, oswald: 0.85, cm0: -0.05, cm_alpha_per_rad: 0.0, cd_flat_plate: 1.5}
    surfaces:                           # list; each a flat panel at its aerodynamic centre
      - name: wing_l
        model: wing
        position_frd_m: [0.0, -0.45, -0.02]   # aerodynamic centre (quarter chord), body FRD
        span_m: 0.9                     # area = span_m * chord_m
        chord_m: 0.25
        chord_axis_frd: [1, 0, 0]       # toward the leading edge
        normal_frd: [0, 0, 1]           # the side a positive angle of attack comes from
        incidence_deg: 2.0              # chord turned leading edge toward -normal (up)
        slipstream: true                # rotors' wakes over it (computed from the geometry)
        control: {channel: 0, chord_fraction: 0.25, range_deg: [-25, 25],
                  servo: {max_rate_deg_s: 300, time_constant_s: 0.02},
                  pwm: {center_us: 1500, us_per_rad: 1145.9}}

Section frame of a panel: c = chord axis (toward the leading edge), n = normal, s = n x c (span;
a wing has c = +x, n = +z, s = +y FRD). The section sees the air-relative velocity v (body
moving through the air, seed 002 v^a = v - v^w) in the (c, n) plane:
alpha = atan2(v.n, v.c) in (-pi, pi], q = rho |v_cn|^2 / 2 (the spanwise part is dropped:
cross-flow principle), and the coefficients of simbridge/aero/coefficients.py (notes §3.2
model A over +-180 deg) give lift along the perpendicular of v in that plane, drag along -v and
the pitching moment q S c C_m about s (seed 002 eq. 2 written per surface, F_j of §3).

A control surface is the trailing-edge flap of its panel, deflection delta (positive: trailing
edge toward +n, i.e. down on a wing: more lift, nose-down moment). Thin-airfoil flap theory with
the flap chord fraction E: theta_f = acos(2E - 1), effectiveness tau = 1 - (theta_f -
sin theta_f)/pi (the angle of attack shifts by tau delta), dC_m/d delta =
-sin(theta_f)(1 - cos(theta_f))/2. Servo: rate limit and first-order lag as the hinges' servos
(ServoSpec), PWM map pwm = center_us + us_per_rad delta (default: the servo's 1000..2000 us span
is the range's largest deflection), clamped to range_deg.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sitl.components.hinges import PwmMap, ServoSpec
from sitl.components.registry import MAX_CHANNEL, component
from sitl.components.source import Section


@dataclass(frozen=True)
class AeroModel:
    """Coefficients of a lifting surface over +-180 deg (simbridge.aero.coefficients)."""
    name: str
    aspect_ratio: float
    cl0: float                       # lift at alpha = 0 (camber)
    cl_alpha_per_rad: float          # 3-D lift slope at alpha = 0
    stall_rad: float                 # alpha_0 of the blend (notes §3.2)
    blend_m: float                   # sharpness M of the blend [1/rad]
    cd0: float                       # profile drag
    oswald: float                    # span efficiency e (induced drag C_L^2 / (pi e AR))
    cm0: float                       # pitching moment about the aerodynamic centre at alpha = 0
    cm_alpha_per_rad: float
    cd_flat_plate: float             # normal-flow drag at alpha = 90 deg (minus cd0)


@dataclass(frozen=True)
class ControlSurface:
    channel: int
    chord_fraction: float
    servo: ServoSpec
    pwm: PwmMap
    tau: float                       # flap effectiveness d(alpha_eff)/d(delta)
    cm_delta_per_rad: float          # thin-airfoil dC_m/d(delta) about the quarter chord


@dataclass(frozen=True)
class Surface:
    name: str
    model: AeroModel
    position_frd_m: tuple[float, float, float]
    span_m: float
    chord_m: float
    chord_axis_frd: tuple[float, float, float]
    normal_frd: tuple[float, float, float]
    incidence_rad: float
    slipstream: bool
    control: ControlSurface | None

    @property
    def area_m2(self) -> float:
        return self.span_m * self.chord_m

    @property
    def span_axis_frd(self) -> tuple[float, float, float]:
        return tuple(float(x) for x in np.cross(self.normal_frd, self.chord_axis_frd))


def default_lift_slope(aspect_ratio: float) -> float:
    """3-D lift slope 2 pi / (1 + 2 / AR) (notes §3.2, Helmbold's low-AR limit form)."""
    return 2.0 * math.pi / (1.0 + 2.0 / aspect_ratio)


def default_flat_plate_cd(aspect_ratio: float) -> float:
    """Normal-flow drag of a flat plate of aspect ratio AR: 2 / (1 + exp(-0.224 - 0.115 AR))
    (notes §3.2: gz AdvancedLiftDrag's fit to Ostowari & Naik's post-stall data); 1.40 at AR 5.45,
    1.55 at AR 8.5."""
    return 2.0 / (1.0 + math.exp(-0.224 - 0.115 * max(aspect_ratio, 1.0 / aspect_ratio)))


def flap_theory(chord_fraction: float) -> tuple[float, float]:
    """(tau, dC_m/d delta) of a plain trailing-edge flap of chord fraction E (thin airfoil)."""
    th = math.acos(2.0 * chord_fraction - 1.0)
    tau = 1.0 - (th - math.sin(th)) / math.pi
    return tau, -0.5 * math.sin(th) * (1.0 - math.cos(th))


@component("aero_models")
def parse_aero_models(top: Section, parsed: dict) -> dict[str, AeroModel]:
    out = {}
    for name, m in top.section("aero_models").items():
        ar = m.num("aspect_ratio", positive=True)
        out[name] = AeroModel(
            name=str(name), aspect_ratio=ar, cl0=m.num("cl0", 0.0),
            cl_alpha_per_rad=m.num("cl_alpha_per_rad", default_lift_slope(ar), positive=True),
            stall_rad=math.radians(m.num("stall_deg", 15.0, positive=True)),
            blend_m=m.num("blend_m", 30.0, positive=True),
            cd0=m.num("cd0", 0.02, nonneg=True), oswald=m.num("oswald", 0.85, positive=True),
            cm0=m.num("cm0", 0.0), cm_alpha_per_rad=m.num("cm_alpha_per_rad", 0.0),
            cd_flat_plate=m.num("cd_flat_plate", default_flat_plate_cd(ar), positive=True))
        if not out[name].stall_rad < math.pi / 2:
            raise m.error("stall_deg", "must be below 90")
        m.done()
    return out


def _control(c: Section) -> ControlSurface:
    lo, hi = c.vec("range_deg", 2, (-25.0, 25.0))
    if not lo < hi:
        raise c.error("range_deg", "must be [lo, hi] with lo < hi")
    sv = c.section("servo")
    servo = ServoSpec(max_rate_rad_s=math.radians(sv.num("max_rate_deg_s", 300.0, positive=True)),
                      time_constant_s=sv.num("time_constant_s", 0.02, positive=True),
                      range_rad=(math.radians(lo), math.radians(hi)))
    sv.done()
    pw = c.section("pwm")
    pwm = PwmMap(center_us=pw.num("center_us", 1500.0, positive=True),
                 us_per_rad=pw.num("us_per_rad", 500.0 / math.radians(max(abs(lo), abs(hi)))))
    if pwm.us_per_rad == 0.0:
        raise pw.error("us_per_rad", "must not be 0")
    pw.done()
    e = c.num("chord_fraction", 0.25, positive=True)
    if not e < 1.0:
        raise c.error("chord_fraction", "must be below 1")
    tau, cmd = flap_theory(e)
    out = ControlSurface(channel=c.integer("channel", lo=0, hi=MAX_CHANNEL), chord_fraction=e,
                         servo=servo, pwm=pwm, tau=tau, cm_delta_per_rad=cmd)
    c.done()
    return out


@component("surfaces")
def parse_surfaces(top: Section, parsed: dict) -> tuple[Surface, ...]:
    models: dict[str, AeroModel] = parsed.get("aero_models") or {}
    out = []
    for i, item in enumerate(top.seq("surfaces")):
        s = Section(item, f"surfaces[{i}]", top.file, top.line_of("surfaces"))
        name = s.text("name", f"surface{i + 1}")
        default_model = next(iter(models)) if len(models) == 1 else None
        model = s.text("model", default_model) if default_model else s.text("model")
        if model not in models:
            raise s.error("model", f"{model!r} is not in aero_models ({', '.join(models)})")
        c = np.asarray(s.unit3("chord_axis_frd", (1.0, 0.0, 0.0)))
        n = np.asarray(s.unit3("normal_frd", (0.0, 0.0, 1.0)))
        if abs(float(c @ n)) > 1e-6:
            raise s.error("normal_frd", "must be perpendicular to chord_axis_frd")
        ctl = s.raw("control", None)
        out.append(Surface(
            name=name, model=models[model], position_frd_m=s.vec("position_frd_m"),
            span_m=s.num("span_m", positive=True), chord_m=s.num("chord_m", positive=True),
            chord_axis_frd=tuple(float(x) for x in c), normal_frd=tuple(float(x) for x in n),
            incidence_rad=math.radians(s.num("incidence_deg", 0.0)),
            slipstream=s.boolean("slipstream", True),
            control=None if ctl is None else _control(s.section("control"))))
        s.done()
    taken = {r.channel for r in parsed.get("rotors") or ()} | {
        a.channel for h in parsed.get("hinges") or () for a in h.axes}
    clash = sorted({x.control.channel for x in out if x.control is not None} & taken)
    if clash:
        raise top.error("surfaces", f"control channels {clash} are rotor or hinge outputs "
                        f"(surfaces may share a channel among themselves: a Y lead)")
    names = [x.name for x in out]
    if len(set(names)) != len(names):
        raise top.error("surfaces", f"surface names must be distinct, got {names}")
    return tuple(out)


def control_surfaces(surfaces) -> tuple[Surface, ...]:
    """The surfaces with a control surface, in ascending channel (the "surfaces" JSON key)."""
    return tuple(sorted((s for s in surfaces if s.control is not None),
                        key=lambda s: s.control.channel))
