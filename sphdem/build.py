"""Scene -> State: lays the particles, checks the geometry, chooses c0 and the time-step
parameters, fills the body table (walls, then grains). What the scene does not declare
costs nothing: no walls -> no wall arrays in the passes, no mDBC walls -> no mDBC pass, no
grains -> no body arrays and no body pass."""
import math
import numbers

import numpy as np

from .bodies import rigid
from .bodies.contact import BIG, contact_setup
from .bodies.levelset import levelset_of
from .bodies.materials import material as make_material
from .bodies.shapes import _Round, boundary_particles, check_resolvable
from .fluid.eos import density_from_pressure, tait_b
from .geometry import SceneError, fill_region, project, wall_particles
from .kinds import FLUID, WALL_DBC, WALL_MDBC
from .scene import AXES
from .state import new_state
from .stepper import StepParams

DELTA = 0.01  # allowed relative density variation in Morris et al. (1997) c0 criteria
# default shifting coefficient A per model: Lind et al. (2012) 0.5 in dr = -A h^2/2 grad C;
# Skillen et al. (2013) 2 in dr = -A h |u| dt grad C (the value DualSPHysics uses)
SHIFT_A = {"lind": 0.5, "skillen": 2.0}
# the state's per-particle `noslip` code of each slip model (walls/mdbc.py)
SLIP_CODES = {"freeslip": 0, "noslip": 1, "noslip_quadratic": 2}
# An impact jet climbs past the column's height: at L/dp = 100 the dam break's run-up on
# the far wall threw a particle 2.3 column heights up; the automatic domain leaves 4
SPLASH_HEADROOM = 4.0
# Verlet is trusted where the viscous step limit is at least this many acoustic ones
VERLET_VISCOUS_MARGIN = 10.0
# surface nodes of a level-set grain (contacts): this many across its smallest width
NODES_ACROSS = {2: 40, 3: 16}
LOCKED_INERTIA = 1e30    # the rotational inertia factor of a grain with rotation='locked'
# with contacts, grains may start overlapping walls and each other by this many dp
OVERLAP_TOLERANCE = 0.1
# the gap below which the SPH squeeze force stops growing, by dimension and partner (a
# grain or a wall): lubrication's force equals the saturated SPH one at 0.93-1.38 dp for
# a* = 2-8 dp, disk pairs and disk-wall, c0 = 0.5 m/s (0.93-1.50 dp over c0 = 0.1-2 at
# a* = 2 dp); at 0.46-0.50 dp for two spheres of a* = 1.5-2 dp, whose 1/g film the fluid
# holds closer, but at 1.0-1.2 dp for a sphere and a wall at a* = 2-4 dp
# (validation/lubrication.py)
LUBRICATION_CUTOFF_DP = {2: {"grain": 1.0, "wall": 1.0}, 3: {"grain": 0.5, "wall": 1.0}}


def _periodic_columns(scene):
    """Per array column: (lo, hi) of a periodic axis, or None."""
    cols = [None] * scene.dim
    for axis, rng in scene.periodic.items():
        col = scene.axis_index(AXES[axis])
        cols[col] = rng
    return cols


def _lattice_keys(p, dp, origin):
    return np.round((p - origin) / dp - 0.5).astype(np.int64)


def _unique_rows(p, dp, origin):
    keys = _lattice_keys(p, dp, origin)
    _, idx = np.unique(keys, axis=0, return_index=True)
    return np.sort(idx)


def wall_layers(scene, wall):
    if wall.layers is not None:
        return wall.layers
    return int(math.ceil(2.0 * scene.h / scene.dp - 1e-9))


