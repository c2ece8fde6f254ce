"""The pair pass and the mDBC pass against a brute-force O(N^2) numpy evaluation of the
same equations (interaction.py, walls/mdbc.py) on small random scenes with walls
(mDBC and DBC, some out of the fluid's reach), periodic axes and both dimensions, to
1e-12 of each field's largest value. The variants below select every model switch of the
compiled kernels at least once: viscosity laminar / artificial / both, diffusion
fourtakas / molteni / none, shifting on / off, mDBC / DBC, 2D / 3D."""
import math

import numpy as np
import pytest

from sphdem.fluid.diffusion import hydrostatic_density_difference
from sphdem.fluid.eos import tait_b
from sphdem.kinds import FLUID, WALL_DBC, WALL_MDBC
from sphdem.state import new_state
from sphdem.stepper import StepParams, Stepper

RHO0, C0, GAMMA = 1000.0, 20.0, 7.0
MOTION = np.array([0.02, 0.0, -0.01])    # the walls move (x, then z in 2D) ...
SLIDE = np.array([0.01, 0.03, 0.0])      # ... and their surface slides besides
TOL = 1e-12


def random_scene(dim, periodic, wall_kind, seed):
    """A jittered fluid block over a floor of wall particles (3 layers, normals up), with a
    patch of wall particles far from the fluid; random velocities and densities."""
    rng = np.random.default_rng(seed)
    dp = 0.01
    nx, ny, nz = (10, 1, 6) if dim == 2 else (10, 10, 4)
    lx, ly = nx * dp, ny * dp
    axes = [(np.arange(nx) + 0.5) * dp]
    if dim == 3:
        axes.append((np.arange(ny) + 0.5) * dp)
    axes.append((np.arange(nz) + 0.5) * dp)
    fluid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, dim)
    fluid += rng.uniform(-0.15, 0.15, fluid.shape) * dp
    floor_axes = list(axes[:-1]) + [-(np.arange(3) + 0.5) * dp]
    floor = np.stack(np.meshgrid(*floor_axes, indexing="ij"), -1).reshape(-1, dim)
    far = floor[: 8].copy()
    far[:, -1] += 0.2            # a patch of wall 0.2 m above everything: out of reach
    walls = np.concatenate([floor, far])
    pos = np.concatenate([fluid, walls])
    n, nf = len(pos), len(fluid)
    normal = np.zeros_like(pos)
    normal[nf:, -1] = -2.0 * walls[:, -1]      # mirror through z = 0
    normal[nf + len(floor):, -1] = 2.0 * dp
    vel = rng.normal(0.0, 0.05, (n, dim))
    vel[nf:] = 0.0
    rho = RHO0 * (1.0 + rng.uniform(-0.01, 0.01, n))
    rho[nf:] = np.maximum(rho[nf:], RHO0)
    kind = np.concatenate([np.full(nf, FLUID, np.int8), np.full(len(walls), wall_kind, np.int8)])
    wall_id = np.concatenate([np.full(nf, -1, np.int32), np.zeros(len(walls), np.int32)])
    noslip = np.concatenate([np.zeros(nf, np.uint8), np.ones(len(walls), np.uint8)])
    state = new_state(pos, vel, rho, np.full(n, RHO0 * dp ** dim), kind, wall_id, normal, noslip)
    state.arrays["vel_visc"] = rng.normal(0.0, 0.05, (n, dim))   # arbitrary for DBC
    lo = np.concatenate([[0.0], [0.0] if dim == 3 else [], [-0.05]])
    hi = np.concatenate([[lx], [ly] if dim == 3 else [], [0.3]])
    if not periodic[0]:
        lo[0], hi[0] = -0.05, lx + 0.05
    if dim == 3 and not periodic[1]:
        lo[1], hi[1] = -0.05, ly + 0.05
    return state, dp, lo, hi, np.array(periodic)


def min_image(d, lo, hi, periodic):
    length = hi - lo
    return d - np.where(periodic, np.round(d / length) * length, 0.0)


