"""The time stepper: one step of the chosen integration scheme as a short, fixed list of
passes, the variable time step with its three criteria (METHOD.md section 4) and the
diagnosis of a run that goes unstable.

Schemes (by name, `StepParams.integrator`):
  symplectic (default; METHOD.md section 3, the paper's scheme), two force evaluations:
    sort -> rates(n) -> dt -> predictor -> rates(n+1/2) -> corrector -> shifting -> check
  verlet (Verlet 1967 with an Euler step every `verlet_euler_every` steps; Monaghan 1992,
    DualSPHysics's default), one force evaluation:
    sort -> rates(n) -> dt -> update -> shifting -> check
where rates = [prescribed wall velocity -> mDBC -> EOS -> pair pass -> body forces]; with
rigid bodies (grains), predictor and corrector also advance the bodies (bodies/rigid.py)
with that stage's force and torque and place their particles. With `mdbc_refit` =
'step' (the default) the corrector's rates do not refit mDBC: they extrapolate the
predictor's fit over the half step and refresh the surface velocity of the no-slip term
(walls/mdbc.py). The neighbour cells
are built once per step at r^n and reused at r^{n+1/2}; the cell size carries a margin
(`CELL_MARGIN`) that covers the half-step displacement, which is checked. Rates computed
by `Simulation.run` before the first step (for frame 0) are reused, not recomputed.

What a scene does not hold costs nothing: solids out of the fluid's reach are skipped by
every pass (neighbours.py), static walls are sorted once and never integrated, the mDBC
pass runs only with mDBC walls, and the pair pass is compiled for the scene's variant.
"""
import math
import time
from dataclasses import dataclass

import numba
import numpy as np

from . import integrate as ig
from .bodies.coupling import reduce_chunks, solid_arms
from .bodies.motion import RigidBodies
from .bodies.rigid import lab_columns
from .fluid.eos import pressure_pass
from .fluid.interaction import Variant, make_pair_params, pair_pass
from .kinds import FLUID, WALL_DBC, WALL_MDBC
from .models import REGISTRY
from .neighbours import (bin_particles, compact_active, counting_sort, gather_2d, make_grid,
                         mark_solids_near_fluid, reorder, uniform_bounds, weighted_bounds)
from .state import PERSISTENT
from .walls.mdbc import mdbc_pass, mdbc_refresh_pass

CELL_MARGIN = 0.05   # cell size = 2h (1 + margin)
MACH_WARN = 0.25     # fluid faster than this x c0 is reported (weak compressibility strained)
# A run stops on Mach only when the excess is not a splash: more than MACH_STOP_FRACTION
# of the fluid above MACH_WARN c0 (density errors ~ M^2/2 > 3 % in a sizeable part of the
# flow, where a splash or an impact jet is a few particles) for MACH_STOP_STEPS
# consecutive steps (sound crosses ~4h meanwhile: the density field has felt it).
MACH_STOP_FRACTION = 0.05
MACH_STOP_STEPS = 20
# a scene with grains and no fluid steps this many contact time steps at a time (the
# contacts are sub-cycled inside; particles, output and checks once per step)
DRY_SUBSTEPS = 100
INTEGRATORS = ("symplectic", "verlet")


class SimulationUnstable(RuntimeError):
    """A run stopped because its state became unphysical; the message is the diagnosis."""

    def __init__(self, message, diagnosis):
        super().__init__(message)
        self.diagnosis = diagnosis


# div r below which a particle lies on the free surface (Lind et al. 2012; DualSPHysics's
# ShiftTFS); a complete support gives div r = dim
SURFACE_DIV = {2: 1.5, 3: 2.75}