def build(scene):
    """Returns (StepParams, State, info dict)."""
    scene.validate()
    dim, dp = scene.dim, scene.dp
    origin = project(scene.origin, dim)
    pcols = _periodic_columns(scene)

    # fluid
    fpos, fvel = [np.zeros((0, dim))], [np.zeros((0, dim))]
    for i, region in enumerate(scene.fluid_regions):
        shape = region.shape.bind(dim)
        pts = fill_region(shape, dp, origin, pcols)
        if pts.size == 0:
            raise SceneError(f"fluid region {i} ({shape.describe()}) holds no particle at "
                             f"dp={dp}: enlarge it or refine dp")
        fpos.append(pts)
        fvel.append(_region_velocity(region.velocity, pts, dim))
    fpos = np.concatenate(fpos)
    fvel = np.concatenate(fvel)
    keep = _unique_rows(fpos, dp, origin)
    fpos, fvel = fpos[keep], fvel[keep]

    # grains: their particles in the lab frame, fluid inside them removed
    grains = _build_grains(scene, origin)
    if grains is not None:
        fluid_out = np.ones(len(fpos), dtype=bool)
        for g in grains["list"]:
            fluid_out &= g["signed_distance"](fpos) >= 0.0
        fpos, fvel = fpos[fluid_out], fvel[fluid_out]

    # walls
    wpos, wnorm, wid, wkind, wslip = [], [], [], [], []
    bound = []
    for i, wall in enumerate(scene.walls):
        shape = wall.shape.bind(dim)
        bound.append(shape)
        depth = wall_layers(scene, wall) * dp
        pts, nrm = wall_particles(shape, dp, depth, origin, pcols)
        if pts.size == 0:
            raise SceneError(f"wall '{wall.name}' ({shape.describe()}) holds no particle at "
                             f"dp={dp}: check its extent")
        # (a dry scene has no fluid to test; trimesh fails on an empty query)
        inside = shape.signed_distance(fpos) < 0.0 if len(fpos) else np.zeros(0, bool)
        if inside.any():
            bad = fpos[inside]
            raise SceneError(f"a fluid region overlaps wall '{wall.name}' ({shape.describe()}): "
                             f"{int(inside.sum())} fluid particles lie inside it, e.g. at "
                             f"{np.round(bad[0], 6).tolist()}; shrink or move the fluid region "
                             f"so it ends at the wall surface")
        wpos.append(pts)
        wnorm.append(nrm)
        wid.append(np.full(len(pts), i, dtype=np.int32))
        wkind.append(np.full(len(pts), WALL_MDBC if wall.model == "mdbc" else WALL_DBC,
                             dtype=np.int8))
        wslip.append(np.full(len(pts), SLIP_CODES[wall.slip], dtype=np.uint8))
    if wpos:
        wpos = np.concatenate(wpos)
        wnorm = np.concatenate(wnorm)
        wid = np.concatenate(wid)
        wkind = np.concatenate(wkind)
        wslip = np.concatenate(wslip)
        keep = _unique_rows(wpos, dp, origin)  # overlapping walls: first wall wins
        wpos, wnorm, wid, wkind, wslip = (a[keep] for a in (wpos, wnorm, wid, wkind, wslip))
    else:
        wpos = np.zeros((0, dim))
        wnorm = np.zeros((0, dim))
        wid = np.zeros(0, np.int32)
        wkind = np.zeros(0, np.int8)
        wslip = np.zeros(0, np.uint8)
    n_walls = len(scene.walls)
    if grains is not None:
        _check_grain_overlaps(scene, grains, bound)
        wpos = np.concatenate([wpos, grains["pos"]])
        wnorm = np.concatenate([wnorm, grains["normal"]])
        wid = np.concatenate([wid, grains["body"] + n_walls])
        wkind = np.concatenate([wkind, grains["kind"]])
        wslip = np.concatenate([wslip, grains["slip"]])

    # domain
    allpos = np.concatenate([fpos, wpos])
    h = scene.h
    gravity = project(scene.gravity, dim)
    body = project(scene.body_force, dim)
    periodic = np.array([c is not None for c in pcols])
    if scene.domain is not None:
        dlo, dhi = project(scene.domain[0], dim), project(scene.domain[1], dim)
        out = np.any((fpos < dlo) | (fpos > dhi), axis=1)
        if out.any():
            raise SceneError(f"{int(out.sum())} fluid particles lie outside the domain "
                             f"{dlo.tolist()} - {dhi.tolist()}, e.g. at {fpos[out][0].tolist()}; "
                             f"enlarge scene.domain or move the fluid region")
        _check_walls_in_domain(scene, wpos, wid, dlo, dhi, periodic)
    else:
        dlo = allpos.min(axis=0) - 2.0 * h
        dhi = allpos.max(axis=0) + 2.0 * h
        g_np = np.where(periodic, 0.0, gravity)
        if np.linalg.norm(g_np) > 0:
            # headroom against gravity for splashes: SPLASH_HEADROOM x the fluid's own
            # extent along g (projected points: signed extent components would cancel
            # under a rotated g)
            up = -g_np / np.linalg.norm(g_np)
            # (a dry scene: the grains' extent, they bounce)
            room = SPLASH_HEADROOM * _extent_along(fpos if len(fpos) else allpos, up) + 2.0 * h
            dhi = dhi + np.maximum(up, 0) * room
            dlo = dlo + np.minimum(up, 0) * room
    for k, c in enumerate(pcols):
        if c is not None:
            dlo[k], dhi[k] = c

    # sound speed
    fluid = scene.fluid
    # each wall particle's surface point is halfway to its ghost node (normal = 2 x that)
    info = choose_sound_speed(scene, fpos if len(fpos) else wpos, gravity, body, periodic,
                              wall_surface=wpos + 0.5 * wnorm,
                              grain_speed=_grain_speeds(scene, grains), dry=not len(fpos),
                              initial_speed=float(np.linalg.norm(fvel, axis=1).max(initial=0.0)))
    c0 = info["c0"]
    b = tait_b(c0, fluid.rho0, fluid.gamma)

    # initial density: hydrostatic along the gravity component normal to periodic axes, or
    # along the scene's declared hydrostatic gravity (bed-normal for a flow on a slope)
    rho_f = np.full(len(fpos), fluid.rho0)
    rho_w = np.full(len(wpos), fluid.rho0)
    g_np = (np.where(periodic, 0.0, gravity) if scene.hydrostatic_gravity is None
            else project(scene.hydrostatic_gravity, dim))
    gn = np.linalg.norm(g_np)
    if gn > 0 and len(fpos):
        down = g_np / gn
        top = float((fpos @ down).min())
        depth_f = fpos @ down - top
        rho_f = density_from_pressure(fluid.rho0 * gn * depth_f, fluid.rho0, b, fluid.gamma)
        if len(wpos):
            depth_w = np.maximum(wpos @ down - top, 0.0)
            rho_w = density_from_pressure(fluid.rho0 * gn * depth_w, fluid.rho0, b, fluid.gamma)

    n_f, n_w = len(fpos), len(wpos)
    pos = np.concatenate([fpos, wpos])
    vel = np.concatenate([fvel, np.zeros((n_w, dim))])
    rho = np.concatenate([rho_f, rho_w])
    mass = np.full(n_f + n_w, fluid.rho0 * dp ** dim)
    if grains is not None:      # a grain particle carries its share of the grain's shell
        mass[n_f + n_w - len(grains["pos"]):] = fluid.rho0 * grains["volume"]
    kind = np.concatenate([np.full(n_f, FLUID, np.int8), wkind])
    wall_id = np.concatenate([np.full(n_f, -1, np.int32), wid])
    normal = np.concatenate([np.zeros((n_f, dim)), wnorm])
    noslip = np.concatenate([np.zeros(n_f, np.uint8), wslip])
    state = new_state(pos, vel, rho, mass, kind, wall_id, normal, noslip)
    state.bodies = rigid.new_body_table(max(n_walls, 1))
    body_external = None
    prescribed = ()
    if grains is not None:
        n_grain_particles = len(grains["pos"])
        state.arrays["offset"] = np.zeros((n_f + n_w, dim))
        state.arrays["normal_body"] = np.zeros((n_f + n_w, dim))
        state.arrays["offset"][n_f + n_w - n_grain_particles:] = grains["offset"]
        state.arrays["normal_body"][n_f + n_w - n_grain_particles:] = grains["normal_body"]
        state.bodies, body_external, prescribed = _body_table(scene, grains, n_walls)

    nu = fluid.nu if scene.viscosity in ("laminar", "laminar+artificial",
                                         "laminar_renormalised") else 0.0
    art = scene.artificial_alpha if scene.viscosity in ("artificial", "laminar+artificial") else 0.0
    wall_vel = tuple(_wall_velocity_fn(w.velocity, w.velocity_at, dim) for w in scene.walls)
    wall_surface = tuple(_wall_velocity_fn(w.surface_velocity, w.surface_velocity_at, dim)
                         for w in scene.walls)
    params = StepParams(
        dim=dim, dp=dp, h=h, rho0=fluid.rho0, c0=c0, tait_b=b, gamma=fluid.gamma, nu=nu,
        gravity=gravity, body_force=body, domain_lo=dlo, domain_hi=dhi, periodic=periodic,
        art_alpha=art, eta2_visc=scene.eta2_viscous,
        ddt_gravity=(np.where(periodic, 0.0, gravity) if scene.hydrostatic_gravity is None
                     else project(scene.hydrostatic_gravity, dim)),
        delta_phi=0.0 if scene.diffusion == "none" else scene.delta_phi,
        diffusion=scene.diffusion,
        shifting=scene.shifting != "none", shift_model=scene.shifting,
        shift_surface_div=0.95 * dim if scene.shifting_surface == "truncated" else None,
        shift_band=2.0 * h if scene.shifting_surface == "band" else 0.0,
        shift_density=scene.shifting_continuity in ("divergence", "divergence_taylor"),
        shift_taylor=scene.shifting_continuity == "divergence_taylor",
        shift_a=scene.shift_a if scene.shift_a is not None else SHIFT_A.get(scene.shifting, 0.0),
        cfl=scene.cfl,
        integrator=scene.integrator, verlet_euler_every=scene.verlet_euler_every,
        mdbc_refit=scene.mdbc_refit,
        renormalised_laplacian=scene.viscosity == "laminar_renormalised",
        visc_lambda=scene.visc_lambda, dt_viscous=scene.dt_viscous, dt_fixed=scene.dt_fixed,
        density_band=scene.density_band, wall_velocity=wall_vel,
        wall_surface_velocity=wall_surface,
        body_names=tuple(w.name for w in scene.walls) + tuple(g.name for g in scene.grains),
        body_external=body_external, body_prescribed=prescribed,
        grain_pressure=scene.grain_pressure, grain_lubrication=scene.grain_lubrication)
    info["warnings"] = []
    if grains is not None and scene.contacts != "none":
        params.contact_setup = _contact_setup(scene, grains, n_walls, dlo, dhi, gravity,
                                              info, state.bodies)
    elif scene.grain_lubrication != "none":
        raise SceneError(f"grain_lubrication={scene.grain_lubrication!r} acts through the "
                         f"contacts' sub-steps: set scene.contacts = 'hertz_mindlin' (or "
                         f"grain_lubrication = 'none')" if grains is not None else
                         f"grain_lubrication={scene.grain_lubrication!r}: the scene has no "
                         f"grains; set grain_lubrication = 'none'")
    n_g = 0 if grains is None else len(grains["pos"])
    info.update(n_fluid=n_f, n_wall=n_w - n_g, n_grain_particles=n_g,
                n_grains=len(scene.grains), n_particles=n_f + n_w, h=h, dp=dp, dim=dim,
                domain_lo=dlo.tolist(), domain_hi=dhi.tolist(),
                wall_layers={w.name: wall_layers(scene, w) for w in scene.walls})
    # resolution: particles across the fluid's thinnest non-periodic extent (periodic
    # axes have no edge to resolve; all axes where every one is periodic)
    MIN_PARTICLES_ACROSS = 10
    names = ("x", "z") if dim == 2 else ("x", "y", "z")
    extent = (fpos.max(axis=0) - fpos.min(axis=0)) if n_f else np.zeros(dim)
    across = np.round(extent / dp).astype(int) + 1
    cols = [k for k in range(dim) if not periodic[k]] or list(range(dim))
    thin = min(cols, key=lambda k: across[k])
    n_across = int(across[thin])
    if n_across < MIN_PARTICLES_ACROSS and n_f:
        info["warnings"].append(
            f"the fluid is only {n_across} particles across along {names[thin]} "
            f"({n_across * dp:.4g} m at dp = {dp:.4g} m), under {MIN_PARTICLES_ACROSS}: "
            f"the figures of merit are then resolution-limited, not converged; refine dp "
            f"(dp <= {n_across * dp / MIN_PARTICLES_ACROSS:.3g} m for "
            f"{MIN_PARTICLES_ACROSS} particles across)")
    if scene.integrator == "verlet" and nu > 0:
        # leapfrog differencing of a diffusion term is unstable (its periodic Euler step
        # only damps it): Verlet suits flows whose step is far from the viscous limit
        ratio = (0.5 * h * h / (nu * scene.visc_lambda)) / (h / c0)
        if ratio < VERLET_VISCOUS_MARGIN:
            info["warnings"].append(
                f"integrator='verlet' on a viscous-dominated flow: the viscous limit of the "
                f"step is only {ratio:.3g} x the acoustic one (< {VERLET_VISCOUS_MARGIN}); "
                f"Verlet's leapfrog is unstable for diffusion (the Poiseuille and film "
                f"validation runs went unstable with it): use integrator='symplectic'")
    return params, state, info


