"""Contact materials by name, the rules that combine two of them into a contact pair, and
the normal damping that gives a pair its restitution exactly (METHOD.md section 9).

A material: Young's modulus E, Poisson ratio nu, density (the default for grains made
of it), restitution e (normal, of a collision of two grains of it), sliding friction
mu (Coulomb) and rolling friction mu_r (dimensionless: the rolling-resistance torque is
mu_r R* F_n, Zhou et al. 1999). Defaults below are handbook values; the limestone is
the one METHOD.md quotes from DualSPHysics' material table. A case overrides any of
them with `Material(...)` or `material("steel", restitution=0.8)`.

Pair rules (documented, the same as ProjectChrono's default composition):
  1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j                    (Hertz; Johnson 1985 4.22)
  1/G* = 2 (2 - nu_i)(1 + nu_i)/E_i + 2 (2 - nu_j)(1 + nu_j)/E_j (Mindlin 1949)
  e = min(e_i, e_j), mu = min(mu_i, mu_j), mu_r = min(mu_r,i, mu_r,j)
so a soft, lossy material sets the collision's restitution and the less rough surface
its friction.

Restitution, exactly. The normal force is elastic plus a damping proportional to the
overlap rate, clamped at zero (no attraction as the grains part):
  3D (Hertz): F_n = k delta^(3/2) + alpha sqrt(m* k) delta^(1/4) d(delta)/dt,
              k = 4/3 E* sqrt(R*)                                   (Tsuji et al. 1992)
  2D (line contact of two cylinders per unit length, a linear law):
              F_n = k delta + alpha sqrt(m* k) d(delta)/dt,  k = pi/4 E*  (Johnson 1985 5.4)
In units of the impact velocity both reduce to x'' = -x^p - alpha x^q x' (p = 3/2,
q = 1/4 or p = 1, q = 0) with x(0) = 0, x'(0) = 1: the restitution depends on alpha
alone, for every impact velocity, mass and stiffness (Tsuji et al. 1992; for the linear
law with the clamp, Schwager & Poeschel 2007). `damping_for(e, law)` integrates that
equation (RK4, 2000 steps per contact) and inverts e(alpha) by bisection, so a pair
restitutes at e to ~1e-4 rather than through an approximate closed form. The same
integration gives the dimensionless contact time tau(alpha): t_c = tau T with
T = (m*/k)^(2/5) v^(-1/5) (3D) or sqrt(m*/k) (2D).
"""
import math
from dataclasses import dataclass, replace
from functools import lru_cache

from ..geometry import SceneError


@dataclass(frozen=True)
class Material:
    name: str
    young: float            # Pa
    poisson: float
    density: float          # kg/m^3
    restitution: float
    friction: float         # sliding, Coulomb
    rolling_friction: float = 0.0

    def validate(self):
        where = f"material '{self.name}'"
        if not (self.young > 0 and math.isfinite(self.young)):
            raise SceneError(f"{where} young={self.young}: Young's modulus must be > 0 (Pa), "
                             f"e.g. 8e9 for limestone")
        if not -1.0 < self.poisson < 0.5:
            raise SceneError(f"{where} poisson={self.poisson}: must be in (-1, 0.5), e.g. 0.3")
        if not self.density > 0:
            raise SceneError(f"{where} density={self.density}: must be > 0 (kg/m^3)")
        if not 0.0 < self.restitution <= 1.0:
            raise SceneError(f"{where} restitution={self.restitution}: must be in (0, 1] "
                             f"(1 elastic; 0.45 for limestone)")
        if not self.friction >= 0 or not self.rolling_friction >= 0:
            raise SceneError(f"{where}: friction={self.friction} and rolling_friction="
                             f"{self.rolling_friction} must be >= 0")
        return self


MATERIALS = {
    m.name: m for m in (
        Material("limestone", 8.0e9, 0.35, 2700.0, 0.45, 0.35, 0.0),
        Material("granite", 5.0e10, 0.25, 2700.0, 0.5, 0.5, 0.0),
        Material("steel", 2.0e11, 0.30, 7850.0, 0.8, 0.3, 0.0),
        Material("glass", 6.3e10, 0.22, 2500.0, 0.9, 0.2, 0.0),
        Material("pvc", 3.0e9, 0.40, 1380.0, 0.6, 0.35, 0.0),
    )
}
DEFAULT_MATERIAL = "limestone"


