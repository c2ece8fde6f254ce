"""A grain hitting a wall or another grain, dry (no fluid, no gravity): restitution and
contact time against the contact law's references.

A sphere (3D) or a disk (2D) of radius `radius` made of `material` meets a plane wall
(`partner=wall`) or an identical grain coming the other way (`partner=grain`) at the
normal speed `speed`, and at `angle` degrees from the normal (oblique impact: the
tangential speed is speed tan(angle)). The run resolves the contact with a fixed step of
a seventh of the contact time step and samples the grains at every step.

Figures (summary.json):
  restitution: the relative normal speed after / before, against the material's e
    (exact by construction of the damping, bodies/materials.py);
  contact_time: how long the normal force is non-zero, against the contact law's own
    (damped) duration tau(alpha) T and against Hertz's elastic one,
    2.868 (m*^2 / (R* E*^2 v))^(1/5) (Johnson 1985 eq. 11.24; 3D);
  for an oblique impact, the tangential speed lost and the spin gained against the
    sliding (Coulomb) prediction mu (1 + e) v_n and 5/2 of that / r, when
    tan(angle) > 7/2 mu (1 + e) (sliding throughout; Maw et al. 1976), and the angular
    momentum about the contact point, conserved in every regime.

    sphdem run cases/grain_impact.py --out runs/impact --set dim=3 --set partner=wall
"""
import math

import numpy as np

from sphdem import Scene
from sphdem.bodies.materials import contact_time, material, pair_properties
from sphdem.bodies.shapes import Disk, Sphere
from sphdem.geometry import Plane

PARAMS = {
    "dim": (3, "2 (disks in x-z) or 3 (spheres)"),
    "partner": ("wall", "'wall' (a plane) or 'grain' (an identical grain head on)"),
    "material": ("limestone", "a material name (sphdem.bodies.materials.MATERIALS)"),
    "radius": (0.05, "grain radius (m)"),
    "speed": (1.0, "normal impact speed of each grain (m/s)"),
    "angle": (0.0, "impact angle from the normal (degrees); wall partner only"),
    "n_radius": (5, "particles across the radius (only for the grain's SPH surface)"),
}
CASE_NAME = "grain_impact"


def _reference(p):
    mat = material(p["material"])
    dim, r = p["dim"], p["radius"]
    shape = Disk(r) if dim == 2 else Sphere(r)
    mass = shape.mass_properties(mat.density)[0]
    wall = p["partner"] == "wall"
    mstar, rstar = (mass, r) if wall else (0.5 * mass, 0.5 * r)
    v_rel = p["speed"] * (1.0 if wall else 2.0)
    pair = pair_properties(mat, mat, dim)
    return mat, shape, mass, mstar, rstar, v_rel, pair, contact_time(pair, mstar, rstar, v_rel, dim)


def build(p):
    if p["partner"] not in ("wall", "grain"):
        raise ValueError(f"partner={p['partner']!r}: 'wall' or 'grain'")
    if p["partner"] == "grain" and p["angle"] != 0:
        raise ValueError("angle: oblique impacts are set up against the wall (partner=wall)")
    mat, shape, mass, mstar, rstar, v_rel, pair, t_c = _reference(p)
    r, v = p["radius"], p["speed"]
    s = Scene(dim=p["dim"], dp=r / p["n_radius"], gravity=(0.0, 0.0, 0.0))
    s.default_material = p["material"]
    vt = v * math.tan(math.radians(p["angle"]))
    gap = 1e-4 * r
    if p["partner"] == "wall":
        s.add_wall(Plane((0, 0, 0), (0, 0, 1), (-4 * r, -2 * r, -r), (4 * r, 2 * r, 0)),
                   name="floor")
        s.add_grain(shape, material=p["material"], position=(0, 0, r + gap),
                    velocity=(vt, 0, -v), name="a")
    else:
        s.add_grain(shape, material=p["material"], position=(0, 0, -(r + gap)),
                    velocity=(0, 0, v), name="a")
        s.add_grain(shape, material=p["material"], position=(0, 0, r + gap),
                    velocity=(0, 0, -v), name="b")
    s.domain = ((-6 * r, -3 * r, -4 * r), (6 * r + 6 * vt * t_c, 3 * r, 4 * r))
    s.velocity_scale = v_rel
    s.contact_impact_speed = v_rel
    # the step resolves the contact: a seventh of the contact time step, sampled each step
    s.dt_fixed = t_c / (7 * s.contact_steps)
    s.t_end = 2.0 * t_c + 4.0 * gap / v
    s.output_interval = s.t_end / 2
    s.probe_interval = s.dt_fixed
    return s


def evaluate(run):
    p = run.case_params
    mat, shape, mass, mstar, rstar, v_rel, pair, t_c = _reference(p)
    a = run.grains["a"]
    t = a["time"]
    pressed = np.flatnonzero(a["contact_normal_force"][:, 0] > 0)
    # from midway between the last sample before and the first in contact to midway
    # between the last in contact and the first after (robust to skipped samples)
    first, last = pressed[0], pressed[-1]
    start = 0.5 * (t[first - 1] + t[first]) if first > 0 else t[first]
    end = 0.5 * (t[last] + t[last + 1]) if last + 1 < t.size else t[last]
    dt = float(np.diff(t).max())
    measured_tc = float(end - start)
    vz = a["vel"][:, 2] - (run.grains["b"]["vel"][:, 2] if p["partner"] == "grain" else 0.0)
    e = float(abs(vz[-1]) / v_rel)
    out = {"restitution": e, "restitution_reference": mat.restitution,
           "restitution_rel_error": e / mat.restitution - 1.0,
           "contact_time": measured_tc, "contact_time_reference": t_c,
           "contact_time_rel_error": measured_tc / t_c - 1.0,
           "contact_time_resolution": dt / t_c, "samples": int(t.size)}
    if p["dim"] == 3:
        hertz = 2.868 * (mstar ** 2 / (rstar * pair["estar"] ** 2 * v_rel)) ** 0.2
        out.update({"hertz_elastic_contact_time": hertz,
                    "contact_time_over_hertz_elastic": measured_tc / hertz})
    if p["angle"]:
        r, vn = p["radius"], p["speed"]
        vt = vn * math.tan(math.radians(p["angle"]))
        inertia = float(run.stepper.state.bodies["inertia"][run.stepper.bodies.moving[0]][1, 1])
        w = a["omega"][-1, 1]
        slide = math.tan(math.radians(p["angle"])) > 3.5 * mat.friction * (1 + mat.restitution)
        lost = vt - a["vel"][-1, 0]
        out.update({
            "regime": "sliding" if slide else "sticking",
            "tangential_speed_lost": float(lost),
            "angular_momentum_about_contact_rel_change":
                float((inertia * w + mass * r * a["vel"][-1, 0]) / (mass * r * vt) - 1.0)})
        if slide:
            coulomb = mat.friction * (1 + mat.restitution) * vn
            out.update({"coulomb_tangential_loss": coulomb,
                        "tangential_loss_rel_error": float(lost / coulomb - 1.0),
                        "spin_rel_error": float(w * r / (2.5 * coulomb) - 1.0)})
    return out
