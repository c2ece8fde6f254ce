"""The model registry: every choice a scene makes by name, with its default, what it
does and where it comes from. Scene validation, the CLI and the docs all read this one
table, so they cannot drift apart."""
from dataclasses import dataclass

from .geometry import SceneError


@dataclass(frozen=True)
class Model:
    name: str
    summary: str
    reference: str


REGISTRY = {
    "viscosity": {
        "laminar": Model("laminar", "Lo & Shao / Morris viscous operator with kinematic nu",
                         "Morris et al. 1997 JCP 136:214; Lo & Shao 2002 Appl. Ocean Res. 24:275"),
        "artificial": Model("artificial", "Monaghan artificial viscosity only (alpha)",
                            "Monaghan 1992 ARAA 30:543"),
        "laminar+artificial": Model("laminar+artificial", "both terms added",
                                    "Morris et al. 1997; Monaghan 1992"),
        "laminar_renormalised": Model("laminar_renormalised", "laminar term scaled per "
                                      "particle by dim / div r: exact for quadratic fields "
                                      "on a lattice (the trace of the second-derivative "
                                      "correction); plain where the support is truncated",
                                      "Morris et al. 1997; Fatehi & Manzari 2011 "
                                      "Comput. Math. Appl. 61:482"),
    },
    "diffusion": {
        "fourtakas": Model("fourtakas", "density diffusion minus its hydrostatic part "
                           "(full gravity vector)", "Fourtakas et al. 2019 Comput. Fluids 190:346"),
        "fourtakas_local": Model("fourtakas_local", "density diffusion minus its "
                                 "hydrostatic part at the pair's own pressure level "
                                 "(rho0 g.r / c^2, c the Tait sound speed at the pair's mean "
                                 "pressure)", "Fourtakas et al. 2019 Comput. Fluids 190:346"),
        "molteni": Model("molteni", "density diffusion of the total density difference",
                         "Molteni & Colagrossi 2009 CPC 180:861"),
        "none": Model("none", "no density diffusion", "-"),
    },
    "shifting": {
        "lind": Model("lind", "Fickian shifting dr = -A h^2/2 grad C, surface particles "
                      "left unshifted", "Lind et al. 2012 JCP 231:1499"),
        "skillen": Model("skillen", "time-consistent shifting dr = -A h |u| dt grad C "
                         "(A = 2), surface particles left unshifted",
                         "Skillen et al. 2013 CMAME 265:163"),
        "none": Model("none", "no shifting", "-"),
    },
    "shifting_surface": {
        "surface": Model("surface", "particles on the free surface (div r < 1.5 in 2D, "
                         "2.75 in 3D) are not shifted; the layer beneath is, towards the "
                         "surface", "Lind et al. 2012 JCP 231:1499"),
        "truncated": Model("truncated", "every particle whose support the free surface "
                           "truncates (div r < 0.95 dim) is not shifted: shifting acts only "
                           "where the support is complete (a lattice under a free surface "
                           "stays at rest)", "sphdem (the surge on a belt, issue 10)"),
        "band": Model("band", "surface particles and every particle whose support holds "
                      "one (closer than 2h) are not shifted: the near-surface band of "
                      "Sun et al. (2017), left unshifted rather than projected. On the "
                      "belt surge this does not stop the front's creep; counting the shift "
                      "in the density does (shifting_continuity)",
                      "Sun et al. 2017 CMAME 315:25"),
    },
    "shifting_continuity": {
        "none": Model("none", "a shift moves particles and leaves their density: the fluid's "
                      "volume sum m / rho no longer follows the particles' spacing, and a "
                      "steady flow that is shifted for long gains volume", "-"),
        "divergence": Model("divergence", "the shift counts in the continuity equation: "
                            "rho_i *= 1 - div(dr)_i, so the density follows the particles' "
                            "spacing and crowding raises pressure instead of adding volume",
                            "Sun et al. 2019 CMAME 348:912 (their -rho div du term)"),
        "divergence_taylor": Model("divergence_taylor", "as divergence, and the velocity is "
                                   "carried to the shifted position, u_i += dr_i . grad u_i, "
                                   "so a shift across a shear layer moves no momentum",
                                   "Sun et al. 2019; Lind et al. 2012 JCP 231:1499"),
    },
    "integrator": {
        "symplectic": Model("symplectic", "symplectic position Verlet, two force evaluations "
                            "per step (the paper's scheme)",
                            "Leimkuhler et al. 1996; Dominguez et al. 2022 CPM 9:867"),
        "verlet": Model("verlet", "Verlet with an Euler step every verlet_euler_every steps, "
                        "one force evaluation per step",
                        "Verlet 1967 Phys. Rev. 159:98; Monaghan 1992 ARAA 30:543"),
    },
    "mdbc_refit": {
        "step": Model("step", "the mDBC ghost-node fit (wall density, ghost velocity) once "
                      "per step, at its first force evaluation; the symplectic corrector "
                      "extrapolates each particle's fit over its half step (at the rate "
                      "between its last two fits) with the walls' and grains' surface "
                      "velocity of its own stage: half the mDBC cost (DualSPHysics skips "
                      "the corrector's fit too, MdbcCorrector = 0, without extrapolating)",
                      "English et al. 2022; Dominguez et al. 2022 CPM 9:867"),
        "stage": Model("stage", "the mDBC fit at every force evaluation (both symplectic "
                       "stages)", "English et al. 2022"),
    },
    "wall": {
        "dbc": Model("dbc", "dynamic boundary: wall density from continuity",
                     "Crespo et al. 2007 CMC 5:173"),
        "mdbc": Model("mdbc", "modified DBC: density and velocity from mirrored ghost nodes",
                      "English et al. 2022 Comp. Part. Mech. 9:1"),
    },
    "grain_layout": {
        "layered": Model("layered", "disks and spheres: boundary particles in rings (shells) "
                         "along the surface, each with its exact share of the layer's area; "
                         "other shapes: the lattice", "sphdem.bodies.shapes"),
        "lattice": Model("lattice", "boundary particles on the (i + 1/2) dp lattice inside "
                         "the shape (the hole they tile is N dp^2, not the shape's area: "
                         "+3.4 % buoyancy on a disk of 4 or 8 dp radius)",
                         "sphdem.bodies.shapes"),
    },
    "grain_pressure": {
        "fluid_pairs": Model("fluid_pairs", "the pressure force on a grain is the sum of its "
                             "fluid pairs' reactions: exactly opposite to what it exerts on "
                             "the fluid, but lost where a gap to a wall or another grain is "
                             "under ~2h (no fluid there to push): a disk touching the bed "
                             "feels -1.24 x its buoyancy",
                             "Monaghan 1992 ARAA 30:543; METHOD.md section 8"),
        "solid_pairs": Model("solid_pairs", "as fluid_pairs, and a grain's particles exchange "
                             "pressure with other bodies' particles in reach (walls, grains) "
                             "in the same symmetric pair form, each with its mDBC pressure: "
                             "they stand in for the fluid a gap under 2h cannot hold; action "
                             "and reaction stay exact",
                             "Monaghan 1992; English et al. 2022 CPM 9:1; sphdem"),
    },
    "grain_lubrication": {
        "none": Model("none", "no correction: the squeeze force between grains (and with "
                      "walls) is what the SPH fluid resolves, which saturates below ~1 dp "
                      "(validation/lubrication.py)", "-"),
        "squeeze": Model("squeeze", "the leading lubrication term the unresolved gap "
                         "misses, added along the normal of disks and spheres within "
                         "scene.lubrication_cutoff of each other or of a wall (default "
                         "1 dp in 2D; in 3D 0.5 dp between grains, 1 dp from a wall): 2D "
                         "3 sqrt(2) pi mu a*^1.5 (g^-1.5 - g_c^-1.5) v_n, 3D "
                         "6 pi mu a*^2 (1/g - 1/g_c) v_n, g clipped at "
                         "scene.lubrication_min_gap a* (0.01), the coefficient capped at "
                         "0.25 m* / dt_contact (stable sub-steps)",
                         "Reynolds lubrication (2D: sphdem contact.py); Brenner 1961; "
                         "Ball & Melrose 1995 Adv. Colloid Interface Sci. 59:19 (the "
                         "cut-off correction)"),
    },
    "motion": {
        "free": Model("free", "rigid grain moved by the fluid's force and torque and gravity "
                      "(Newton-Euler with quaternions)", "METHOD.md section 8"),
        "fixed": Model("fixed", "rigid grain held in place (an obstacle; its fluid force "
                       "and torque are still recorded)", "-"),
        "prescribed": Model("prescribed", "rigid grain following the given velocity and "
                            "angular velocity (3-vectors or callables of t): a paddle, a gate",
                            "-"),
    },
    "contacts": {
        "hertz_mindlin": Model("hertz_mindlin", "soft-sphere DEM: Hertz normal force (line "
                               "contact in 2D) with the damping that gives the material's "
                               "restitution, Mindlin tangential spring with history, Coulomb "
                               "friction; sub-cycled inside the SPH stage",
                               "Hertz 1882; Mindlin 1949; Tsuji et al. 1992 Powder Technol. "
                               "71:239; Cundall & Strack 1979"),
        "none": Model("none", "grains pass through each other and walls (the fluid alone "
                      "keeps them apart)", "-"),
    },
    "rolling_resistance": {
        "none": Model("none", "no rolling resistance", "-"),
        "constant_torque": Model("constant_torque", "M_r = -mu_r R* F_n w/|w|, never "
                                 "reversing the relative rotation w within a step",
                                 "Zhou et al. 1999 Physica A 269:536; Ai et al. 2011 "
                                 "Powder Technol. 206:269"),
        "elastic_plastic": Model("elastic_plastic", "a rolling spring k_r = 2.25 k_n mu_r^2 "
                                 "R*^2 capped at mu_r R* F_n, damped while it holds: holds a "
                                 "grain at rest under a torque below the cap",
                                 "Ai et al. 2011 Powder Technol. 206:269 (model C); "
                                 "Iwashita & Oda 1998 J. Eng. Mech. 124:285"),
    },
    "slip": {
        "noslip": Model("noslip", "v_b = 2 v_wall - v_ghost in the viscous term (mDBC)",
                        "English et al. 2022"),
        "noslip_quadratic": Model("noslip_quadratic", "v_b = the quadratic along the wall "
                                  "normal through v_wall at the surface with the ghost's "
                                  "fitted value and gradient (no curvature kink at the wall)",
                                  "English et al. 2022 (ghost fit); sphdem walls/mdbc.py"),
        "freeslip": Model("freeslip", "wall exerts no shear: ghost tangential velocity",
                          "English et al. 2022"),
    },
}

DEFAULTS = {"viscosity": "laminar", "diffusion": "fourtakas", "shifting": "none",
            "shifting_surface": "surface", "shifting_continuity": "none",
            "integrator": "symplectic", "mdbc_refit": "step",
            "wall": "mdbc", "slip": "noslip", "motion": "free", "contacts": "hertz_mindlin",
            "rolling_resistance": "none", "grain_layout": "layered",
            "grain_pressure": "fluid_pairs", "grain_lubrication": "none"}


def check(category, name, where=None):
    known = REGISTRY[category]
    if name not in known:
        label = where or category
        raise SceneError(f"{label}={name!r} is not a known {category} model; choose one of "
                         f"{sorted(known)}")
    return known[name]


def describe():
    lines = []
    for cat, models in REGISTRY.items():
        lines.append(f"{cat} (default {DEFAULTS[cat]!r}):")
        for m in models.values():
            lines.append(f"  {m.name:20s} {m.summary} [{m.reference}]")
    return "\n".join(lines)