def _region_velocity(velocity, pts, dim):
    """A region's initial velocity: a 3-vector, or a callable of the (N, 3) lab points
    returning (N, 3) velocities (e.g. a shear profile)."""
    if not callable(velocity):
        return np.repeat(project(velocity, dim)[None], len(pts), axis=0)
    from .output.vtk import to_xyz
    v = np.asarray(velocity(to_xyz(pts, dim)), float)
    if v.shape != (len(pts), 3) or not np.all(np.isfinite(v)):
        raise SceneError(f"fluid region velocity: the function of the points must return a "
                         f"finite (N, 3) array of velocities; it returned shape {v.shape}")
    return v[:, [0, 2]] if dim == 2 else v


def _build_grains(scene, origin):
    """Each grain's particles (bodies/shapes.py) placed by its rigid transform, with
    what the rest of the build needs; None for a scene without grains."""
    if not scene.grains:
        return None
    dim, dp = scene.dim, scene.dp
    depth = int(math.ceil(2.0 * scene.h / dp - 1e-9)) * dp   # the walls' 2h cover
    cols = rigid.lab_columns(dim)
    out = {"list": [], "pos": [], "normal": [], "offset": [], "normal_body": [], "body": [],
           "kind": [], "slip": [], "volume": []}
    start = 0
    for i, g in enumerate(scene.grains):
        where = f"grain '{g.name}'"
        shape = g.shape.bind(dim) if hasattr(g.shape, "bind") else g.shape
        if not hasattr(shape, "mass_properties"):
            raise SceneError(f"{where}: shape {shape!r} is not a grain shape; use one from "
                             f"sphdem.bodies.shapes (Disk, Ellipse, Polygon in 2D; Sphere, "
                             f"Ellipsoid, MeshGrain, boulder() in 3D)")
        try:
            check_resolvable(shape, dp)
        except SceneError as exc:
            raise SceneError(f"{where}: {exc}") from None
        density = g.density
        if density is None:     # a grain given only a material has its density
            density = (make_material(g.material).density if g.material is not None
                       else scene.fluid.rho0)
        mass, com, inertia = shape.mass_properties(density)
        try:
            q = rigid.quaternion(g.orientation, dim)
        except ValueError as exc:
            raise SceneError(f"{where} {exc}") from None
        R = np.zeros((1, 3, 3))
        rigid.rotations(q[None], R)
        R2 = R[0][np.ix_(cols, cols)]           # the in-plane block in 2D
        centre = project(g.position, dim)
        offset, normal_body, volume = boundary_particles(shape, dp, depth, scene.grain_layout)
        _check_grain_pressure(scene, g, where)
        pos = centre + offset @ R2.T
        com = np.asarray(com, float)

        def signed_distance(p, shape=shape, centre=centre, R2=R2, com=com):
            return shape.signed_distance((p - centre) @ R2 + com)

        out["list"].append({"name": g.name, "shape": shape, "mass": mass, "com": com,
                            "inertia": np.asarray(inertia, float), "quat": q,
                            "volume": mass / density, "signed_distance": signed_distance,
                            "grain": g, "span": (start, start + len(pos)),
                            "reach": float(np.linalg.norm(offset, axis=1).max())})
        start += len(pos)
        out["pos"].append(pos)
        out["normal"].append(normal_body @ R2.T)
        out["offset"].append(offset)
        out["volume"].append(volume)
        out["normal_body"].append(normal_body)
        out["body"].append(np.full(len(pos), i, np.int32))
        out["kind"].append(np.full(len(pos), WALL_MDBC if g.model == "mdbc" else WALL_DBC,
                                   np.int8))
        out["slip"].append(np.full(len(pos), SLIP_CODES[g.slip], np.uint8))
    for k in ("pos", "normal", "offset", "normal_body", "body", "kind", "slip", "volume"):
        out[k] = np.concatenate(out[k])
    return out


