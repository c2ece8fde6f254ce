"""Conservation laws the discretisation keeps exactly (to round-off) or a flow whose
solution is known in closed form:

* free-slip walls exert no tangential force, so a periodic channel under a body force F
  accelerates as a plug, u = F t, uniform across the gap (no-slip walls, the same scene,
  give a boundary layer and fail it);
* momentum: every pair term is antisymmetric (fluid/fluid and fluid/wall), so the change of
  the fluid's total momentum over a step is exactly the impulse of the force the walls
  exert on it, -dt x (force of the fluid on the walls, stepper.wall_forces()), for the
  symplectic and the Verlet schemes.
"""
import numpy as np
import pytest

from sphdem import Box, Fluid, Plane, Scene, Tank
from sphdem.analytic import layer_profile
from sphdem.run import Simulation

# --- free-slip plug flow ----------------------------------------------------------

GAP, NU, F = 1e-3, 1e-6, 1e-3


def _channel(slip, n_gap=20, t_visc=0.2):
    """Periodic channel (as cases/poiseuille_2d.py) between mDBC plates with `slip`,
    driven from rest by the body force F along x, run to t_visc L^2/nu."""
    dp = GAP / n_gap
    lx = 10 * dp
    s = Scene(dim=2, dp=dp, gravity=(0, 0, 0), body_force=(F, 0, 0),
              fluid=Fluid(rho0=1000.0, nu=NU))
    s.set_periodic("x", 0.0, lx)
    s.add_fluid(Box((0, 0, 0), (lx, 0, GAP)))
    s.add_wall(Plane((0, 0, 0), (0, 0, 1), (0, 0, 0), (lx, 0, 0)), name="bottom",
               model="mdbc", slip=slip)
    s.add_wall(Plane((0, 0, GAP), (0, 0, -1), (0, 0, GAP), (lx, 0, GAP)), name="top",
               model="mdbc", slip=slip)
    s.t_end = t_visc * GAP * GAP / NU
    s.output_interval = s.t_end
    s.velocity_scale = F * s.t_end      # the plug's final speed
    s.length_scale = GAP
    sim = Simulation(s, progress=False)
    sim.run()
    return sim


def _plug_deviation(sim):
    """(max over particle layers of |u_layer / (F t) - 1|, max |w| / (F t), the walls'
    tangential force / (F x fluid mass)) at the end of the run."""
    st = sim.stepper.state
    a = st.arrays
    fluid = a["kind"] == 0
    u_ref = F * st.time
    zm, um = layer_profile(a["pos"][fluid, 1], a["vel"][fluid, 0], sim.params.dp)
    wall_fx = sim.stepper.wall_forces()[:, 0].sum()
    return (float(np.abs(um / u_ref - 1).max()),
            float(np.abs(a["vel"][fluid, 1]).max() / u_ref),
            float(abs(wall_fx) / (F * a["mass"][fluid].sum())))


def test_freeslip_channel_accelerates_as_a_plug():
    """Free-slip plates, L/dp = 20, t = 0.2 L^2/nu (400 steps). Measured: the
    layer-averaged u equals F t to 9.9e-7 in every layer (tolerance 3e-6; the 0.5 % one
    might expect of a particle method is 5000x what is measured), the cross-gap velocity
    stays below 3.1e-4 F t (tolerance 1e-3) and the walls take 1.3e-6 of the driving force
    F x mass (tolerance 4e-6). With no-slip plates the same run misses the plug by 94 % in
    the wall layers and the walls take 88 % of the driving force, so the check can fail."""
    free = _channel("freeslip")
    du, w, fx = _plug_deviation(free)
    assert du < 3e-6
    assert w < 1e-3
    assert fx < 4e-6
    du_noslip, _, fx_noslip = _plug_deviation(_channel("noslip"))
    assert du_noslip > 0.5 and fx_noslip > 0.5      # measured 0.94 and 0.88


# --- momentum balance in a closed, stirred box ----------------------------------------

