"""2D free grain in simple shear: a neutrally buoyant disk (or ellipse) at the centre of a
plane Couette flow between two belts sliding at -V/2 and +V/2 (periodic in x), so the
shear rate is G = V / H and the fluid at the centre is at rest.

References (low particle Reynolds number Re = G a^2 / nu, a the disk radius or the
ellipse's semi-major axis):
* disk: a torque-free cylinder spins at the fluid's rotation rate, omega = G / 2
  (Stokes flow, unbounded; the belts confine it: at 2a/H = 0.25, the default, it spins
  1.7 % slower than at 2a/H = 0.125, and from there to 0.0625 it changes by 0.06 %
  (measured here, a/dp = 5), so compare H_over_a=16 with G/2);
* ellipse of aspect r = a/c: Jeffery (1922) orbit, period T = 2 pi (r + 1/r) / G
  (a 2D ellipse in Stokes flow: the same formula, Jeffery 1922 / Zettner & Yoda 2001).
summary.json: `omega_ratio` (mean spin over the last `average` fraction of the run / (G/2))
and `omega_rel_error`; for the ellipse `jeffery_period` (measured from the orientation's
half-turns), `jeffery_period_reference` and `jeffery_rel_error`.

The fluid starts with the linear shear profile, so only the disturbance around the grain
has to develop (about a^2 / nu).
"""
import math

import numpy as np

from sphdem import Box, Fluid, Plane, Scene, SceneError
from sphdem.bodies import shapes

PARAMS = {
    "n_radius": (5, "particles across the disk radius (a / dp)"),
    "a": (1e-3, "disk radius, or the ellipse's semi-major axis (m)"),
    "Re": (0.25, "particle Reynolds number G a^2 / nu"),
    "nu": (1e-6, "kinematic viscosity (m^2/s)"),
    "H_over_a": (8.0, "gap between the belts / a"),
    "L_over_H": (1.0, "periodic length / gap"),
    "shape": ("disk", "disk or ellipse"),
    "aspect": (2.0, "ellipse aspect ratio r = a / c"),
    "t_visc": (10.0, "end time in units of a^2 / nu (0: two Jeffery periods for the ellipse)"),
    "average": (0.3, "fraction of the run at its end over which the spin is averaged"),
    "viscosity": ("laminar", "viscosity model"),
    "shifting": ("lind", "shifting model (without it the sheared particle lattice "
                          "disorders: the disk's spin falls 6 % between t = 9 and 20 a^2/nu)"),
    "frames": (10, "number of output frames"),
}
CASE_NAME = "disk_in_shear_2d"


def shear_rate(p):
    return p["Re"] * p["nu"] / p["a"] ** 2


def jeffery_period(p):
    r = p["aspect"]
    return 2.0 * math.pi * (r + 1.0 / r) / shear_rate(p)


def build(p):
    a, nu = p["a"], p["nu"]
    dp = a / p["n_radius"]
    H = round(p["H_over_a"] * a / dp) * dp
    L = round(p["L_over_H"] * H / dp) * dp
    G = shear_rate(p)
    V = G * H
    s = Scene(dim=2, dp=dp, gravity=(0, 0, 0), fluid=Fluid(rho0=1000.0, nu=nu))
    s.set_periodic("x", 0.0, L)
    s.add_fluid(Box((0, 0, 0), (L, 0, H)),
                velocity=lambda x: np.stack([G * (x[:, 2] - 0.5 * H), 0 * x[:, 0], 0 * x[:, 0]], 1))
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0, 0, 0), (L, 0, 0)), name="bottom",
               surface_velocity=(-0.5 * V, 0, 0))
    s.add_wall(Plane((0, 0, H), (0, 0, -1), (0, 0, H), (L, 0, H)), name="top",
               surface_velocity=(0.5 * V, 0, 0))
    if p["shape"] == "disk":
        shape = shapes.Disk(a)
    elif p["shape"] == "ellipse":
        shape = shapes.Ellipse(a, a / p["aspect"])
    else:
        raise SceneError(f"shape={p['shape']!r}: use 'disk' or 'ellipse'")
    # starts at rest: its spin must come from the fluid's torque
    s.add_grain(shape, density=1000.0, position=(0.5 * L, 0, 0.5 * H), name="grain")
    s.viscosity = p["viscosity"]
    s.shifting = p["shifting"]
    s.length_scale = a
    t_visc = p["t_visc"] or (2.2 * jeffery_period(p) * nu / a ** 2)
    s.t_end = t_visc * a * a / nu
    s.output_interval = s.t_end / p["frames"]
    s.probe_interval = s.t_end / 400
    return s


def orientation_angle(quat):
    """Rotation angle about y of 2D orientations (w, 0, sin/2, 0), unwrapped."""
    return np.unwrap(2.0 * np.arctan2(quat[:, 2], quat[:, 0]))


def evaluate(run):
    p = run.case_params
    g = run.grains["grain"]
    t, omega = g["time"], g["omega"][:, 1]
    G = shear_rate(p)
    out = {"shear_rate": G, "reynolds": p["Re"], "confinement_2a_over_H": 2.0 / p["H_over_a"]}
    late = t >= t[-1] * (1.0 - p["average"])
    out["omega_mean"] = float(omega[late].mean())
    out["omega_ratio"] = out["omega_mean"] / (0.5 * G)
    out["omega_rel_error"] = abs(out["omega_ratio"] - 1.0)
    out["drift"] = float(np.linalg.norm(g["centre"][-1] - g["centre"][0]) / (p["a"] / p["n_radius"]))
    if p["shape"] == "ellipse":
        angle = orientation_angle(g["quat"])
        # the orbit's half-period: the time the orientation takes to turn by pi
        turns = np.floor(angle / math.pi)
        crossings = t[1:][np.diff(turns) != 0]
        ref = jeffery_period(p)
        out["jeffery_period_reference"] = ref
        if crossings.size >= 2:
            half = float(np.diff(crossings).mean())
            out["jeffery_period"] = 2.0 * half
            out["jeffery_rel_error"] = abs(2.0 * half - ref) / ref
        else:
            # under two crossings: the mean rate over the run (T = 2 pi / mean rate)
            rate = (angle[-1] - angle[0]) / (t[-1] - t[0])
            out["jeffery_period"] = 2.0 * math.pi / rate if rate else math.inf
            out["jeffery_rel_error"] = abs(out["jeffery_period"] - ref) / ref
    return out