def _check_grain_pressure(scene, grain, where):
    """grain_pressure other than 'fluid_pairs' reads the grain particles' pressure from
    their mDBC fit."""
    if scene.grain_pressure != "fluid_pairs" and grain.model != "mdbc":
        raise SceneError(f"{where}: grain_pressure={scene.grain_pressure!r} reads the pressure "
                         f"of the grain's particles from the mDBC fit; this grain has "
                         f"model={grain.model!r}: use model='mdbc'")


def _check_grain_overlaps(scene, grains, wall_shapes):
    """Grains may touch but not overlap walls or each other at the start: their particles
    would sit inside another solid, and the contact model (or SPH) would blow them apart.
    With contacts, overlaps up to OVERLAP_TOLERANCE dp pass (a settled bed is pressed
    together by its contacts). Pairs are found by their bounding spheres (a k-d tree)."""
    from scipy.spatial import cKDTree
    tol = OVERLAP_TOLERANCE * scene.dp if scene.contacts != "none" else 0.0
    items = grains["list"]
    centres = np.array([project(g["grain"].position, scene.dim) for g in items])
    reach = np.array([g["reach"] for g in items])
    near = {}
    if len(items) > 1:
        for i, j in cKDTree(centres).query_pairs(2.0 * float(reach.max()) + scene.dp):
            if np.linalg.norm(centres[i] - centres[j]) < reach[i] + reach[j] + scene.dp:
                near.setdefault(min(i, j), []).append(max(i, j))
    for i, g in enumerate(items):
        a, b = g["span"]
        pts = grains["pos"][a:b]
        for wall, shape in zip(scene.walls, wall_shapes):
            inside = shape.signed_distance(pts) < -tol
            if inside.any():
                raise SceneError(f"grain '{g['name']}' overlaps wall '{wall.name}' at the start "
                                 f"({int(inside.sum())} of its particles are inside the wall, "
                                 f"e.g. at {np.round(pts[inside][0], 6).tolist()}): move the "
                                 f"grain (its centre of mass is its position) clear of the wall")
        for j in sorted(near.get(i, ())):
            other = items[j]
            inside = other["signed_distance"](pts) < -tol
            if inside.any():
                raise SceneError(f"grains '{g['name']}' and '{other['name']}' overlap at the "
                                 f"start ({int(inside.sum())} particles of the first lie "
                                 f"inside the second): place them apart")