@dataclass
class StepParams:
    dim: int
    dp: float
    h: float
    rho0: float
    c0: float
    tait_b: float
    gamma: float
    nu: float
    gravity: np.ndarray
    body_force: np.ndarray
    domain_lo: np.ndarray
    domain_hi: np.ndarray
    periodic: np.ndarray
    ddt_gravity: np.ndarray = None  # gravity of the hydrostatic part of the DDT (None: gravity)
    eta2_visc: float = 1e-4     # regulariser of the laminar term, units of h^2
    art_alpha: float = 0.0
    delta_phi: float = 0.1
    # density diffusion by its models.REGISTRY name ("none" also where delta_phi <= 0)
    diffusion: str = "fourtakas"
    shifting: bool = False
    shift_a: float = 0.5
    shift_model: str = "lind"   # "lind" (Lind et al. 2012) or "skillen" (Skillen et al. 2013)
    shift_surface_div: float = None  # div r below which shifting spares a particle;
    # None: the free surface's (SURFACE_DIV, the 'surface' treatment)
    shift_band: float = 0.0     # > 0: also spare particles this close to a surface particle
    shift_density: bool = False  # count the shift in the density (shifting_continuity)
    shift_taylor: bool = False   # and carry the velocity to the shifted position
    cfl: float = 0.2
    visc_lambda: float = 1.0
    dt_viscous: bool = True
    dt_fixed: float = 0.0
    density_band: float = 0.3
    dt_collapse: float = 1e-3
    wall_velocity: tuple = ()   # one callable t -> (dim,) velocity (or None) per wall
    wall_surface_velocity: tuple = ()   # the same for the sliding velocity of its surface
    integrator: str = "symplectic"
    renormalised_laplacian: bool = False   # viscosity 'laminar_renormalised'
    verlet_euler_every: int = 40   # DualSPHysics's VerletSteps default
    mdbc_refit: str = "step"       # models.REGISTRY["mdbc_refit"]: fit per step or per stage
    # bodies after the walls (grains): names, and per body the constant external force
    # (nb, 3) (gravity, and the body force's pressure-gradient share rho0 V f)
    body_names: tuple = ()
    body_external: np.ndarray = None
    # prescribed grains: (body row, t -> (3,) velocity or None, t -> (3,) angular velocity
    # or None)
    body_prescribed: tuple = ()
    # contacts between grains and with walls (bodies/contact.py contact_setup), or None
    contact_setup: dict = None
    grain_pressure: str = "fluid_pairs"   # models.REGISTRY["grain_pressure"]
    grain_lubrication: str = "none"       # models.REGISTRY["grain_lubrication"] (contacts)

    def __post_init__(self):
        if self.shift_surface_div is None:
            self.shift_surface_div = SURFACE_DIV[self.dim]

    @property
    def variant(self):
        diffusion = "none" if self.delta_phi <= 0 else self.diffusion
        return Variant(self.dim, self.nu > 0, self.art_alpha > 0, diffusion, bool(self.shifting),
                       bool(self.renormalised_laplacian and self.nu > 0),
                       self.body_external is not None,    # grains: body_table's rows
                       self.grain_pressure if self.body_external is not None
                       else "fluid_pairs")


def fluid_first(kind):
    """Stable permutation that puts fluid particles first (the layout every pass assumes)."""
    return np.argsort(kind != FLUID, kind="stable")


