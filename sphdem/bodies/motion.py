"""The rigid bodies' side of a step (METHOD.md section 8): what the stepper calls to place
the grains' particles, sum the fluid's force and torque on them, and advance them in each
symplectic stage. The data live in `State.bodies` (rigid.py); this class holds the work
space and the per-scene constants, and reads the state afresh at every call (a restart
replaces the state's arrays).

The laminar (Laplacian) viscous term exchanges the traction mu dv/dn with a solid, not
mu (grad v + grad v^T) . n. On a no-slip rigid body rotating at omega in an
incompressible fluid the missing part is -mu omega x n (the fluid's tangential
derivatives at the wall are the body's), whose torque over the surface is
-mu omega (oint r.n dS - V) = -2 mu V omega for any shape, in 2D (V: area) and 3D
(divergence theorem). It is added to each no-slip body's torque, times the wetted
fraction of its surface particles (within dp of its surface, with fluid in reach).
Without it a free disk in shear spun at 1.7 x G/2 and a spinning disk felt half its
torque (measured before the laminar lever arm moved to the pair's midpoint,
fluid/interaction.py; tests/test_grains.py)."""
import time

import numpy as np

from . import contact as dem
from . import rigid
from .coupling import count_wetted


class RigidBodies:
    def __init__(self, params, state, n_fluid, grid, timings):
        self.p, self.state, self.n_fluid, self.grid = params, state, n_fluid, grid
        self.timings = timings
        p = params
        if not state.bodies:
            state.bodies = rigid.new_body_table(max(len(p.wall_velocity), 1))
        b = state.bodies
        self.n = nb = b["centre"].shape[0]
        self.rigid_rows = b["rigid"].astype(bool)
        self.has_grains = bool(self.rigid_rows.any())
        prescribed = np.zeros(nb, dtype=bool)
        prescribed[[row for row, _, _ in p.body_prescribed]] = True
        self.moving = np.flatnonzero(self.rigid_rows & ((b["free"] > 0) | prescribed))
        self.move = self.moving.size > 0
        if self.move and p.integrator != "symplectic":
            raise ValueError(f"integrator={p.integrator!r} with moving grains: grains are "
                             f"advanced in both stages of the symplectic scheme; use "
                             f"integrator='symplectic'")
        self.cols = rigid.lab_columns(p.dim)
        self.rot = np.zeros((nb, 3, 3))
        self.inv_inertia = np.linalg.inv(b["inertia"])
        self.state_n = {k: np.zeros((nb, b[k].shape[1]))
                        for k in ("centre", "quat", "vel", "angmom", "omega")}
        self.external = (np.zeros((nb, 3)) if p.body_external is None
                         else np.asarray(p.body_external, float))
        self.wet = np.zeros(nb)
        # lab-frame (x, y, z) periodicity for the centres
        self.periodic3 = np.zeros(3, dtype=np.bool_)
        self.lo3, self.hi3 = np.zeros(3), np.zeros(3)
        self.periodic3[self.cols] = grid.periodic
        self.lo3[self.cols], self.hi3[self.cols] = grid.lo, grid.hi
        self.reach = np.zeros(nb)     # farthest particle from the centre: |omega| r bound
        self.spin_drag = None
        self.contacts = None
        # the bodies the grain_pressure model applies to (1.0: the grains, unless
        # 'fluid_pairs'; fluid/interaction.py)
        self.modelled = np.zeros(nb)
        if not self.has_grains:
            return
        if p.contact_setup is not None:
            self.contacts = dem.Contacts(p.contact_setup, state, self.lo3, self.hi3,
                                         self.periodic3, p.dim)
            self.is_moving = np.zeros(nb, dtype=np.uint8)
            self.is_moving[self.moving] = 1
            if not np.isfinite(state.bodies["pair_ref"]).any():
                self.contacts.evaluate(0.0, self._wall_contact_velocity(state.time))
        a = state.arrays
        solid = slice(n_fluid, state.n)
        body = a["wall_id"][solid]
        np.maximum.at(self.reach, body, np.linalg.norm(a["offset"][solid], axis=1))
        if p.grain_pressure != "fluid_pairs":
            self.modelled[self.rigid_rows] = 1.0
        noslip = np.zeros(nb, dtype=bool)
        np.logical_or.at(noslip, body, a["noslip"][solid] > 0)
        self.noslip_rigid = np.flatnonzero(noslip & self.rigid_rows)
        if p.nu > 0 and self.noslip_rigid.size:
            self.spin_drag = 2.0 * p.rho0 * p.nu * b["volume"][self.noslip_rigid]
            nbody = a["normal_body"][solid]
            surface = np.einsum("ij,ij->i", nbody, nbody) < self.surface2
            self.surface_count = np.bincount(body[surface], minlength=nb)[self.noslip_rigid]

    @property
    def surface2(self):
        """|normal|^2 below which a particle is on its body's surface (depth < dp)."""
        return (2.0 * self.p.dp) ** 2

    def place(self):
        """Rigid bodies' particles from the table: position, velocity, normal."""
        a, b = self.state.arrays, self.state.bodies
        g = self.grid
        rigid.rotations(b["quat"], self.rot)
        rigid.place_rigid_particles(self.n_fluid, self.state.n, a["wall_id"], b["rigid"],
                                    b["centre"], self.rot, b["vel"], b["omega"], a["offset"],
                                    a["normal_body"], g.periodic, g.lo, g.hi, a["pos"],
                                    a["vel"], a["vel_visc"], a["normal"])

    def set_surface_velocities(self, table):
        """A moving grain's surface moves with its centre (mDBC adds omega x r per point)."""
        if self.move:
            table[self.moving] = self.state.bodies["vel"][self.moving][:, self.cols]

    def add_spin_drag(self, active, n_active):
        """Adds to the fluid torque in the table (the pair pass's, bodies/coupling.py) the
        rigid-rotation torque the laminar term misses (module docstring);
        `active[:n_active]`: the solids in the fluid's reach."""
        t0 = time.perf_counter()
        a, b = self.state.arrays, self.state.bodies
        if self.spin_drag is not None:
            count_wetted(active, n_active, a["wall_id"], a["normal_body"], self.surface2,
                         self.wet)
            rows = self.noslip_rigid
            factor = self.spin_drag * self.wet[rows] / np.maximum(self.surface_count, 1)
            b["torque"][rows] -= factor[:, None] * b["omega"][rows]
        self.timings["bodies"] += time.perf_counter() - t0

    def _wall_contact_velocity(self, t, surface=True):
        """(contact walls, 3) velocity of each contact wall at t: its motion, plus its
        surface's sliding velocity (a belt) when `surface`."""
        c, p = self.contacts, self.p
        out = np.zeros((c.wall_kind.size, 3))
        for k, row in enumerate(c.wall_body):
            for table, use in ((p.wall_velocity, True), (p.wall_surface_velocity, surface)):
                if use and row < len(table) and table[row] is not None:
                    out[k, self.cols] += table[row](t)
        return out

    def _set_prescribed(self, t, linear=True, angular=True):
        """Prescribed grains take their declared velocity and/or angular velocity at t."""
        b = self.state.bodies
        for row, velocity_at, omega_at in self.p.body_prescribed:
            if linear:
                b["vel"][row] = velocity_at(t)
            if angular:
                b["omega"][row] = omega_at(t)

    def advance(self, t, dt, stage):
        """The moving bodies from the table's state through one symplectic stage
        (rigid.py), then their particles; prescribed grains take their velocities at the
        stage's end (their rotation over the whole step uses omega at the half step)."""
        t0 = time.perf_counter()
        b, n = self.state.bodies, self.state_n
        if stage == "predictor":
            torque, external = b["torque"], self.external
            if self.contacts is not None:   # the total force of step n
                torque = torque + b["contact_torque"]
                # but the lubrication's: an explicit stiff damper over the half step would
                # send the half-step velocities the wrong way (contact.py docstring)
                external = external + b["contact_force"] - b["lubrication_force"]
            rigid.bodies_predictor(self.moving, b["free"], dt, b["centre"], b["quat"], b["vel"],
                                   b["omega"], b["angmom"], b["force"], torque,
                                   external, b["mass"], self.inv_inertia, n["centre"],
                                   n["quat"], n["vel"], n["angmom"], n["omega"])
            self._set_prescribed(t + 0.5 * dt)
        elif self.contacts is not None:
            self._corrector_with_contacts(t, dt)
        else:
            self._set_prescribed(t + dt, angular=False)
            rigid.bodies_corrector(self.moving, b["free"], dt, b["centre"], b["quat"], b["vel"],
                                   b["omega"], b["angmom"], b["force"], b["torque"],
                                   self.external, b["mass"], self.inv_inertia, n["centre"],
                                   n["quat"], n["vel"], n["angmom"], self.periodic3, self.lo3,
                                   self.hi3)
            self._set_prescribed(t + dt, linear=False)
        self.place()
        self.timings["bodies"] += time.perf_counter() - t0

    def advance_dry(self, t, dt):
        """One step of grains without fluid: the contact sub-steps from the table's state
        (no predictor: nothing needs the half step), then their particles."""
        t0 = time.perf_counter()
        b, n = self.state.bodies, self.state_n
        m = self.moving
        for key in ("centre", "quat", "vel", "angmom", "omega"):
            n[key][m] = b[key][m]
        self._set_prescribed(t + 0.5 * dt)
        self._corrector_with_contacts(t, dt)
        self.place()
        self.timings["bodies"] += time.perf_counter() - t0

    def _corrector_with_contacts(self, t, dt):
        """The corrector as velocity Verlet sub-steps from step n, contacts recomputed in
        each, the fluid's half-step force and torque held (contact.py docstring)."""
        b, n, c = self.state.bodies, self.state_n, self.contacts
        m = self.moving
        for key in ("centre", "quat", "vel", "angmom"):
            b[key][m] = n[key][m]
        free = b["free"]
        presc = m[free[m] == 0]
        self._set_prescribed(t + dt, angular=False)
        # prescribed grains drift at their mean velocity over the step (as rigid.py)
        b["vel"][presc] = 0.5 * (n["vel"][presc] + b["vel"][presc])
        free_rows = m[free[m] > 0]
        rigid.omegas_from_angmom(free_rows, b["quat"], self.inv_inertia, b["angmom"],
                                 b["omega"])
        held_force = b["force"] + self.external
        held_torque = b["torque"]
        nsub = c.n_substeps(dt, self.max_speed())
        if nsub > 1 and not b["contact_count"][c.first:c.first + c.ng].any():
            # no contact now, and none can start within the step: one sub-step will do
            # (the fluid step is not dragged down by grains that touch nothing)
            rows = c.first + np.arange(c.ng)
            accel = np.linalg.norm(held_force[rows], axis=1) / b["mass"][rows]
            reach = 2.0 * (self.max_speed() * dt + 0.5 * float(accel.max()) * dt * dt)
            if c.gap(2.0 * reach + c.film_reach) > reach + c.film_reach:
                nsub = 1
        motion = self._wall_contact_velocity(t + 0.5 * dt, surface=False)
        wall_vel = self._wall_contact_velocity(t + 0.5 * dt)
        c.advance(nsub, dt / nsub, free, self.is_moving, self.inv_inertia, b["mass"],
                  held_force, held_torque, motion, wall_vel)
        self._set_prescribed(t + dt)

    def max_speed(self):
        """Largest speed of a moving body's particle: |V| + |omega| r_max."""
        if not self.move:
            return 0.0
        b, m = self.state.bodies, self.moving
        return float((np.linalg.norm(b["vel"][m], axis=1)
                      + np.linalg.norm(b["omega"][m], axis=1) * self.reach[m]).max())

    def name(self, row):
        return self.p.body_names[row] if row < len(self.p.body_names) else str(row)