def _grain_speeds(scene, grains):
    """Largest surface speed of each grain over the run (initial, or prescribed)."""
    if grains is None:
        return 0.0
    speeds = [0.0]
    for g in grains["list"]:
        grain, reach = g["grain"], g["reach"]
        times = np.linspace(0.0, scene.t_end, 11) if grain.motion == "prescribed" else [0.0]
        for t in times:
            speeds.append(float(np.linalg.norm(grain.velocity_at(t))
                                + np.linalg.norm(grain.angular_velocity_at(t)) * reach))
    return max(speeds)


def _body_table(scene, grains, n_walls):
    """The body table (walls' rows first, motionless), the grains' constant external
    force and the prescribed grains' motion functions."""
    dim = scene.dim
    nb = n_walls + len(grains["list"])
    table = rigid.new_body_table(nb)
    external = np.zeros((nb, 3))
    gravity = np.asarray(scene.gravity, float).copy()
    body_force = np.asarray(scene.body_force, float).copy()
    if dim == 2:
        gravity[1] = body_force[1] = 0.0
    prescribed = []
    for k, g in enumerate(grains["list"]):
        row = n_walls + k
        grain = g["grain"]
        table["centre"][row] = np.asarray(grain.position, float) * (
            [1.0, 0.0, 1.0] if dim == 2 else 1.0)
        table["quat"][row] = g["quat"]
        table["vel"][row] = grain.velocity_at(0.0) * ([1.0, 0.0, 1.0] if dim == 2 else 1.0)
        table["omega"][row] = grain.angular_velocity_at(0.0)
        table["mass"][row] = g["mass"]
        table["volume"][row] = g["volume"]
        # a locked rotation: inertia x 1e30, so omega = I^-1 L stays 0 to round-off
        table["inertia"][row] = g["inertia"] * (LOCKED_INERTIA if grain.rotation == "locked"
                                                 else 1.0)
        table["rigid"][row] = 1
        table["free"][row] = 1 if grain.motion == "free" else 0
        # gravity, and the pressure gradient a periodic body force stands for (rho0 f per
        # unit volume, Archimedes' share of a driven channel)
        external[row] = g["mass"] * gravity + scene.fluid.rho0 * g["volume"] * body_force
        if grain.motion == "prescribed":
            prescribed.append((row, _vector_fn(grain.velocity, dim),
                               _vector_fn(grain.angular_velocity, 3)))
    table["angmom"][:] = rigid.angular_momentum(table["quat"], table["inertia"], table["omega"])
    return table, external, tuple(prescribed)


