"""What a user declares: the Scene (resolution, gravity, material, fluid regions, walls,
periodicity, models, time control, probes) and its validation. Plain Python, no numba.

All vectors are 3-vectors (x, y, z); 2D scenes live in the x-z plane and ignore y.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from . import models
from .geometry import SceneError, Shape

AXES = {"x": 0, "y": 1, "z": 2}


@dataclass
class Fluid:
    """Newtonian fluid. c0=None chooses the sound speed from the scene (Morris et al.
    1997 criteria, METHOD.md section 2)."""
    rho0: float = 1000.0
    nu: float = 1e-6          # kinematic viscosity, m^2/s
    gamma: float = 7.0
    c0: float | None = None   # m/s

    def validate(self):
        if not self.rho0 > 0:
            raise SceneError(f"fluid rho0={self.rho0}: the reference density must be > 0")
        if not self.nu >= 0:
            raise SceneError(f"fluid nu={self.nu}: the kinematic viscosity must be >= 0")
        if not self.gamma >= 1:
            raise SceneError(f"fluid gamma={self.gamma}: the Tait exponent must be >= 1 (7 for water)")
        if self.c0 is not None and not self.c0 > 0:
            raise SceneError(f"fluid c0={self.c0}: must be > 0, or None to choose it from the scene")


@dataclass
class FluidRegion:
    shape: Shape
    velocity: tuple = (0.0, 0.0, 0.0)


@dataclass
class Wall:
    shape: Shape
    name: str
    model: str = "mdbc"
    slip: str = "noslip"
    velocity: object = None   # None, a 3-vector, or a callable t -> 3-vector: the wall moves
    layers: int | None = None  # None: enough layers to cover the kernel support 2h
    # None, a 3-vector or a callable t -> 3-vector: the wall's surface slides tangentially
    # at this velocity while its particles stay in place (conveyor belt, lid)
    surface_velocity: object = None
    material: object = None   # contact material (name or Material); None: scene.default_material

    def velocity_at(self, t):
        return _vector_at(self.velocity, t)

    def surface_velocity_at(self, t):
        return _vector_at(self.surface_velocity, t)


def _vector_at(v, t):
    if v is None:
        return np.zeros(3)
    if callable(v):
        return np.asarray(v(t), float)
    return np.asarray(v, float)


@dataclass
class Grain:
    """A rigid body in the fluid (METHOD.md section 8): `shape` from bodies/shapes.py in
    its body frame, placed with its centre of mass at `position` and rotated by
    `orientation` (2D: an angle in radians about y; a quaternion (w, x, y, z) in 2D or
    3D)."""
    shape: object
    name: str
    density: float | None
    position: tuple
    orientation: object
    velocity: object          # 3-vector; with motion 'prescribed' also a callable t -> 3-vector
    angular_velocity: object  # 3-vector (2D: about y, (0, w, 0)); likewise
    motion: str = "free"
    model: str = "mdbc"
    slip: str = "noslip"
    material: object = None   # contact material (name or Material); None: scene.default_material
    rotation: str = "free"    # 'locked': translates only (a sliding block)

    def velocity_at(self, t):
        return _vector_at(self.velocity, t)

    def angular_velocity_at(self, t):
        return _vector_at(self.angular_velocity, t)


@dataclass
class Probe:
    name: str
    kind: str                  # "point", "line", "layers", "columns", "momentum", ...
    points: np.ndarray | None = None
    axis: int = 0
    options: dict = field(default_factory=dict)


class Scene:
    """A case's declaration. Typical use:

        s = Scene(dim=2, dp=0.01, gravity=(0, 0, -9.81), fluid=Fluid(nu=1e-6))
        s.add_fluid(Box((0, 0, 0), (1, 0, 2)))
        s.add_wall(Tank((0, 0, 0), (4, 0, 3)), name="tank", model="mdbc")
        s.t_end, s.output_interval = 2.0, 0.05

    `domain` = (lo, hi), two 3-vectors (y ignored in 2D): the box the neighbour grid
    covers; fluid that leaves it stops the run ("fluid left the domain"). None (the
    default) chooses it: the box around all fluid and wall particles grown by 2h, plus
    headroom against gravity for splashes (the fluid's extent along g, + 2h). Give it
    when the fluid may go further, e.g. past the end of an open bed. A given domain
    must hold every fluid particle and every wall particle (wall particles reach
    layers x dp >= 2h behind the wall surface), else build() raises SceneError. Along
    a periodic axis the domain is the periodic range, whatever `domain` says.

    `mdbc_refit`: 'step' (default) fits the mDBC ghost nodes once per step and
    extrapolates the fit over the symplectic corrector's half step; 'stage' fits at both
    force evaluations (the same results to ~1e-5, tests/test_mdbc_refit.py, at twice the
    mDBC cost: with many grains the fit is ~20 % of the step; walls/mdbc.py).

    `hydrostatic_gravity`: the gravity whose hydrostatic pressure P^H_ab = rho0 g . r_ab
    the Fourtakas density diffusion removes (METHOD.md section 5). None (the default):
    gravity without its periodic components, right for a tank and for a periodic film. A
    3-vector is used as given (also along periodic axes). For a thin flow on a bed inclined
    by theta that is not periodic (a surge, a film between end walls) the hydrostatic
    pressure follows the local depth normal to the bed: give the bed-normal component of
    gravity, g cos(theta) along -n_bed (gravity minus its component along the bed), e.g.
    with `set_hydrostatic_normal_to(n_bed)`; with full gravity the term diffuses density
    along the slope in proportion to g sin(theta) (cases/slope_film_2d.py measures it).
    """

    def __init__(self, dim, dp, coefh=1.0, gravity=(0.0, 0.0, -9.81), fluid=None,
                 body_force=(0.0, 0.0, 0.0), origin=(0.0, 0.0, 0.0)):
        self.dim = dim
        self.dp = dp
        self.coefh = coefh
        self.gravity = np.asarray(gravity, float)
        self.body_force = np.asarray(body_force, float)
        self.fluid = fluid if fluid is not None else Fluid()
        self.origin = np.asarray(origin, float)
        self.fluid_regions = []
        self.walls = []
        self.grains = []
        self.periodic = {}          # axis name -> (lo, hi)
        self.domain = None          # (lo, hi) 3-vectors, or None: chosen (class docstring)
        self.viscosity = models.DEFAULTS["viscosity"]
        self.diffusion = models.DEFAULTS["diffusion"]
        self.shifting = models.DEFAULTS["shifting"]
        self.shifting_surface = models.DEFAULTS["shifting_surface"]   # which particles it spares
        # whether the shift counts in the density
        self.shifting_continuity = models.DEFAULTS["shifting_continuity"]
        self.integrator = models.DEFAULTS["integrator"]
        self.verlet_euler_every = 40    # Verlet: an Euler step every this many steps
        self.mdbc_refit = models.DEFAULTS["mdbc_refit"]   # mDBC fit per step or per stage
        self.artificial_alpha = 0.01    # used by the 'artificial' viscosity models
        self.delta_phi = 0.1            # density diffusion coefficient (Fourtakas et al. 2019)
        # gravity whose hydrostatic pressure the Fourtakas term removes; None: gravity without
        # its periodic components (see set_hydrostatic_normal_to for a flow on a slope)
        self.hydrostatic_gravity = None
        self.eta2_viscous = 1e-4        # eta^2 / h^2 of the laminar term (0.01 in the paper: -2 % bias)
        self.shift_a = None             # shifting coefficient A; None: the model's (lind 0.5, skillen 2)
        self.cfl = 0.2                  # C_CFL (supplement S.3)
        self.visc_lambda = 1.0          # lambda of dt3 (supplement S.4)
        self.dt_viscous = True          # use the physical-viscosity criterion dt3
        self.dt_fixed = 0.0             # > 0: fixed time step (s)
        self.density_band = 0.3         # stop when a fluid density leaves rho0 (1 +/- band)
        self.velocity_scale = None      # U for c0; None: estimated from the scene
        self.length_scale = None        # L for c0 and Re; None: smallest fluid extent
        self.t_end = 1.0
        self.output_interval = 0.1
        self.probe_interval = None      # None: output_interval / 10
        self.probes = []
        # contacts between grains and with walls (bodies/contact.py, METHOD.md section 9)
        self.contacts = models.DEFAULTS["contacts"]
        self.rolling_resistance = models.DEFAULTS["rolling_resistance"]
        # how grains' boundary particles are laid out: 'layered' (disks, spheres) or 'lattice'
        self.grain_layout = models.DEFAULTS["grain_layout"]
        # how the fluid's pressure reaches a grain across gaps under 2h: 'fluid_pairs' or
        # 'solid_pairs' (models.REGISTRY)
        self.grain_pressure = models.DEFAULTS["grain_pressure"]
        # the squeeze film an unresolved gap misses: 'none' or 'squeeze' (models.REGISTRY),
        # within lubrication_cutoff of a grain or wall (m, one for both or {"grain": m,
        # "wall": m}; None: build.LUBRICATION_CUTOFF_DP dp by dimension and partner),
        # the gap clipped at lubrication_min_gap times the pair's reduced radius
        self.grain_lubrication = models.DEFAULTS["grain_lubrication"]
        self.lubrication_cutoff = None
        self.lubrication_min_gap = 0.01
        self.default_material = "limestone"   # of grains and walls that name none
        self.contact_steps = 20         # contact time steps per Hertz contact time
        self.contact_impact_speed = None   # m/s the contact step is set for; None: estimated
        self.contact_stiffness_scale = 1.0  # < 1 only through soften_contacts()

    # -- declarations -----------------------------------------------------------
    def add_fluid(self, shape, velocity=(0.0, 0.0, 0.0)):
        """Fluid filling `shape`, with an initial `velocity`: a 3-vector, or a function of
        the (N, 3) particle positions returning (N, 3) velocities."""
        self.fluid_regions.append(FluidRegion(shape, velocity if callable(velocity)
                                              else tuple(velocity)))
        return self

    def add_wall(self, shape, name=None, model=None, slip="noslip", velocity=None, layers=None,
                 surface_velocity=None, material=None):
        """A wall of `shape`. `velocity` moves the wall (its particles move with it);
        `surface_velocity` makes its surface slide while its particles stay in place (a
        conveyor belt, a cavity lid), felt by the no-slip condition and the viscous term.
        Each is a 3-vector or a callable t -> 3-vector. `material` (a name in
        sphdem.bodies.materials.MATERIALS or a Material) is what grains touch; None:
        scene.default_material."""
        name = name or f"wall{len(self.walls)}"
        self.walls.append(Wall(shape, name, model or models.DEFAULTS["wall"], slip, velocity,
                               layers, surface_velocity, material))
        return self

    def add_grain(self, shape, density=None, position=(0.0, 0.0, 0.0), orientation=None,
                  velocity=(0.0, 0.0, 0.0), angular_velocity=(0.0, 0.0, 0.0), name=None,
                  motion=None, model=None, slip="noslip", material=None, rotation="free"):
        """A rigid grain of `shape` (sphdem.bodies.shapes: Disk, Ellipse, Polygon in 2D;
        Sphere, Ellipsoid, MeshGrain, boulder() in 3D) and `density` (kg/m^3), its centre
        of mass at `position` (3-vector), rotated by `orientation` (2D: angle in radians
        about y; or a quaternion (w, x, y, z)), with initial `velocity` and
        `angular_velocity` (3-vectors; in 2D the rotation is about y: (0, w, 0)).

        motion: 'free' (default: moved by the fluid and gravity), 'fixed' (an obstacle)
        or 'prescribed' (follows velocity and angular_velocity, which may be callables of
        t). Fluid particles inside the grain are removed at build. Its surface is
        no-slip mDBC by default (model='dbc' or slip='freeslip' otherwise).

        material: its contact material (a name in sphdem.bodies.materials.MATERIALS, e.g.
        'limestone', or a Material); None: scene.default_material. A grain given a
        material and no density takes the material's density. rotation='locked' keeps
        a free grain from turning (its rotational inertia is scaled by 1e30): a block
        that slides."""
        name = name or f"grain{len(self.grains)}"
        self.grains.append(Grain(shape, name, density, tuple(np.asarray(position, float)),
                                 orientation, velocity, angular_velocity,
                                 motion or models.DEFAULTS["motion"],
                                 model or models.DEFAULTS["wall"], slip, material, rotation))
        return self

    def add_packing(self, packing, density=None, material=None, name="grain", **grain):
        """One grain per packed sphere (disk in 2D) of a `sphdem.bodies.packing.pack`
        result, named name0, name1, ...; other keywords go to add_grain."""
        from .bodies.shapes import Disk, Sphere
        shape = Disk if self.dim == 2 else Sphere
        if getattr(packing, "dim", self.dim) != self.dim:
            raise SceneError(f"add_packing: the packing is {packing.dim}D, the scene "
                             f"{self.dim}D; pack with dim={self.dim}")
        first = len(self.grains)
        for k, (centre, radius) in enumerate(zip(packing.centres, packing.radii)):
            self.add_grain(shape(float(radius)), density=density, material=material,
                           position=tuple(centre), name=f"{name}{first + k}", **grain)
        return self

    def settle_grains(self, t_max=2.0, kinetic_ratio=1e-6, progress=False):
        """Let the free grains settle under gravity with contacts only (no fluid), and
        move them to where they came to rest: until their kinetic energy is below
        `kinetic_ratio` x the potential energy they released, or t_max (s). Returns
        {'time', 'kinetic_energy', 'released', 'settled'} (settled: the criterion was
        met)."""
        import copy

        from .build import build
        from .stepper import Stepper
        dry = copy.copy(self)
        dry.fluid_regions, dry.probes = [], []
        dry.grains = [copy.copy(g) for g in self.grains]
        dry.t_end = t_max
        params, state, _ = build(dry)
        stepper = Stepper(params, state)
        b = state.bodies
        rows = np.flatnonzero((b["rigid"] > 0) & (b["free"] > 0))
        g = np.asarray(self.gravity, float) * ([1.0, 0.0, 1.0] if self.dim == 2 else 1.0)
        height0 = b["centre"][rows] @ g
        mass = b["mass"][rows]
        kinetic, released, settled = math.inf, 0.0, False
        while state.time < t_max:
            stepper.step()
            if state.step % 20:
                continue
            kinetic = 0.5 * float((mass * (b["vel"][rows] ** 2).sum(axis=1)).sum()
                                  + np.einsum("bi,bi->", b["omega"][rows], b["angmom"][rows]))
            released = float((mass * (b["centre"][rows] @ g - height0)).sum())
            if released > 0 and kinetic < kinetic_ratio * released:
                settled = True
                break
        first = len(self.walls)
        for k, grain in enumerate(self.grains):
            if b["free"][first + k]:
                grain.position = tuple(float(v) for v in b["centre"][first + k])
                grain.orientation = b["quat"][first + k].copy()
                grain.velocity = (0.0, 0.0, 0.0)
                grain.angular_velocity = (0.0, 0.0, 0.0)
        return {"time": state.time, "kinetic_energy": kinetic, "released": released,
                "settled": settled}

    def soften_contacts(self, factor):
        """Scale the contact stiffness (E* and G* of every pair) by `factor` < 1 for a
        longer contact time step; build() warns with the overlap it then permits."""
        if not 0 < factor <= 1:
            raise SceneError(f"soften_contacts({factor}): the factor must be in (0, 1]")
        self.contact_stiffness_scale = float(factor)
        return self

    def set_hydrostatic_normal_to(self, bed_normal):
        """Sets `hydrostatic_gravity` to the component of gravity along `bed_normal` (a
        3-vector, any length): (g . n) n, n = bed_normal / |bed_normal|. For a thin flow on a
        bed inclined by theta (gravity g (sin theta, 0, -cos theta), bed normal (0, 0, 1))
        that is (0, 0, -g cos theta): the hydrostatic pressure of the Fourtakas density
        diffusion then follows the local depth normal to the bed, as in a surge, instead of
        assuming a free surface normal to gravity."""
        n = np.asarray(bed_normal, float).reshape(-1)
        norm = float(np.linalg.norm(n)) if n.size == 3 else 0.0
        if n.size != 3 or not math.isfinite(norm) or norm == 0.0:
            raise SceneError(f"set_hydrostatic_normal_to({np.asarray(bed_normal).tolist()}): the "
                             f"bed normal must be a finite, non-zero 3-vector (x, y, z), e.g. "
                             f"(0, 0, 1) for a bed along x under a rotated gravity")
        n = n / norm
        g = np.asarray(self.gravity, float).reshape(-1)
        self.hydrostatic_gravity = float(g @ n) * n + 0.0   # + 0.0: no -0.0 components
        return self

    def set_periodic(self, axis, lo, hi):
        if axis not in AXES:
            raise SceneError(f"periodic axis {axis!r}: use 'x', 'y' or 'z'")
        self.periodic[axis] = (float(lo), float(hi))
        return self

    def add_point_probe(self, name, point):
        self.probes.append(Probe(name, "point", np.asarray([point], float)))

    def add_line_probe(self, name, start, end, n):
        s, e = np.asarray(start, float), np.asarray(end, float)
        pts = s + np.linspace(0.0, 1.0, n)[:, None] * (e - s)
        self.probes.append(Probe(name, "line", pts))

    def add_layer_probe(self, name, lo, hi, n, axis="z"):
        """Mean fluid velocity in each of n slabs between lo and hi along `axis` (particle
        values, no kernel: unbiased next to walls), a time series."""
        self.probes.append(Probe(name, "layers", axis=AXES[axis],
                                 options={"lo": float(lo), "hi": float(hi), "n": int(n)}))

    def add_column_probe(self, name, lo, hi, n):
        """Top of the fluid (largest z + dp/2) in n columns between lo and hi along x,
        positions wrapped into [lo, hi): the depth profile of a periodic channel (z normal
        to the bed), a time series; NaN for an empty column."""
        self.probes.append(Probe(name, "columns", axis=0,
                                 options={"lo": float(lo), "hi": float(hi), "n": int(n)}))

    def add_momentum_probe(self, name):
        """Momentum of the fluid and of the free grains, and the mixture's mean velocity
        (total momentum / total mass; a channel's flux per unit section), a time series."""
        self.probes.append(Probe(name, "momentum"))

    def add_front_tracker(self, name, axis="x", below=None):
        """Largest coordinate along `axis` of the fluid (optionally of fluid below height
        `below` in z), a time series."""
        self.probes.append(Probe(name, "front", axis=AXES[axis], options={"below": below}))

    def add_front_profile_probe(self, name, stations, width, layer, n_layers, bed=0.0,
                                depth_bin=None, depth_to=0.0):
        """In the frame of the front (the fluid's largest x), a time series of the depth
        profile (top of the fluid + dp/2 in bins `depth_bin` wide, default 2 dp, from the
        front to `depth_to` behind it) and, at each of `stations` (distances behind the
        front), the mean velocity along x of the particles within width/2 of it in
        `n_layers` slabs `layer` thick from z = `bed`. For fronts that stand or travel:
        their profiles averaged over many samples rather than a few frames."""
        stations = [float(d) for d in np.atleast_1d(stations)]
        if not stations or min(stations) < 0.0:
            raise SceneError(f"front profile probe {name!r}: stations={stations} must be "
                             "distances behind the front, >= 0")
        for key, val in (("width", width), ("layer", layer)):
            if not val > 0.0:
                raise SceneError(f"front profile probe {name!r}: {key}={val} must be > 0")
        if int(n_layers) < 1:
            raise SceneError(f"front profile probe {name!r}: n_layers={n_layers} must be >= 1")
        bin_ = 2.0 * self.dp if depth_bin is None else float(depth_bin)
        if not bin_ > 0.0:
            raise SceneError(f"front profile probe {name!r}: depth_bin={depth_bin} must "
                             "be > 0")
        self.probes.append(Probe(name, "behind_front", axis=0, options={
            "stations": stations, "width": float(width), "layer": float(layer),
            "n_layers": int(n_layers), "bed": float(bed), "bin": bin_,
            "n_bins": max(0, int(math.ceil(depth_to / bin_)))}))

    def add_surface_tracker(self, name, x, width=None):
        """Free-surface height (largest z of fluid within width/2 of x), a time series."""
        self.probes.append(Probe(name, "surface", np.array([[x, 0.0, 0.0]]),
                                 options={"width": width}))

    # -- derived ----------------------------------------------------------------
    @property
    def h(self):
        return self.coefh * math.sqrt(self.dim) * self.dp

    def axis_index(self, axis):
        """Column of the 3D axis index in this scene's arrays (None for y in 2D)."""
        if self.dim == 3:
            return axis
        return {0: 0, 2: 1}.get(axis)

    # -- validation ---------------------------------------------------------------
    def _validate_grain(self, g):
        where = f"grain '{g.name}'"
        models.check("motion", g.motion, f"{where} motion")
        models.check("wall", g.model, f"{where} model")
        models.check("slip", g.slip, f"{where} slip")
        if g.slip == "noslip_quadratic":
            # its fit is a quadratic in the distance to a flat surface, uniform along it
            raise SceneError(f"{where} slip='noslip_quadratic': the quadratic image is "
                             "checked on plane walls only (a grain's surface curves and "
                             "its flow varies along it); use slip='noslip' for grains")
        if g.rotation not in ("free", "locked"):
            raise SceneError(f"{where} rotation={g.rotation!r}: 'free' or 'locked'")
        if g.material is not None:
            from .bodies.materials import material
            material(g.material)
        if g.motion == "free" and not (g.density is None and g.material is not None):
            if g.density is None or not (isinstance(g.density, (int, float))
                                         and math.isfinite(g.density) and g.density > 0):
                raise SceneError(f"{where} density={g.density!r}: a free grain needs a positive "
                                 f"density in kg/m^3 (e.g. density=2650 for quartz sand)")
        elif g.density is not None and not g.density > 0:
            raise SceneError(f"{where} density={g.density!r}: must be > 0 (or None)")
        if g.motion != "prescribed":
            for label, v in (("velocity", g.velocity), ("angular_velocity", g.angular_velocity)):
                if callable(v):
                    raise SceneError(f"{where} {label} is a function of time, which only a "
                                     f"grain with motion='prescribed' follows")
        if g.motion == "fixed" and (np.any(g.velocity_at(0.0)) or np.any(g.angular_velocity_at(0.0))):
            raise SceneError(f"{where}: motion='fixed' with a non-zero velocity or angular "
                             f"velocity; use motion='prescribed' to move it")
        p = np.asarray(g.position, float)
        if p.size != 3 or not np.all(np.isfinite(p)):
            raise SceneError(f"{where} position={list(g.position)}: a finite 3-vector (x, y, z)")
        for label in ("velocity", "angular_velocity"):
            v = getattr(g, f"{label}_at")(0.0)
            if v.size != 3 or not np.all(np.isfinite(v)):
                raise SceneError(f"{where} {label}={v.tolist()}: a finite 3-vector (x, y, z)")
            if self.dim == 2 and label == "angular_velocity" and (v[0] or v[2]):
                raise SceneError(f"{where} angular_velocity={v.tolist()}: a 2D grain rotates "
                                 f"about y only; give (0, w, 0)")

    def validate(self):
        if self.dim not in (2, 3):
            raise SceneError(f"dim={self.dim}: use 2 (x-z plane) or 3")
        if not (isinstance(self.dp, (int, float)) and self.dp > 0 and math.isfinite(self.dp)):
            raise SceneError(f"dp={self.dp}: the particle spacing must be a positive number "
                             f"(metres), e.g. dp=0.01")
        if not self.coefh > 0:
            raise SceneError(f"coefh={self.coefh}: must be > 0 (1.0 typical, h = coefh sqrt(dim) dp)")
        self.fluid.validate()
        if self.gravity.size != 3 or self.body_force.size != 3:
            raise SceneError("gravity and body_force are 3-vectors (x, y, z)")
        if self.hydrostatic_gravity is not None:
            try:
                hg = np.asarray(self.hydrostatic_gravity, float).reshape(-1)
            except (TypeError, ValueError):
                hg = None
            if hg is None or hg.size != 3 or not np.all(np.isfinite(hg)):
                raise SceneError(f"hydrostatic_gravity={self.hydrostatic_gravity!r}: a finite "
                                 f"3-vector (x, y, z), the gravity whose hydrostatic pressure "
                                 f"the Fourtakas density diffusion removes (e.g. (0, 0, -g cos "
                                 f"theta) on a bed inclined by theta, see "
                                 f"set_hydrostatic_normal_to), or None for gravity without its "
                                 f"periodic components")
        models.check("viscosity", self.viscosity, "viscosity")
        models.check("diffusion", self.diffusion, "diffusion")
        models.check("shifting", self.shifting, "shifting")
        models.check("shifting_surface", self.shifting_surface, "shifting_surface")
        models.check("shifting_continuity", self.shifting_continuity, "shifting_continuity")
        models.check("integrator", self.integrator, "integrator")
        models.check("mdbc_refit", self.mdbc_refit, "mdbc_refit")
        if not (isinstance(self.verlet_euler_every, int) and self.verlet_euler_every >= 1):
            raise SceneError(f"verlet_euler_every={self.verlet_euler_every}: an integer >= 1 "
                             f"(40 in DualSPHysics)")
        for w in self.walls:
            models.check("wall", w.model, f"wall '{w.name}' model")
            models.check("slip", w.slip, f"wall '{w.name}' slip")
            if w.layers is not None and w.layers < 1:
                raise SceneError(f"wall '{w.name}' layers={w.layers}: need at least 1")
        names = [w.name for w in self.walls] + [g.name for g in self.grains]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise SceneError(f"body names {twice} are used twice: give each wall and grain "
                             f"its own name")
        for g in self.grains:
            self._validate_grain(g)
        models.check("contacts", self.contacts, "contacts")
        models.check("rolling_resistance", self.rolling_resistance, "rolling_resistance")
        models.check("grain_layout", self.grain_layout, "grain_layout")
        models.check("grain_pressure", self.grain_pressure, "grain_pressure")
        models.check("grain_lubrication", self.grain_lubrication, "grain_lubrication")
        from .bodies.materials import material
        material(self.default_material)
        for w in self.walls:
            if w.material is not None:
                material(w.material)
        if not (isinstance(self.contact_steps, (int, float)) and self.contact_steps >= 5):
            raise SceneError(f"contact_steps={self.contact_steps}: at least 5 time steps per "
                             f"contact (20 recommended) resolve a collision")
        moving = [g.name for g in self.grains if g.motion != "fixed"]
        if moving and self.integrator != "symplectic":
            raise SceneError(f"integrator={self.integrator!r} with moving grains {moving[:3]}: "
                             f"grains are advanced in both stages of the symplectic scheme; "
                             f"use integrator='symplectic'")
        if not self.fluid_regions and not self.grains:
            raise SceneError("the scene has no fluid: add a region with scene.add_fluid(shape)")
        if not self.t_end > 0:
            raise SceneError(f"t_end={self.t_end}: must be > 0")
        if not self.output_interval > 0:
            raise SceneError(f"output_interval={self.output_interval}: must be > 0")
        if not 0 < self.cfl <= 1:
            raise SceneError(f"cfl={self.cfl}: must be in (0, 1] (0.2 in the paper)")
        for axis, (lo, hi) in self.periodic.items():
            if self.dim == 2 and axis == "y":
                raise SceneError("periodic axis 'y' in a 2D scene: 2D lives in the x-z plane")
            if not hi > lo:
                raise SceneError(f"periodic {axis}=({lo}, {hi}): hi must exceed lo")
            n = (hi - lo) / self.dp
            if abs(n - round(n)) > 1e-6:
                raise SceneError(f"periodic length along {axis} is {hi - lo:g} = {n:.4f} dp: "
                                 f"make it a whole number of dp so the lattice tiles it")