def material(spec, **overrides):
    """A Material from a name in MATERIALS or a Material, with fields overridden, e.g.
    material('limestone', friction=0.6)."""
    if isinstance(spec, Material):
        base = spec
    elif isinstance(spec, str):
        if spec not in MATERIALS:
            raise SceneError(f"material {spec!r} is not known; choose one of "
                             f"{sorted(MATERIALS)} or give sphdem.bodies.materials.Material(...)")
        base = MATERIALS[spec]
    else:
        raise SceneError(f"material={spec!r}: give a name ({sorted(MATERIALS)}) or a Material")
    return replace(base, **overrides).validate() if overrides else base.validate()


def effective_moduli(a, b):
    """(E*, G*) of the pair (Pa)."""
    estar = 1.0 / ((1 - a.poisson ** 2) / a.young + (1 - b.poisson ** 2) / b.young)
    gstar = 1.0 / (2 * (2 - a.poisson) * (1 + a.poisson) / a.young
                   + 2 * (2 - b.poisson) * (1 + b.poisson) / b.young)
    return estar, gstar


def pair_properties(a, b, dim):
    """Everything the contact kernel needs for the pair (a, b)."""
    estar, gstar = effective_moduli(a, b)
    e = min(a.restitution, b.restitution)
    law = "hertz" if dim == 3 else "linear"
    alpha = damping_for(e, law)
    beta = math.log(e) / math.sqrt(math.log(e) ** 2 + math.pi ** 2) if e < 1 else 0.0
    return {"estar": estar, "gstar": gstar, "restitution": e, "alpha": alpha,
            # tangential damping 2 sqrt(5/6) |beta| sqrt(m* k_t) (Tsuji et al. 1992 form,
            # as LIGGGHTS' Hertz-Mindlin); beta of the normal restitution
            "tangential_damping": 2.0 * math.sqrt(5.0 / 6.0) * abs(beta),
            "friction": min(a.friction, b.friction),
            "rolling_friction": min(a.rolling_friction, b.rolling_friction)}


def _impact(alpha, law, steps=2000):
    """(restitution, dimensionless contact time) of x'' = -x^p - alpha x^q x', x(0)=0,
    x'(0)=1, with the force clamped at zero, by RK4."""
    p, q = (1.5, 0.25) if law == "hertz" else (1.0, 0.0)

    def acc(x, v):
        if x <= 0.0:
            return 0.0
        return min(-(x ** p) - alpha * (x ** q) * v, 0.0)

    # elastic contact time is 3.2145 (Hertz) or pi (linear): step on that scale
    h = (3.3 if law == "hertz" else math.pi) / steps
    x, v, t = 0.0, 1.0, 0.0
    for _ in range(50 * steps):
        k1x, k1v = v, acc(x, v)
        k2x, k2v = v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v)
        k3x, k3v = v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v)
        k4x, k4v = v + h * k3v, acc(x + h * k3x, v + h * k3v)
        xn = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        vn = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if xn <= 0.0 or (vn < 0 and acc(xn, vn) == 0.0 and xn > 0):
            # contact ends where the overlap closes or the (clamped) force vanishes
            frac = x / (x - xn) if xn <= 0.0 else 1.0
            return -(v + frac * (vn - v)), t + frac * h
        x, v, t = xn, vn, t + h
    raise RuntimeError("restitution integration did not end")


@lru_cache(maxsize=64)
def damping_for(e, law):
    """alpha giving restitution e for the law ('hertz' or 'linear')."""
    if e >= 1.0:
        return 0.0
    lo, hi = 0.0, 1.0
    while _impact(hi, law)[0] > e:
        hi *= 2.0
        if hi > 1e3:
            raise SceneError(f"restitution {e} is too low to reach with a viscous damping")
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if _impact(mid, law)[0] > e:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@lru_cache(maxsize=64)
def contact_time_factor(alpha, law):
    """tau: contact time in units of T (module docstring)."""
    return _impact(alpha, law)[1]


def contact_time(pair, mstar, rstar, speed, dim):
    """Duration of a collision at normal `speed` for effective mass and radius."""
    law = "hertz" if dim == 3 else "linear"
    tau = contact_time_factor(pair["alpha"], law)
    if law == "hertz":
        k = 4.0 / 3.0 * pair["estar"] * math.sqrt(rstar)
        return tau * (mstar / k) ** 0.4 * max(speed, 1e-12) ** -0.2
    k = math.pi / 4.0 * pair["estar"]
    return tau * math.sqrt(mstar / k)