def _contact_walls(scene):
    """The walls as contact surfaces (bodies/contact.py primitives, lab 3-vectors; in 2D
    unbounded along y): a tank is its floor, sides (and lid when closed) as bounded
    planes, so a grain in a corner touches two of them."""
    from .geometry import Box, Cylinder, Mesh, Plane, Sphere, Tank
    dim = scene.dim
    out, skipped, meshes = [], [], []
    for row, w in enumerate(scene.walls):
        mat = make_material(w.material or scene.default_material)
        shape = w.shape

        def add(kind, *values):
            par = np.zeros(12)
            flat = np.concatenate([np.atleast_1d(np.asarray(v, float)) for v in values])
            par[:flat.size] = flat
            out.append({"kind": kind, "par": par, "material": mat, "body": row,
                        "name": w.name})

        def span(v, lo=True):
            v = np.asarray(v, float).copy()
            if dim == 2:
                v[1] = -BIG if lo else BIG
            return v

        if isinstance(shape, Tank):
            lo, hi = span(shape.lo3), span(shape.hi3, False)
            for k in ([0, 2] if dim == 2 else [0, 1, 2]):
                faces = [(lo, +1.0)] if (k == 2 and not shape.closed) else [(lo, +1.0), (hi, -1.0)]
                for corner, sign in faces:
                    normal = np.zeros(3)
                    normal[k] = sign
                    flo, fhi = lo.copy(), hi.copy()
                    flo[k] = fhi[k] = corner[k]
                    if k != 2 and not shape.closed:
                        fhi[2] = BIG
                    add("plane", corner, normal, flo, fhi)
        elif isinstance(shape, Box):
            add("box", span(shape.lo3), span(shape.hi3, False))
        elif isinstance(shape, Plane):
            normal = np.asarray(shape.normal3, float).copy()
            if dim == 2:
                normal[1] = 0.0
            normal /= np.linalg.norm(normal)
            add("plane", np.asarray(shape.point3, float) * ([1, 0, 1] if dim == 2 else 1),
                normal, span(shape.lo3), span(shape.hi3, False))
        elif isinstance(shape, Sphere) or (isinstance(shape, Cylinder) and dim == 2):
            centre = np.asarray(shape.center3, float) * ([1, 0, 1] if dim == 2 else 1)
            add("sphere", centre, shape.radius)
        elif isinstance(shape, Cylinder):
            add("cylinder", shape.center3, shape.axis3, shape.radius, shape.length)
        elif isinstance(shape, Mesh):
            add("mesh", len(meshes))
            meshes.append(shape.mesh)
        else:
            skipped.append(w.name)
    return out, skipped, meshes


def _contact_setup(scene, grains, n_walls, dlo, dhi, gravity, info, table):
    """The scene's contacts (bodies/contact.py), their time step in `info`, warnings for
    what has no contact geometry."""
    dim = scene.dim
    walls, skipped, meshes = _contact_walls(scene)
    items, without = [], []
    for k, g in enumerate(grains["list"]):
        grain, shape = g["grain"], g["shape"]
        row = n_walls + k
        geometry = {"kind": "sphere", "levelset": None}
        if isinstance(shape, _Round):
            radius = bound = shape.radius
        else:
            try:
                ls = levelset_of(shape, node_spacing=shape.min_width() / NODES_ACROSS[dim])
            except SceneError:
                ls = None
            if ls is None:
                radius = bound = -BIG       # no contact geometry: never touches
                geometry["kind"] = "none"
                without.append(g["name"])
            else:
                # Hertz on the deepest node with the volume-equivalent radius
                radius, bound = ls.equivalent_radius, ls.bounding_radius
                geometry = {"kind": "levelset", "levelset": ls}
        inertia = table["inertia"][row]
        items.append(geometry | {"name": g["name"], "radius": radius, "bound": bound,
                                 "mass": g["mass"],
                      "inertia_scalar": float(inertia[1, 1] if dim == 2
                                              else np.trace(inertia) / 3.0),
                      "free": grain.motion == "free",
                      "material": make_material(grain.material or scene.default_material)})
    if without:
        info["warnings"].append(
            f"grains {without[:5]}{' ...' if len(without) > 5 else ''} have no contact "
            f"geometry (no level set could be made of their shape): they pass through "
            f"other grains and walls (only the fluid keeps them apart)")
    if skipped:
        info["warnings"].append(f"walls {skipped} have no contact geometry: grains pass "
                                f"through them where the fluid does not stop them")
    touching = [it for it in items if it["radius"] > 0]
    if not any(it["free"] for it in touching):
        return None         # nothing that contacts could move
    speeds = [2.0 * float(np.linalg.norm(g["grain"].velocity_at(0.0))
                          + np.linalg.norm(g["grain"].angular_velocity_at(0.0)) * g["reach"])
              for g in grains["list"]]
    g_abs = float(np.linalg.norm(gravity))
    fall = math.sqrt(2.0 * g_abs * float(np.abs(dhi - dlo).max())) if g_abs > 0 else 0.0
    impact = scene.contact_impact_speed or max(max(speeds), fall,
                                               float(info.get("velocity_scale", 0.0)), 1e-3)
    radii = np.array([it["bound"] for it in touching])
    setup = contact_setup(items, walls, dim, n_walls, scene.rolling_resistance,
                          scene.contact_steps, impact, scene.contact_stiffness_scale,
                          bound_min=float(radii.min()), meshes=meshes,
                          lubrication=_lubrication(scene, items))
    info["contact"] = {"model": scene.contacts, "rolling_resistance": scene.rolling_resistance,
                       "contact_time": float(setup["contact_time"]),
                       "dt_contact": float(setup["dt_contact"]),
                       "limited_by": setup["contact_time_pair"], "impact_speed": float(impact),
                       "materials": setup["materials"], "walls": len(walls),
                       "stiffness_scale": scene.contact_stiffness_scale}
    if scene.grain_lubrication != "none":
        mu, cutoff, wall_cutoff, min_gap, _ = setup["lubrication"]
        info["contact"]["lubrication"] = {
            "model": scene.grain_lubrication, "mu": float(mu), "cutoff": float(cutoff),
            "wall_cutoff": float(wall_cutoff), "min_gap_over_rstar": float(min_gap)}
    if scene.contact_stiffness_scale != 1.0:
        info["warnings"].append(setup["softening_warning"])
    return setup


