"""The time stepper: one symplectic position-Verlet step (METHOD.md section 3) as a short,
fixed list of passes, the variable time step with its three criteria (section 4) and the
diagnosis of a run that goes unstable.

Per step:
  sort by cell -> [walls -> mDBC -> EOS -> interact] at n -> dt -> predictor
  -> [walls -> mDBC -> EOS -> interact] at n+1/2 -> corrector -> shifting -> wrap -> check
The neighbour cells are built once per step at r^n and reused at r^{n+1/2}; the cell
size carries a margin (`CELL_MARGIN`) that covers the half-step displacement, which is
checked (a Mach number above ~0.25 is itself a failure of weak compressibility).
"""
import math
import time
from dataclasses import dataclass

import numpy as np

from . import integrate as ig
from .fluid.eos import pressure_pass
from .fluid.interaction import interact
from .kinds import FLUID, WALL_MDBC
from .neighbours import bin_particles, counting_sort, make_grid, reorder
from .state import PERSISTENT
from .walls.mdbc import make_scratch, mdbc_pass

CELL_MARGIN = 0.05  # cell size = 2h (1 + margin)
MACH_MAX = 0.25     # a fluid particle faster than this x c0 stops the run (c0 >= 10 U)


class SimulationUnstable(RuntimeError):
    """A run stopped because its state became unphysical; the message is the diagnosis."""

    def __init__(self, message, diagnosis):
        super().__init__(message)
        self.diagnosis = diagnosis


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
    hydrostatic_ddt: bool = True
    shifting: bool = False
    shift_a: float = 0.5
    cfl: float = 0.2
    visc_lambda: float = 1.0
    dt_viscous: bool = True
    dt_fixed: float = 0.0
    density_band: float = 0.3
    dt_collapse: float = 1e-3
    wall_velocity: tuple = ()   # one callable t -> (dim,) velocity (or None) per wall