class Stepper:
    def __init__(self, params: StepParams, state):
        if params.integrator not in INTEGRATORS:
            raise ValueError(f"integrator={params.integrator!r} is not known; choose one of "
                             f"{list(INTEGRATORS)}")
        self.p = p = params
        self.state = state
        self.grid = make_grid(p.domain_lo, p.domain_hi, 2.0 * p.h * (1.0 + CELL_MARGIN),
                              p.periodic)
        a = state.arrays
        if p.integrator == "verlet":
            a.setdefault("vel_prev", a["vel"].copy())
            a.setdefault("rho_prev", a["rho"].copy())
        self.persistent = tuple(k for k in PERSISTENT + ("vel_prev", "rho_prev") if k in a)
        kind = a["kind"]
        self.n_fluid = nf = int(np.count_nonzero(kind == FLUID))
        if np.any(kind[:nf] != FLUID):
            order = fluid_first(kind)
            # (per-particle arrays; the solids' own records, e.g. mdbc_fit, are made after)
            state.arrays = {k: np.ascontiguousarray(v[order]) for k, v in a.items()
                            if v.shape[0] == state.n}
            a = state.arrays
        n, dim = state.n, state.dim
        self._fit_spare = None
        if np.any(kind == WALL_MDBC):
            self._ensure_fit_record()
        self._spare = {k: np.empty_like(a[k]) for k in self.persistent}
        ncells = self.grid.ncells
        self.cell_of = np.zeros(n, dtype=np.int64)
        self.fluid_start = np.zeros(ncells + 1, dtype=np.int64)
        self.solid_start = np.full(ncells + 1, nf, dtype=np.int64)
        self._fill = np.zeros(ncells, dtype=np.int64)
        self.order = np.arange(n, dtype=np.int64)
        self.press = np.zeros(n)
        self.inv_rho = np.ones(n)
        self.acc = np.zeros((n, dim))
        self.drho = np.zeros(n)
        self.gradc = np.zeros((n, dim))
        self.divr = np.zeros(n)
        self.band_div = np.zeros(n) if self.p.shift_band > 0 else None
        self.shift = np.zeros((n, dim)) if self.p.shift_density else None
        # zero rows where unused: the kernel takes the array either way
        self.shift_dvel = np.zeros((n if self.p.shift_taylor else 0, dim))
        self.pos_n = np.zeros((n, dim))
        self.vel_n = np.zeros((n, dim))
        self.rho_n = np.zeros(n)
        self.bad = np.zeros(n, dtype=np.int8)
        n_solid = n - nf
        self.near = np.zeros(n_solid, dtype=np.uint8)
        self.active = np.zeros(n_solid, dtype=np.int64)
        self.active_mdbc = np.zeros(n_solid, dtype=np.int64)
        self.n_active = 0
        self.n_active_mdbc = 0
        self.work = np.ones(n, dtype=np.int64)
        self.chunk_max = np.zeros((0, 2))   # per-thread maxima of the last pair pass
        self._cum_work = np.zeros(n, dtype=np.int64)
        self.timings = {"neighbours": 0.0, "interaction": 0.0, "integration": 0.0}
        self.bodies = RigidBodies(p, state, nf, self.grid, self.timings)
        self.n_bodies = self.bodies.n
        # the pair pass's per-thread (force, torque) rows of every body (interaction.py)
        self.body_buf = np.zeros((0, self.n_bodies, 6))
        self.has_grains, self.bodies_move = self.bodies.has_grains, self.bodies.move
        # grains' solids: lever arms r - X for the torque (coupling.solid_arms)
        self.arm = np.zeros((n if self.has_grains else 1, 3))
        if self.has_grains:
            self.timings["bodies"] = 0.0   # force sums, Newton-Euler, particle placement
        self.has_mdbc = bool(np.any(kind == WALL_MDBC))
        self.has_dbc = bool(np.any(kind == WALL_DBC))
        self.walls_move = any(f is not None for f in p.wall_velocity) and n_solid > 0
        self.solids_move = self.walls_move or self.bodies_move
        self.surfaces_slide = any(f is not None for f in p.wall_surface_velocity) and n_solid > 0
        self._solids_sorted = False
        self._solid_order_identity = False
        self.rates_fresh = False
        self._pair = pair_pass(p.variant)
        self._mdbc = mdbc_pass(dim) if self.has_mdbc else None
        self._mdbc_refresh = mdbc_refresh_pass(dim) if self.has_mdbc else None
        # d(rho_b, v_g)/dt of each mDBC particle from its last two fits, and the fits' time
        self.mdbc_rate = np.zeros((n - nf if self.has_mdbc else 0, dim + 1))
        self._fit_time = None
        self._refit_corrector = True
        if p.mdbc_refit not in REGISTRY["mdbc_refit"]:
            raise ValueError(f"mdbc_refit={p.mdbc_refit!r}: one of {list(REGISTRY['mdbc_refit'])}")
        self._pair_params = make_pair_params(
            p.h, p.rho0, p.c0, p.tait_b, p.gamma, p.nu, p.eta2_visc, p.art_alpha, p.delta_phi,
            p.gravity, p.body_force, p.gravity if p.ddt_gravity is None else p.ddt_gravity)
        self.dt_initial = None
        self.last_dt = None
        self.limiter = None
        self.dt_criteria = {}
        self.force_evaluations = 0
        self.mach = {"max_mach": 0.0, "steps_over": 0, "first_time": None,
                     "max_particles_over": 0, "consecutive": 0}
        self._surface_table = np.zeros((self.n_bodies, dim))
        if self.surfaces_slide and not self.walls_move:
            self._set_solid_velocity(state.time)   # DBC walls show it from the start
        if self.has_grains:
            self.bodies.place()

    def _ensure_fit_record(self):
        """The mDBC fit record of the solids (walls/mdbc.py), fresh where a state (or an
        older checkpoint) has none."""
        a, nf = self.state.arrays, self.n_fluid
        if "mdbc_fit" not in a:
            fit = np.zeros((self.state.n - nf, self.state.dim + 2))
            fit[:, -1] = -1.0                  # no fit yet (walls/mdbc.py _record_fit)
            a["mdbc_fit"] = fit
        self._fit_spare = np.empty_like(a["mdbc_fit"])

    def carried(self):
        """What a checkpoint keeps of the stepper besides the state: the pair pass's chunk
        weights (each item's work in the last pass). The body forces are summed per chunk,
        so a resumed run must split the first pass as the uninterrupted one did to add
        them in the same order (with the same thread count: the chunks are per thread)."""
        return {"pair_work": self.work}

    def restore_carried(self, carried):
        """Take back what carried() gave; a checkpoint without it (older) keeps the
        uniform weights, which differ from the run's only in round-off."""
        work = carried.get("pair_work")
        if work is not None and work.shape == self.work.shape:
            self.work[:] = work

    def state_replaced(self):
        """Call after the state's arrays were replaced (restart): re-sort everything."""
        if self.has_mdbc:
            self._ensure_fit_record()
        self._solids_sorted = False
        self.rates_fresh = False
        contacts = self.bodies.contacts
        if contacts is not None and "pair_start" not in self.state.bodies:
            # a checkpoint written before contacts existed: start their state afresh
            contacts.reset_state()
            contacts.evaluate(0.0, self.bodies._wall_contact_velocity(self.state.time))
        if contacts is not None and "lubrication_force" not in self.state.bodies:
            # a checkpoint from before the lubrication model: none was acting
            self.state.bodies["lubrication_force"] = np.zeros((self.n_bodies, 3))
        if self.has_grains:
            self.bodies.place()

    # -- chunks -------------------------------------------------------------------
    def _chunks(self, n):
        return uniform_bounds(n, numba.get_num_threads())

    def _item_chunks(self):
        """Pair-pass chunks weighted by the work each item did in the last pass."""
        n_items = self.n_fluid + self.n_active
        cum = self._cum_work[:n_items]
        np.cumsum(self.work[:n_items], out=cum)
        return weighted_bounds(cum, numba.get_num_threads())

    # -- passes ---------------------------------------------------------------
    def sort(self):
        """Order fluid (and moving solids) by cell, then find the solids in the fluid's
        reach: within 2h (1 + CELL_MARGIN) at r^n, so within 2h of some fluid particle
        at r^{n+1/2} too (each moves < CELL_MARGIN h per half step, a pair < 2 x that);
        the stencil of cells >= h (1 + CELL_MARGIN) wide covers that reach."""
        t0 = time.perf_counter()
        a = self.state.arrays
        g = self.grid
        nf, n = self.n_fluid, self.state.n
        bin_particles(a["pos"], 0, nf, g.lo, g.cell_size, g.ncell, self.cell_of)
        counting_sort(self.cell_of, 0, nf, self.order, self.fluid_start, self._fill)
        resort_solids = n > nf and (self.solids_move or not self._solids_sorted)
        if resort_solids:
            bin_particles(a["pos"], nf, n, g.lo, g.cell_size, g.ncell, self.cell_of)
            counting_sort(self.cell_of, nf, n, self.order, self.solid_start, self._fill)
            self._solids_sorted = True
            self._solid_order_identity = False
        elif n > nf and not self._solid_order_identity:
            # static solids keep their (already sorted) order: identity, set once
            self.order[nf:] = np.arange(nf, n)
            self._solid_order_identity = True
        fit = a.get("mdbc_fit")
        self.state.arrays, self._spare = reorder({k: a[k] for k in self.persistent},
                                                 self.order, self._spare)
        a = self.state.arrays
        if fit is not None:
            if resort_solids:      # the solids' own rows follow their permutation
                gather_2d(fit, self.order[nf:] - nf, self._fit_spare)
                fit, self._fit_spare = self._fit_spare, fit
            a["mdbc_fit"] = fit
        if n > nf:
            reach = 2.0 * self.p.h * (1.0 + CELL_MARGIN)
            mark_solids_near_fluid(a["pos"], nf, g.stencil, self.fluid_start, reach,
                                   self._chunks(n - nf), self.near)
            self.n_active, self.n_active_mdbc = compact_active(
                self.near, nf, a["kind"], WALL_MDBC, self.active, self.active_mdbc)
            # solids out of reach get no density rate this step (nor force: none of their
            # pairs is in reach)
            self.drho[nf:] = 0.0
        self.rates_fresh = False
        self.timings["neighbours"] += time.perf_counter() - t0

    def wall_velocities(self, t, functions=None):
        """(n_bodies, dim) table of the walls' motion at t (or of `functions`)."""
        table = np.zeros((self.n_bodies, self.p.dim))
        for i, f in enumerate(self.p.wall_velocity if functions is None else functions):
            if f is not None:
                table[i] = f(t)
        return table

    def _set_solid_velocity(self, t):
        """Wall particles take their wall's motion; the surface table (motion + sliding
        velocity) is what DBC walls show the viscous term and mDBC's no-slip uses."""
        a = self.state.arrays
        motion = self.wall_velocities(t)
        self._surface_table = motion + self.wall_velocities(t, self.p.wall_surface_velocity)
        ig.set_solid_velocity(self.n_fluid, self.state.n, a["wall_id"],
                              self.state.bodies["rigid"], motion, self._surface_table,
                              self.walls_move, a["vel"], a["vel_visc"])

    def rates(self, t, refit=True):
        """Everything the right-hand side needs at time t, then the pair pass. refit=False
        (the symplectic corrector with mdbc_refit = 'step') does not refit mDBC: it
        extrapolates each solid's last fit to t and refreshes the surface velocity of the
        no-slip term (walls/mdbc.py)."""
        t0 = time.perf_counter()
        a = self.state.arrays
        p = self.p
        g = self.grid
        nf = self.n_fluid
        b = self.state.bodies
        if self.walls_move or self.surfaces_slide:
            self._set_solid_velocity(t)
        self.bodies.set_surface_velocities(self._surface_table)
        if self.n_active_mdbc and (refit or self._fit_time is None):
            self.mdbc_fit(t)
        elif self.n_active_mdbc:
            self._mdbc_refresh(a["pos"], a["vel_visc"], a["rho"], a["mdbc_fit"],
                               self.mdbc_rate, t - self._fit_time, nf, p.rho0, a["normal"],
                               a["noslip"], a["wall_id"], self._surface_table, b["centre"],
                               b["omega"], self.active_mdbc, self._chunks(self.n_active_mdbc),
                               g.lo, g.hi, g.periodic)
        pressure_pass(a["rho"], p.rho0, p.tait_b, p.gamma, nf, self.active, self.n_active,
                      self.press, self.inv_rho)
        if self.has_grains:
            solid_arms(self.active, self.n_active, a["wall_id"], a["pos"], b["centre"],
                       g.periodic, g.lo, g.hi, self.arm)
        self.pair_pass()
        # the fluid's force and torque on every body, into the body table
        reduce_chunks(self.body_buf, b["force"], b["torque"])
        self.force_evaluations += 1
        self.rates_fresh = True
        self.timings["interaction"] += time.perf_counter() - t0
        if self.has_grains:
            self.bodies.add_spin_drag(self.active, self.n_active)

    def mdbc_fit(self, t):
        """The mDBC ghost fit of the active mDBC solids at time t (walls/mdbc.py)."""
        a, g, p, b, nf = self.state.arrays, self.grid, self.p, self.state.bodies, self.n_fluid
        # particles with no fit before t have no rate: the corrector then refits too
        # (decided from the checkpointed record, so a restart takes the same path, also
        # from the checkpoint of frame 0, whose fit is at t itself)
        t_fit = a["mdbc_fit"][self.active_mdbc[:self.n_active_mdbc] - nf, -1]
        self._refit_corrector = bool(((t_fit < 0.0) | (t_fit >= t)).any())
        self._mdbc(a["pos"], a["vel"], a["vel_visc"], a["mdbc_fit"], self.mdbc_rate, t, nf,
                   a["rho"], a["mass"], a["normal"], a["noslip"], a["wall_id"],
                   self._surface_table, b["centre"], b["omega"], self.active_mdbc,
                   self._chunks(self.n_active_mdbc), self.fluid_start, g.stencil, g.lo, g.hi,
                   g.periodic, p.h, p.rho0)
        self._fit_time = t

    def pair_pass(self):
        """The fused pair pass over the fluid and the active solids (fluid/interaction.py),
        with chunks weighted by the last pass's work."""
        a, g = self.state.arrays, self.grid
        bounds = self._item_chunks()
        if self.chunk_max.shape[0] != bounds.size - 1:
            self.chunk_max = np.zeros((bounds.size - 1, 2))
            self.body_buf = np.zeros((bounds.size - 1, self.n_bodies, 6))
        self._pair(a["pos"], a["vel"], a["vel_visc"], a["rho"], self.inv_rho, self.press, a["mass"],
                   a["kind"], self.n_fluid, self.active, bounds, self.fluid_start,
                   self.solid_start, g.stencil, self._pair_params, self.acc, self.drho,
                   self.gradc, self.divr, a["wall_id"], self.arm, self.bodies.modelled,
                   self.near, self.body_buf, self.work,
                   self.chunk_max)

    def time_step(self):
        """dt = C_CFL min(dt1, dt2, dt3) (supplement S.3-S.4); records the limiter."""
        p = self.p
        amax = math.sqrt(float(self.chunk_max[:, 0].max()))
        vmax = float(self.chunk_max[:, 1].max())
        crit = {
            "force": math.sqrt(p.h / amax) if amax > 0 else math.inf,
            "acoustic": p.h / (p.c0 + vmax),
        }
        if p.dt_viscous and p.nu > 0:
            crit["viscous"] = 0.5 * p.h * p.h / (p.nu * p.visc_lambda)
        if not math.isfinite(amax) or not math.isfinite(vmax):
            self._fail("non-finite acceleration or velocity in the rates", "nonfinite_rates",
                       None)
        contacts = self.bodies.contacts
        if contacts is not None:
            # reported beside dt1-dt3; contacts are sub-cycled below it, not limiting dt
            crit["contact"] = contacts.time_step(self.bodies.max_speed())
        self.dt_criteria = crit
        if contacts is not None and self.n_fluid == 0:
            self.limiter = "fixed" if p.dt_fixed > 0 else "contact"
            return p.dt_fixed if p.dt_fixed > 0 else DRY_SUBSTEPS * crit["contact"]
        if p.dt_fixed > 0:
            self.limiter = "fixed"
            return p.dt_fixed
        fluid = {k: v for k, v in crit.items() if k != "contact"}
        self.limiter = min(fluid, key=fluid.get)
        return p.cfl * crit[self.limiter]

    # -- one step ---------------------------------------------------------------
    def step(self):
        t0 = time.perf_counter()
        passes0 = self._pass_seconds()
        t = self.state.time
        if self.n_fluid == 0 and self.bodies.contacts is not None:
            return self._dry_step(t, t0, passes0)
        if not self.rates_fresh:
            self.sort()
            self.rates(t)
        dt = self.time_step()
        if self.dt_initial is None:
            self.dt_initial = dt
        elif dt < self.p.dt_collapse * self.dt_initial:
            self._fail(f"time step collapsed to {dt:.3e} s (started at {self.dt_initial:.3e} s), "
                       f"limited by the {self.limiter} criterion", "dt_collapse", None)
        if self.p.integrator == "verlet":
            self._verlet(t, dt)
        else:
            self._symplectic(t, dt)
        self.rates_fresh = False
        passes = self._pass_seconds() - passes0
        self.timings["integration"] += time.perf_counter() - t0 - passes
        return dt

    def _dry_step(self, t, t0, passes0):
        """A scene of grains without fluid: no SPH pass, the grains' velocity Verlet
        sub-steps over DRY_SUBSTEPS contact time steps (or dt_fixed)."""
        p = self.p
        crit = {"contact": self.bodies.contacts.time_step(self.bodies.max_speed())}
        self.dt_criteria = crit
        self.limiter = "fixed" if p.dt_fixed > 0 else "contact"
        dt = p.dt_fixed if p.dt_fixed > 0 else DRY_SUBSTEPS * crit["contact"]
        if self.dt_initial is None:
            self.dt_initial = dt
        self.bodies.advance_dry(t, dt)
        self.state.time = t + dt
        self.state.step += 1
        self.last_dt = dt
        self.rates_fresh = False
        b = self.state.bodies
        bad = ~(np.isfinite(b["centre"]).all(axis=1) & np.isfinite(b["vel"]).all(axis=1))
        if bad.any():
            names = [self.bodies.name(int(r)) for r in np.flatnonzero(bad)[:5]]
            self._fail(f"non-finite position or velocity of grains {names} (the contact "
                       f"time step {crit['contact']:.3e} s; a fixed dt_fixed = {p.dt_fixed:g} "
                       f"s above it is unstable)", "nonfinite_grains", None)
        self._check_walls_in_domain()
        passes = self._pass_seconds() - passes0
        self.timings["integration"] += time.perf_counter() - t0 - passes
        return dt

    def _pass_seconds(self):
        tm = self.timings
        return tm["neighbours"] + tm["interaction"] + tm.get("bodies", 0.0)

    def _symplectic(self, t, dt):
        st = self.state
        a = st.arrays
        p = self.p
        nf, n = self.n_fluid, st.n
        fb = self._chunks(nf)
        vmax2 = np.zeros(fb.size - 1)
        ig.predictor(a["pos"], a["vel"], a["rho"], self.acc, self.drho, dt, self.pos_n,
                     self.vel_n, self.rho_n, fb, vmax2)
        if self.has_dbc:
            ig.dbc_density_predictor(a["kind"], a["rho"], self.drho, dt, self.rho_n,
                                     self.active, self.n_active)
        vmax = math.sqrt(float(vmax2.max())) if vmax2.size else 0.0
        if self.walls_move:
            ig.solid_predictor(nf, n, a["wall_id"], st.bodies["rigid"], a["pos"], a["vel"], dt,
                               self.pos_n, self.vel_n)
            vmax = max(vmax, float(np.linalg.norm(self.wall_velocities(t), axis=1).max()))
        if self.bodies_move:
            vmax = max(vmax, self.bodies.max_speed())
            self.bodies.advance(t, dt, "predictor")
        if nf:
            self._check_half_step(0.5 * dt * vmax)
        self.rates(t + 0.5 * dt, refit=p.mdbc_refit == "stage" or self._refit_corrector)
        if self.walls_move:
            self._set_solid_velocity(t + dt)
            ig.solid_corrector(nf, n, a["wall_id"], st.bodies["rigid"], a["pos"], a["vel"], dt,
                               self.pos_n, self.vel_n)
        if self.bodies_move:
            self.bodies.advance(t, dt, "corrector")
        ig.corrector(a["pos"], a["vel"], a["rho"], self.acc, self.drho, dt, self.pos_n,
                     self.vel_n, self.rho_n, fb)
        if self.has_dbc:
            ig.dbc_density_corrector(a["kind"], a["rho"], self.drho, dt, p.rho0, self.rho_n,
                                     self.active, self.n_active)
        self._finish(t, dt, fb)

    def _verlet(self, t, dt):
        st = self.state
        a = st.arrays
        p = self.p
        nf, n = self.n_fluid, st.n
        fb = self._chunks(nf)
        euler = st.step % max(int(p.verlet_euler_every), 1) == 0
        vmax2 = np.zeros(fb.size - 1)
        ig.verlet_update(a["pos"], a["vel"], a["rho"], self.acc, self.drho, dt, euler,
                         a["vel_prev"], a["rho_prev"], fb, vmax2)
        if self.has_dbc:
            ig.dbc_density_verlet(a["kind"], a["rho"], self.drho, dt, euler, p.rho0,
                                  a["rho_prev"], self.active, self.n_active)
        if self.walls_move:
            # r^{n+1} = r^n + dt v^n; the velocity at n+1 is set by the next rates
            ig.solid_predictor(nf, n, a["wall_id"], st.bodies["rigid"], a["pos"], a["vel"],
                               2.0 * dt, self.pos_n, self.vel_n)
        self._finish(t, dt, fb)

    def _finish(self, t, dt, fb):
        st = self.state
        a = st.arrays
        p = self.p
        if p.shifting:
            divr = self.divr
            if self.band_div is not None:
                ig.surface_band_div(a["pos"], divr, p.shift_surface_div, p.shift_band,
                                    self.grid.stencil, self.fluid_start, fb, self.band_div)
                divr = self.band_div
            if self.shift is not None:
                skillen = p.shift_model == "skillen"
                coef = p.shift_a * p.h * dt if skillen else 0.5 * p.shift_a * p.h * p.h
                ig.shift_vectors(a["vel"], self.gradc, divr, coef, skillen,
                                 p.shift_surface_div, 0.1 * p.dp, fb, self.shift)
                ig.shift_with_density(a["pos"], a["vel"], a["vel_visc"], a["rho"],
                                      a.get("rho_prev", self.rho_n[:0]), a["mass"],
                                      self.inv_rho, self.shift, p.h, self.n_fluid,
                                      p.shift_taylor, self.grid.stencil, self.fluid_start,
                                      self.solid_start, fb, self.shift_dvel)
            elif p.shift_model == "skillen":
                ig.apply_shifting_velocity(a["pos"], a["vel"], self.gradc, divr,
                                           p.shift_a * p.h * dt, p.shift_surface_div,
                                           0.1 * p.dp, fb)
            else:
                ig.apply_shifting(a["pos"], self.gradc, divr, 0.5 * p.shift_a * p.h * p.h,
                                  p.shift_surface_div, 0.1 * p.dp, fb)
        if self.grid.periodic.any():
            last = st.n if self.solids_move else self.n_fluid
            ig.wrap_periodic(a["pos"], 0, last, self.grid.lo, self.grid.hi, self.grid.periodic)
        st.time = t + dt
        st.step += 1
        self.last_dt = dt
        self.check(fb)
        if self.solids_move:
            self._check_walls_in_domain()

    def _check_half_step(self, half_disp):
        p = self.p
        if half_disp > CELL_MARGIN * p.h:
            self._fail(f"a particle moves {half_disp / p.h:.3f} h in half a step: the flow "
                       f"is too fast for c0 = {p.c0:.4g} m/s (Mach > "
                       f"{CELL_MARGIN / (0.5 * p.cfl):.2f}); raise c0", "mach", None)

    # -- diagnosis --------------------------------------------------------------
    def check(self, fb=None):
        a = self.state.arrays
        p = self.p
        fb = self._chunks(self.n_fluid) if fb is None else fb
        counts = np.zeros((fb.size - 1, 2), dtype=np.int64)
        ig.health_check(a["pos"], a["vel"], a["rho"], p.domain_lo, p.domain_hi, p.periodic,
                        p.rho0 * (1 - p.density_band), p.rho0 * (1 + p.density_band),
                        MACH_WARN * p.c0, fb, self.bad, counts)
        broken, fast = int(counts[:, 0].sum()), int(counts[:, 1].sum())
        if broken:
            codes = {1: "nonfinite", 2: "density_band", 3: "left_domain"}
            flagged = self.bad[:self.n_fluid]
            worst = int(flagged[(flagged > 0) & (flagged < 4)].min())
            what = {1: "non-finite position, velocity or density",
                    2: f"density outside rho0 x (1 +/- {p.density_band})",
                    3: "fluid left the domain"}[worst]
            nbad = int(np.count_nonzero(flagged == worst))
            self._fail(f"{nbad} fluid particle(s) with {what}", codes[worst], self._mask(worst))
        self._track_mach(fast)

    def _check_walls_in_domain(self):
        """A moving wall that leaves the domain would be clamped into the edge cells of
        the grid and lose its neighbours: stop and say which wall."""
        a = self.state.arrays
        p = self.p
        solid = a["pos"][self.n_fluid:]
        out = np.any(((solid < p.domain_lo) | (solid > p.domain_hi)) & ~p.periodic, axis=1)
        if out.any():
            body = int(a["wall_id"][self.n_fluid:][out][0])
            mask = np.zeros(self.state.n, dtype=bool)
            mask[self.n_fluid:] = out
            if self.bodies.rigid_rows[body]:
                name = self.bodies.name(body)
                centre = self.state.bodies["centre"][body][self.bodies.cols]
                self._fail(f"grain '{name}' left the domain ({int(out.sum())} of its particles "
                           f"are outside it; its centre is at {np.round(centre, 6).tolist()}); "
                           f"enlarge scene.domain or keep the grain inside walls",
                           "grain_left_domain", mask)
            self._fail(f"moving wall {body} left the domain ({int(out.sum())} of its particles "
                       f"are outside it); enlarge scene.domain, or give the wall a "
                       f"surface_velocity instead if its surface should slide in place",
                       "wall_left_domain", mask)

    def _mask(self, code):
        mask = np.zeros(self.state.n, dtype=bool)
        mask[:self.n_fluid] = self.bad[:self.n_fluid] == code
        return mask

    def _track_mach(self, fast):
        m = self.mach
        if not fast:
            m["consecutive"] = 0
            return
        st = self.state
        m["steps_over"] += 1
        m["consecutive"] += 1
        if m["first_time"] is None:
            m["first_time"] = st.time
        m["max_particles_over"] = max(m["max_particles_over"], fast)
        mach = ig.fluid_max_speed(st.arrays["vel"], self.n_fluid) / self.p.c0
        m["max_mach"] = max(m["max_mach"], mach)
        if fast > MACH_STOP_FRACTION * self.n_fluid and m["consecutive"] >= MACH_STOP_STEPS:
            self._fail(f"{fast} fluid particles ({fast / self.n_fluid:.1%} of the fluid) have "
                       f"been faster than {MACH_WARN} c0 = {MACH_WARN * self.p.c0:.4g} m/s for "
                       f"{m['consecutive']} steps (max Mach {mach:.2f}): weak compressibility "
                       f"is broken in the bulk of the flow; raise c0", "mach", self._mask(4))


    def _fail(self, what, code, mask):
        st = self.state
        a = st.arrays
        diag = {"reason": code, "time": st.time, "step": st.step, "dt": self.last_dt,
                "limiter": self.limiter,
                "dt_criteria": {k: float(v) for k, v in self.dt_criteria.items()}}
        where = ""
        if mask is not None and mask.any():
            pts = a["pos"][mask]
            finite = pts[np.all(np.isfinite(pts), axis=1)]
            diag["n_particles"] = int(mask.sum())
            diag["particle_ids"] = a["pid"][mask][:20].tolist()
            if finite.size:
                diag["bbox_lo"] = finite.min(axis=0).tolist()
                diag["bbox_hi"] = finite.max(axis=0).tolist()
                where = f" in the box {np.round(finite.min(axis=0), 5).tolist()} - " \
                        f"{np.round(finite.max(axis=0), 5).tolist()}"
            rhos = a["rho"][mask]
            if np.isfinite(rhos).any():
                diag["rho_range"] = [float(np.nanmin(rhos)), float(np.nanmax(rhos))]
        crit = ", ".join(f"{k} {v:.3e}" for k, v in self.dt_criteria.items())
        msg = (f"simulation unstable at t = {st.time:.6g} s (step {st.step}): {what}{where}; "
               f"time step limited by '{self.limiter}' (criteria in s: {crit})")
        p = self.p
        if not p.dt_viscous and p.nu > 0 and self.last_dt:
            dt3 = 0.5 * p.h * p.h / (p.nu * p.visc_lambda)
            ratio = self.last_dt / (p.cfl * dt3)
            diag["dt_over_viscous_limit"] = ratio
            if ratio > 1:
                msg += (f". The viscous criterion dt3 is off and dt is {ratio:.2g} x what it "
                        f"allows: switch it on (dt_viscous=True)")
        raise SimulationUnstable(msg, diag)

    def wall_forces(self):
        """Force of the fluid on each body (walls first), (n_bodies, dim), from the last
        stage's pair pass."""
        return self.state.bodies["force"][:, lab_columns(self.p.dim)].copy()