def _lubrication(scene, items):
    """(mu, pair cutoff, wall cutoff, min_gap / a*) of grain_lubrication = 'squeeze', None
    for 'none'; the correction's geometry is the disks' and spheres' (a level-set grain has
    no a*). scene.lubrication_cutoff: None (LUBRICATION_CUTOFF_DP), one gap (m) for both
    partners, or {"grain": m, "wall": m}."""
    if scene.grain_lubrication == "none":
        return None
    default = LUBRICATION_CUTOFF_DP[scene.dim]
    declared = scene.lubrication_cutoff
    if declared is None:
        cutoffs = {k: v * scene.dp for k, v in default.items()}
    elif isinstance(declared, dict):
        cutoffs = dict(declared)
    else:
        cutoffs = {"grain": declared, "wall": declared}
    wrong = ([f"missing {k!r}" for k in ("grain", "wall") if k not in cutoffs]
             + [f"unknown {k!r}" for k in cutoffs if k not in ("grain", "wall")]
             + [f"{k!r} is {c!r}" for k, c in cutoffs.items()
                if isinstance(c, bool) or not isinstance(c, numbers.Real)
                or not (math.isfinite(c) and c > 0)])
    if wrong:
        raise SceneError(f"lubrication_cutoff={declared!r} ({'; '.join(wrong)}): the gap (m) "
                         f"below which the squeeze correction acts must be finite and > 0, "
                         f"one for both partners or {{'grain': m, 'wall': m}} (None: "
                         f"{default['grain']:g} dp between grains and {default['wall']:g} dp "
                         f"from a wall in {scene.dim}D)")
    if not (isinstance(scene.lubrication_min_gap, (int, float))
            and 0 < scene.lubrication_min_gap < 1):
        raise SceneError(f"lubrication_min_gap={scene.lubrication_min_gap!r}: the smallest "
                         f"gap the squeeze force sees, as a fraction of the pair's reduced "
                         f"radius, must be in (0, 1) (a roughness; 0.01 by default)")
    mu = scene.fluid.rho0 * scene.fluid.nu
    if not mu > 0:
        raise SceneError(f"grain_lubrication={scene.grain_lubrication!r} with fluid nu = "
                         f"{scene.fluid.nu}: the squeeze force needs a viscous fluid")
    shaped = [it["name"] for it in items if it["kind"] != "sphere" and it["radius"] > 0]
    if shaped:
        raise SceneError(f"grain_lubrication={scene.grain_lubrication!r} is the squeeze "
                         f"film of disks and spheres; grains {shaped[:5]} have other shapes "
                         f"(set grain_lubrication = 'none', or use disks or spheres)")
    return (mu, float(cutoffs["grain"]), float(cutoffs["wall"]),
            float(scene.lubrication_min_gap))


def _vector_fn(declared, dim):
    """t -> lab 3-vector (y zeroed in 2D) of a 3-vector or callable."""
    mask = np.array([1.0, 0.0, 1.0]) if dim == 2 else np.ones(3)
    if callable(declared):
        return lambda t: np.asarray(declared(t), float) * mask
    value = np.asarray(declared, float) * mask
    return lambda t: value


def _wall_velocity_fn(declared, at, dim):
    """None for a wall without this velocity, else t -> (dim,) velocity."""
    if declared is None:
        return None
    return lambda t: project(at(t), dim)


def _extent_along(points, direction):
    """Extent of `points` projected on the unit `direction`: invariant under rotating and
    mirroring the points with the direction, unlike the bounding box's extent."""
    along = points @ direction
    return float(along.max() - along.min())


