"""Plot an airframe's surface coefficients over +-180 deg angle of attack (simbridge.aero.
coefficients): C_L, C_D, C_m of every aero model, with the flap at 0 and +-20 deg for the first
model that carries a control surface.

    python -m simbridge.aero.plot [--airframe tiltrotor] [--out docs/img/aero_coefficients.png]
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from sitl.airframe import load_airframe
from simbridge.aero.coefficients import SurfaceCoefficients


def curves(model, delta=0.0, tau=0.0, cm_delta=0.0, n=3601):
    a = np.linspace(-math.pi, math.pi, n)
    cf = SurfaceCoefficients(model)
    c = np.array([cf(x, delta, tau, cm_delta) for x in a])
    return np.degrees(a), c


def plot(airframe: str, out: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    af = load_airframe(airframe)
    models = af.component("aero_models") or {}
    flapped = next((s for s in af.component("surfaces") or () if s.control is not None), None)
    fig, axes = plt.subplots(3, 1, figsize=(9, 10), sharex=True)
    for name, m in models.items():
        a, c = curves(m)
        for k, ax in enumerate(axes):
            ax.plot(a, c[:, k], label=f"{name} (AR {m.aspect_ratio:g})")
    if flapped is not None:
        ctl = flapped.control
        for d in (-20.0, 20.0):
            a, c = curves(flapped.model, math.radians(d), ctl.tau, ctl.cm_delta_per_rad)
            for k, ax in enumerate(axes):
                ax.plot(a, c[:, k], "--", lw=0.9,
                        label=f"{flapped.model.name}, {flapped.name} flap {d:+.0f} deg")
    for ax, lab in zip(axes, ("C_L", "C_D", "C_m (quarter chord)")):
        ax.set_ylabel(lab)
        ax.grid(True, alpha=0.4)
        ax.axhline(0.0, color="k", lw=0.5)
        for x in (-90, 90):
            ax.axvline(x, color="k", lw=0.4, ls=":")
    axes[0].legend(fontsize=8, loc="upper left")
    axes[-1].set_xlabel("angle of attack [deg]")
    axes[-1].set_xticks(range(-180, 181, 30))
    fig.suptitle(f"{af.name}: surface coefficients over +-180 deg "
                 "(attached flow blended into a flat plate, notes §3.2 model A)")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m simbridge.aero.plot", description=__doc__.split("\n")[0])
    p.add_argument("--airframe", default="tiltrotor")
    p.add_argument("--out", type=Path, default=Path("docs/img/aero_coefficients.png"))
    a = p.parse_args(argv)
    print(plot(a.airframe, a.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