def brute_mdbc(a, nf, dp, h, lo, hi, periodic, active, v_surface):
    """rho and vel_visc of the active mDBC particles (English et al. 2022 first-order
    system, Shepard fallback, rho >= rho0, no-slip 2 v_surface - v_ghost)."""
    dim = a["pos"].shape[1]
    alpha = 7 / (4 * math.pi * h * h) if dim == 2 else 21 / (16 * math.pi * h ** 3)
    rho = a["rho"].copy()
    vv = a["vel_visc"].copy()
    fpos, fvel, frho, fm = a["pos"][:nf], a["vel"][:nf], a["rho"][:nf], a["mass"][:nf]
    for b in active:
        g = a["pos"][b] + a["normal"][b]
        g = np.where(periodic & (g >= hi), g - (hi - lo), g)
        g = np.where(periodic & (g < lo), g + (hi - lo), g)
        d = min_image(fpos - g, lo, hi, periodic)       # r_j - r_g
        r = np.linalg.norm(d, axis=1)
        near = r < 2 * h
        d, r = d[near], r[near]
        q = r / h
        w = alpha * (1 - q / 2) ** 4 * (2 * q + 1)
        f = -5 * alpha / h ** 2 * (1 - q / 2) ** 3
        vol = fm[near] / frho[near]
        grad = -f[:, None] * d                             # grad_g W
        A = np.zeros((dim + 1, dim + 1))
        A[0, 0] = (vol * w).sum()
        A[0, 1:] = (vol[:, None] * w[:, None] * d).sum(0)
        A[1:, 0] = (vol[:, None] * grad).sum(0)
        A[1:, 1:] = np.einsum("j,jk,jl->kl", vol, grad, d)
        fields = np.column_stack([frho[near], fvel[near]])
        rhs = np.zeros((dim + 1, dim + 1))
        rhs[0] = (vol[:, None] * w[:, None] * fields).sum(0)
        rhs[1:] = np.einsum("j,jk,jl->kl", vol, grad, fields)
        shep = rhs[0] / A[0, 0] if A[0, 0] > 0 else None
        if shep is None:
            rb, vg = RHO0, np.zeros(dim)
        elif abs(np.linalg.det(A)) >= 1e-3:
            sol = np.linalg.solve(A, rhs)
            rb = sol[0, 0] - sol[1:, 0] @ a["normal"][b]
            vg = sol[0, 1:]
        else:
            rb, vg = shep[0], shep[1:]
        rho[b] = max(rb, RHO0)
        vv[b] = 2 * v_surface - vg
    return rho, vv


def brute_pairs(a, nf, p, lo, hi, periodic, active):
    """acc, drho, gradc, divr, max |a|^2 and max time-step factor of the fluid."""
    pos, vel, rho, m, kind = a["pos"], a["vel"], a["rho"], a["mass"], a["kind"]
    n, dim = pos.shape
    h = p.h
    alpha = 7 / (4 * math.pi * h * h) if dim == 2 else 21 / (16 * math.pi * h ** 3)
    press = p.tait_b * ((rho / RHO0) ** GAMMA - 1)
    isf = kind == FLUID
    w_vel = np.where(isf[:, None], vel, a["vel_visc"])
    items = np.concatenate([np.arange(nf), active])
    acc = np.zeros((n, dim))
    drho = np.zeros(n)
    gradc = np.zeros((n, dim))
    divr = np.zeros(n)
    tmax = 0.0
    eta2 = 0.01 * h * h
    eta2_v = p.eta2_visc * h * h
    g = p.gravity + p.body_force
    hid = np.vectorize(lambda ph: hydrostatic_density_difference(ph, RHO0, p.tait_b, GAMMA))
    for ai in items:
        r = min_image(pos[ai] - pos, lo, hi, periodic)
        r2 = (r * r).sum(1)
        sel = (r2 < 4 * h * h) & (np.arange(n) != ai) & (isf | isf[ai])
        r, r2 = r[sel], r2[sel]
        b = np.nonzero(sel)[0]
        fab = -5 * alpha / h ** 2 * (1 - np.sqrt(r2) / (2 * h)) ** 3
        volb = m[b] / rho[b]
        v = vel[ai] - vel[b]
        wv = w_vel[ai] - w_vel[b]
        vdotr = (v * r).sum(1)
        wdotr = (wv * r).sum(1)
        pf = -m[b] * (press[ai] + press[b]) / (rho[ai] * rho[b]) * fab
        rsum = rho[ai] + rho[b]
        vf = m[b] * 4 * p.nu * r2 * fab / ((r2 + eta2_v) * rsum)
        if p.art_alpha > 0:
            pi_ab = -p.art_alpha * p.c0 * h * wdotr / (r2 + eta2) * 2 / rsum
            pf = pf - np.where(wdotr < 0, m[b] * pi_ab * fab, 0.0)
        acc[ai] = (pf[:, None] * r + vf[:, None] * wv).sum(0)
        cont = (volb * vdotr * fab).sum()
        if isf[ai]:
            acc[ai] += g
            diff = 0.0
            if p.delta_phi > 0:
                bf = isf[b]
                rho_h = (hid(RHO0 * (r[bf] @ p.ddt_gravity)) if p.diffusion == "fourtakas"
                         else 0.0)
                diff = (2 * (rho[ai] - rho[b][bf] - rho_h) * fab[bf] * r2[bf] /
                        (r2[bf] + eta2) * volb[bf]).sum()
            drho[ai] = rho[ai] * cont + p.delta_phi * h * p.c0 * diff
            gradc[ai] = (volb[:, None] * fab[:, None] * r).sum(0)
            divr[ai] = -(volb * fab * r2).sum()
            if b.size:
                tmax = max(tmax, np.abs(h * vdotr / (r2 + eta2)).max())
        elif kind[ai] == WALL_DBC:
            drho[ai] = rho[ai] * cont
    amax2 = (acc[:nf] ** 2).sum(1).max()
    return acc, drho, gradc, divr, amax2, tmax