def _stirred_box(model, integrator, n=20, u0=0.1):
    """Closed square box (side W = 0.1 m, L/dp = 20) full of fluid, no gravity, stirred
    by a rigid rotation about the centre plus a drift: u = u0 (1/2 - z'/(W/2), x'/(W/2)),
    (x', z') from the centre; Lind shifting on (it moves particles, not momentum)."""
    w = 0.1
    s = Scene(dim=2, dp=w / n, gravity=(0, 0, 0), fluid=Fluid(rho0=1000.0, nu=1e-4))
    s.add_fluid(Box((0, 0, 0), (w, 0, w)))
    s.add_wall(Tank((0, 0, 0), (w, 0, w), closed=True), name="box", model=model)
    s.velocity_scale = 2 * u0
    s.length_scale = w
    s.shifting = "lind"
    s.integrator = integrator
    sim = Simulation(s, progress=False)
    a = sim.stepper.state.arrays
    fluid = a["kind"] == 0
    x = a["pos"][fluid]
    c = x.mean(axis=0)
    v = np.empty_like(x)
    v[:, 0] = u0 * (0.5 - (x[:, 1] - c[1]) / (w / 2))
    v[:, 1] = u0 * (x[:, 0] - c[0]) / (w / 2)
    a["vel"][fluid] = v
    if "vel_prev" in a:
        a["vel_prev"][fluid] = v     # Verlet's v^{n-1} at the start
    return sim


def _fluid_momentum(stepper, name="vel"):
    a = stepper.state.arrays
    nf = stepper.n_fluid           # the stepper keeps fluid particles first
    return (a["mass"][:nf, None] * a[name][:nf]).sum(axis=0)


@pytest.mark.parametrize("model", ["mdbc", "dbc"])
@pytest.mark.parametrize("integrator", ["symplectic", "verlet"])
def test_momentum_balance_closed_box(model, integrator):
    """200 steps (t = 0.13 s; the walls take up the drift, and the fluid's momentum changes
    by 0.3-0.5 of its scale sum m |v|). At every force evaluation the
    fluid's total force sum_fluid m a (no gravity, no body force) is minus the force on
    the walls: measured |sum m a + F_walls| <= 5.0e-15 |F_walls|. Over every step:
      symplectic: P^{n+1} - P^n = -dt F_walls^{n+1/2} (the corrector's stage, which
        wall_forces() returns after the step);
      Verlet: P^{n+1} - P^{n-1} = -2 dt F_walls^n, or P^{n+1} - P^n = -dt F_walls^n on
        its Euler steps (every verlet_euler_every-th, step % 40 == 0),
    measured residual <= 9.6e-16 of sum m |v| (both wall models). Tolerance 1e-12 for
    both: round-off, which grows with the particle count and the summation order
    (threads, fastmath reassociation), is the only admissible error, and a term missing
    from the balance (the impulse of the wrong stage, a force not mirrored on the wall)
    is O(1e-3) or more of the scale."""
    sim = _stirred_box(model, integrator)
    st = sim.stepper
    a = st.state.arrays
    nf = st.n_fluid
    scale = float((a["mass"][:nf, None] * np.abs(a["vel"][:nf])).sum())
    p_start = _fluid_momentum(st)
    worst_force = worst_step = 0.0
    for _ in range(200):
        euler = st.state.step % max(int(st.p.verlet_euler_every), 1) == 0
        p0 = _fluid_momentum(st)
        p_prev = _fluid_momentum(st, "vel_prev") if integrator == "verlet" else None
        st.step()
        dt = st.last_dt
        f_walls = st.wall_forces().sum(axis=0)
        f_fluid = (st.state.arrays["mass"][:nf, None] * st.acc[:nf]).sum(axis=0)
        worst_force = max(worst_force, np.abs(f_fluid + f_walls).max() / np.abs(f_walls).max())
        if integrator == "symplectic" or euler:
            expected = p0 - dt * f_walls
        else:
            expected = p_prev - 2.0 * dt * f_walls
        worst_step = max(worst_step, np.abs(_fluid_momentum(st) - expected).max() / scale)
    assert worst_force < 1e-12
    assert worst_step < 1e-12
    # the walls changed the fluid's momentum (by 0.48 of the scale with mDBC, 0.34 with
    # DBC, symplectic): the balance was not a trivial 0 = 0
    assert np.abs(_fluid_momentum(st) - p_start).max() > 0.1 * scale