def _check_walls_in_domain(scene, wpos, wid, dlo, dhi, periodic):
    """A user-given domain must hold every wall particle: the neighbour grid would clamp
    the ones outside into its edge cells, silently. Periodic columns take the periodic
    range, inside which the walls are generated, so they are not checked."""
    out = np.any(((wpos < dlo) | (wpos > dhi)) & ~periodic, axis=1)
    if not out.any():
        return
    first = int(wid[out][0])
    wall = scene.walls[first]
    bad = wpos[out & (wid == first)]
    layers = wall_layers(scene, wall)
    raise SceneError(
        f"wall '{wall.name}' ({wall.shape.describe()}): {len(bad)} of its particles lie "
        f"outside scene.domain {dlo.tolist()} - {dhi.tolist()}, e.g. at "
        f"{np.round(bad[0], 9).tolist()}; its particles fill the solid {layers} layers "
        f"({layers * scene.dp:g} m) behind the surface, so extend scene.domain at least that "
        f"far beyond the wall surface, or set scene.domain = None to choose it automatically")


def choose_sound_speed(scene, fpos, gravity, body, periodic, wall_surface=None,
                       grain_speed=0.0, initial_speed=0.0, dry=False):
    """c0 = max(10 U, sqrt(nu U/(L delta)), sqrt(F L/delta)), delta = 0.01 (Morris et al.
    1997), with U the velocity scale and L the length scale; a given c0 must be >= 10 U.

    The gravity estimate of U is the free-fall speed sqrt(2 |g| H) (Bernoulli), g without
    its periodic components (those drive the flow like a body force). H is the largest drop
    open to the fluid along g: the fluid's extent projected on g (+ dp, so an axis-aligned
    column gives its height) plus the drop from the fluid's bottom to the lowest point of
    a wall surface (`wall_surface`, points on the walls) where that lies below: a block on
    a slope can slide to its foot. Projections keep U unchanged when the scene is rotated
    or mirrored (the bounding box's extent is not).
    """
    fluid = scene.fluid
    dp = scene.dp
    ext = fpos.max(axis=0) - fpos.min(axis=0) + dp
    nonper = ext[~periodic] if (~periodic).any() else ext
    length = scene.length_scale or float(nonper.min())
    g_np = np.where(periodic, 0.0, gravity)
    drive = np.where(periodic, gravity, 0.0) + body
    gn = float(np.linalg.norm(g_np))
    height, height_source = 0.0, "no gravity off the periodic axes"
    if gn > 0:
        ghat = g_np / gn
        height, height_source = _extent_along(fpos, ghat) + dp, "fluid extent along g"
        if wall_surface is not None and len(wall_surface):
            # added as the drop below the fluid's bottom surface (dp/2 below its lowest
            # particle), which is exactly 0 on a floor, so a tank's c0 does not move
            fluid_bottom = float((fpos @ ghat).max()) + 0.5 * dp
            below = float((wall_surface @ ghat).max()) - fluid_bottom
            if below > 0:
                height += below
                height_source = "fluid top to lowest wall surface along g"
    if scene.velocity_scale is not None:
        u = float(scene.velocity_scale)
        source = "given"
    else:
        candidates = {"gravity": math.sqrt(2.0 * gn * height)}
        if fluid.nu > 0:
            candidates["body_force"] = float(np.linalg.norm(drive)) * length ** 2 / (2.0 * fluid.nu)
        speeds = [np.linalg.norm(w.velocity_at(t) + w.surface_velocity_at(t)) for w in scene.walls
                  for t in np.linspace(0.0, scene.t_end, 11)]
        candidates["walls"] = max(speeds, default=0.0)
        candidates["grains"] = float(grain_speed)
        candidates["initial"] = max((np.linalg.norm(r.velocity) for r in scene.fluid_regions
                                     if not callable(r.velocity)), default=0.0)
        candidates["initial"] = max(candidates["initial"], float(initial_speed))
        source = max(candidates, key=candidates.get)
        u = candidates[source]
        if u <= 0 and dry:
            u, source = 1.0, "none needed (a dry scene: c0 is unused)"
        if u <= 0:
            raise SceneError("the scene has no velocity scale (no gravity, body force, wall "
                             "motion or initial velocity): set scene.velocity_scale or "
                             "fluid.c0")
    force = float(np.linalg.norm(gravity + body))
    needs = {"mach": 10.0 * u,
             "viscous": math.sqrt(fluid.nu * u / (length * DELTA)),
             "body_force": math.sqrt(force * length / DELTA)}
    if fluid.c0 is None:
        c0 = max(needs.values())
        why = max(needs, key=needs.get)
    else:
        c0 = float(fluid.c0)
        why = "given"
        if c0 < 10.0 * u:
            raise SceneError(f"fluid c0={c0:g} m/s is below 10 x the scene's velocity scale "
                             f"U={u:.4g} m/s ({source}): weak compressibility needs c0 >= "
                             f"{10 * u:.4g}; raise c0 or set c0=None to choose it")
    return {"c0": c0, "c0_reason": why, "velocity_scale": u, "velocity_source": source,
            "height_scale": height, "height_source": height_source, "length_scale": length,
            "reynolds": u * length / fluid.nu if fluid.nu > 0 else math.inf,
            "c0_criteria": needs}