# Each kernel variant costs a minute of compilation on a cold cache, so all but the last
# are variants other tests compile too (noted on the right); the last is the only 3D
# shifting in the suite.
VARIANTS = [
    # dim, periodic, wall kind, viscosity (nu, alpha), diffusion, shifting
    (2, (True, False), WALL_MDBC, (1e-3, 0.0), "fourtakas", True),    # test_conservation
    (2, (False, False), WALL_DBC, (1e-3, 0.0), "molteni", False),     # test_eos_diffusion
    (2, (True, False), WALL_DBC, (1e-3, 0.05), "none", False),        # test_failure_modes
    (3, (True, True, False), WALL_MDBC, (1e-3, 0.0), "fourtakas", False),  # 3D Poiseuille
    (3, (False, True, False), WALL_DBC, (0.0, 0.05), "molteni", True),
]


@pytest.mark.parametrize("dim,periodic,wall_kind,visc,diffusion,shifting", VARIANTS)
def test_pair_and_mdbc_passes_match_brute_force(dim, periodic, wall_kind, visc, diffusion,
                                                shifting):
    state, dp, lo, hi, per = random_scene(dim, periodic, wall_kind, seed=dim * 10 + len(VARIANTS))
    h = math.sqrt(dim) * dp
    gravity = np.zeros(dim)
    gravity[0], gravity[-1] = 1.5, -9.81
    p = StepParams(dim=dim, dp=dp, h=h, rho0=RHO0, c0=C0, tait_b=tait_b(C0, RHO0, GAMMA),
                   gamma=GAMMA, nu=visc[0], gravity=gravity, body_force=np.full(dim, 0.1),
                   domain_lo=lo, domain_hi=hi, periodic=per, art_alpha=visc[1],
                   delta_phi=0.0 if diffusion == "none" else 0.1,
                   diffusion=diffusion, ddt_gravity=gravity * 0.9,
                   shifting=shifting, wall_velocity=(lambda t: MOTION[:dim],),
                   wall_surface_velocity=(lambda t: SLIDE[:dim],))
    assert p.variant.diffusion == diffusion
    stepper = Stepper(p, state)
    stepper.sort()
    a = {k: v.copy() for k, v in state.arrays.items()}      # inputs, in the sorted order
    nf = stepper.n_fluid
    # the walls' velocity (continuity) and their surface's (viscous term, no-slip)
    a["vel"][nf:] = MOTION[:dim]
    v_surface = MOTION[:dim] + SLIDE[:dim]
    a["vel_visc"][nf:] = v_surface
    # the brute-force set of solids in reach: a fluid particle within 2.1 h
    solid_idx = np.arange(nf, state.n)
    d = np.stack([np.linalg.norm(min_image(a["pos"][s] - a["pos"][:nf], lo, hi, per), axis=1).min()
                  for s in solid_idx])
    active = solid_idx[d < 2.1 * h]
    assert 0 < len(active) < len(solid_idx)           # some walls are out of reach
    np.testing.assert_array_equal(np.sort(stepper.active[:stepper.n_active]), active)
    stepper.rates(0.0)
    got = state.arrays
    if wall_kind == WALL_MDBC:
        rho_ref, vv_ref = brute_mdbc(a, nf, dp, h, lo, hi, per, active, v_surface)
        np.testing.assert_allclose(got["rho"], rho_ref, rtol=0, atol=TOL * RHO0)
        np.testing.assert_allclose(got["vel_visc"][active], vv_ref[active], rtol=0,
                                   atol=TOL * np.abs(vv_ref[active]).max())
        a["rho"], a["vel_visc"] = rho_ref, vv_ref
    acc, drho, gradc, divr, amax2, tmax = brute_pairs(a, nf, p, lo, hi, per, active)
    items = np.concatenate([np.arange(nf), active])
    np.testing.assert_allclose(stepper.acc[:nf], acc[:nf], rtol=0,
                               atol=TOL * np.abs(acc[:nf]).max(), err_msg="acc")
    np.testing.assert_allclose(stepper.drho[items], drho[items], rtol=0,
                               atol=TOL * np.abs(drho[items]).max(), err_msg="drho")
    # the force on each wall, summed on the fluid side of each pair, is the sum of the
    # brute-force pair forces its particles feel
    f_ref = np.zeros((stepper.n_bodies, dim))
    for k in range(dim):
        f_ref[:, k] = np.bincount(a["wall_id"][active], weights=a["mass"][active] * acc[active, k],
                                  minlength=stepper.n_bodies)
    np.testing.assert_allclose(stepper.wall_forces(), f_ref, rtol=0,
                               atol=TOL * np.abs(f_ref).max(), err_msg="wall forces")
    # solids out of reach get nothing
    idle = np.setdiff1d(solid_idx, active)
    assert np.all(stepper.drho[idle] == 0.0)
    if shifting:
        np.testing.assert_allclose(stepper.gradc[:nf], gradc[:nf], rtol=0,
                                   atol=TOL * np.abs(gradc[:nf]).max())
        np.testing.assert_allclose(stepper.divr[:nf], divr[:nf], rtol=TOL * 10)
    assert stepper.chunk_max[:, 0].max() == pytest.approx(amax2, rel=TOL)
    assert stepper.chunk_max[:, 1].max() == pytest.approx(tmax, rel=TOL)