class Stepper:
    def __init__(self, params: StepParams, state):
        self.p = params
        self.state = state
        p = params
        self.grid = make_grid(p.domain_lo, p.domain_hi, 2.0 * p.h * (1.0 + CELL_MARGIN),
                              p.periodic)
        n, dim = state.n, state.dim
        a = state.arrays
        self._spare = {k: np.empty_like(a[k]) for k in PERSISTENT}
        self.cell_of = np.zeros(n, dtype=np.int64)
        self.cell_start = np.zeros(self.grid.ncells + 1, dtype=np.int64)
        self.order = np.zeros(n, dtype=np.int64)
        self.press = np.zeros(n)
        self.acc = np.zeros((n, dim))
        self.drho = np.zeros(n)
        self.gradc = np.zeros((n, dim))
        self.divr = np.zeros(n)
        self.dtf = np.zeros(n)
        self.pos_n = np.zeros((n, dim))
        self.vel_n = np.zeros((n, dim))
        self.rho_n = np.zeros(n)
        self.bad = np.zeros(n, dtype=np.int8)
        self.n_walls = max(len(p.wall_velocity), 1)
        self.has_mdbc = bool(np.any(a["kind"] == WALL_MDBC))
        self.has_walls = bool(np.any(a["kind"] != FLUID))
        self.scratch = make_scratch(dim)
        self.dt_initial = None
        self.last_dt = None
        self.limiter = None
        self.dt_criteria = {}
        self.timings = {"neighbours": 0.0, "interaction": 0.0, "integration": 0.0}

    # -- passes ---------------------------------------------------------------
    def sort(self):
        a = self.state.arrays
        g = self.grid
        bin_particles(a["pos"], g.lo, g.cell_size, g.ncell, self.cell_of)
        counting_sort(self.cell_of, g.ncells, self.order, self.cell_start)
        self.state.arrays, self._spare = reorder({k: a[k] for k in PERSISTENT}, self.order,
                                                 self._spare)
        bin_particles(self.state.arrays["pos"], g.lo, g.cell_size, g.ncell, self.cell_of)

    def wall_velocities(self, t):
        dim = self.p.dim
        table = np.zeros((self.n_walls, dim))
        for i, f in enumerate(self.p.wall_velocity):
            if f is not None:
                table[i] = f(t)
        return table

    def rates(self, t):
        """Everything the right-hand side needs at time t, then the pair pass."""
        a = self.state.arrays
        p = self.p
        g = self.grid
        if self.has_walls:
            ig.set_wall_velocity(a["kind"], a["wall_id"], self.wall_velocities(t), a["vel"],
                                 a["vel_visc"])
        if self.has_mdbc:
            mdbc_pass(a["pos"], a["vel"], a["vel_visc"], a["rho"], a["mass"], a["kind"],
                      a["normal"], a["noslip"], g.lo, g.hi, g.cell_size, g.periodic,
                      self.cell_start, *g.tables, p.h, p.rho0, self.scratch)
        pressure_pass(a["rho"], p.rho0, p.tait_b, p.gamma, self.press)
        interact(a["pos"], a["vel"], a["vel_visc"], a["rho"], self.press, a["mass"], a["kind"],
                 g.lo, g.cell_size, self.cell_start, *g.tables,
                 p.h, p.rho0, p.c0, p.tait_b, p.gamma, p.nu, p.eta2_visc, p.art_alpha, p.delta_phi,
                 p.hydrostatic_ddt, p.gravity, p.body_force,
                 p.gravity if p.ddt_gravity is None else p.ddt_gravity,
                 self.acc, self.drho, self.gradc, self.divr, self.dtf)

    def time_step(self):
        """dt = C_CFL min(dt1, dt2, dt3) (supplement S.3-S.4); records the limiter."""
        p = self.p
        amax = ig.fluid_max_accel(self.state.arrays["kind"], self.acc)
        vmax = float(self.dtf.max()) if self.dtf.size else 0.0
        crit = {
            "force": math.sqrt(p.h / amax) if amax > 0 else math.inf,
            "acoustic": p.h / (p.c0 + vmax),
        }
        if p.dt_viscous and p.nu > 0:
            crit["viscous"] = 0.5 * p.h * p.h / (p.nu * p.visc_lambda)
        if not math.isfinite(amax) or not math.isfinite(vmax):
            self._fail("non-finite acceleration or velocity in the rates", "nonfinite_rates",
                       None)
        self.dt_criteria = crit
        if p.dt_fixed > 0:
            self.limiter = "fixed"
            return p.dt_fixed
        self.limiter = min(crit, key=crit.get)
        return p.cfl * crit[self.limiter]

    # -- one step ---------------------------------------------------------------
    def step(self):
        st = self.state
        p = self.p
        t = st.time
        t0 = time.perf_counter()
        self.sort()
        t1 = time.perf_counter()
        self.rates(t)
        t2 = time.perf_counter()
        dt = self.time_step()
        if self.dt_initial is None:
            self.dt_initial = dt
        elif dt < p.dt_collapse * self.dt_initial:
            self._fail(f"time step collapsed to {dt:.3e} s (started at {self.dt_initial:.3e} s), "
                       f"limited by the {self.limiter} criterion", "dt_collapse", None)
        a = st.arrays
        ig.predictor(a["kind"], a["pos"], a["vel"], a["rho"], self.acc, self.drho, dt,
                     self.pos_n, self.vel_n, self.rho_n)
        half_disp = 0.5 * dt * ig.max_speed(self.vel_n)
        if half_disp > CELL_MARGIN * p.h:
            self._fail(f"a particle moves {half_disp / p.h:.3f} h in half a step: the flow "
                       f"is too fast for c0 = {p.c0:.4g} m/s (Mach > {CELL_MARGIN / (0.5 * p.cfl):.2f}); "
                       f"raise c0", "mach", None)
        t3 = time.perf_counter()
        self.rates(t + 0.5 * dt)
        t4 = time.perf_counter()
        if self.has_walls:
            ig.set_wall_velocity(a["kind"], a["wall_id"], self.wall_velocities(t + dt),
                                 a["vel"], a["vel_visc"])
        ig.corrector(a["kind"], a["pos"], a["vel"], a["rho"], self.acc, self.drho, dt, p.rho0,
                     self.pos_n, self.vel_n, self.rho_n)
        if p.shifting:
            ig.apply_shifting(a["kind"], a["pos"], self.gradc, self.divr,
                              0.5 * p.shift_a * p.h * p.h, self._surface_div(), 0.1 * p.dp)
        ig.wrap_periodic(a["pos"], self.grid.lo, self.grid.hi, self.grid.periodic)
        st.time = t + dt
        st.step += 1
        self.last_dt = dt
        self.check()
        t5 = time.perf_counter()
        self.timings["neighbours"] += t1 - t0
        self.timings["interaction"] += (t2 - t1) + (t4 - t3)
        self.timings["integration"] += (t3 - t2) + (t5 - t4)
        return dt

    def _surface_div(self):
        return 1.5 if self.p.dim == 2 else 2.75

    # -- diagnosis --------------------------------------------------------------
    def check(self):
        a = self.state.arrays
        p = self.p
        nbad = ig.health_check(a["kind"], a["pos"], a["vel"], a["rho"], p.domain_lo,
                               p.domain_hi, p.periodic, p.rho0 * (1 - p.density_band),
                               p.rho0 * (1 + p.density_band), MACH_MAX * p.c0, self.bad)
        if nbad:
            codes = {1: "nonfinite", 2: "density_band", 3: "left_domain", 4: "mach"}
            worst = int(self.bad[self.bad > 0].min())
            what = {1: "non-finite position, velocity or density",
                    2: f"density outside rho0 x (1 +/- {p.density_band})",
                    3: "fluid left the domain",
                    4: f"speed above {MACH_MAX} c0 = {MACH_MAX * p.c0:.4g} m/s (weak "
                       f"compressibility broken: an instability, or c0 too low)"}[worst]
            self._fail(f"{nbad} fluid particle(s) with {what}", codes[worst], self.bad == worst)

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
        """Force of the fluid on each wall, (n_walls, dim), from the last stage's pair pass."""
        a = self.state.arrays
        walls = a["kind"] != FLUID
        out = np.zeros((self.n_walls, self.p.dim))
        f = self.acc[walls] * a["mass"][walls, None]
        for k in range(self.p.dim):
            out[:, k] = np.bincount(a["wall_id"][walls], weights=f[:, k], minlength=self.n_walls)
        return out
