"""The fused pair pass: one loop over every particle and its neighbours that computes, in
a single sweep of memory,

* continuity with density diffusion (METHOD.md section 2, 5),
* momentum: symmetric pressure gradient (Monaghan 1992), laminar viscosity of
  Lo & Shao (2002) / Morris et al. (1997), optional Monaghan (1992) artificial viscosity,
* the concentration gradient and position divergence used by Lind et al. (2012) shifting
  and its free-surface detection,
* the per-particle factor max_b |h v_ab.r_ab / (r^2 + eta^2)| of the acoustic time step.

Fluid particles see fluid and wall neighbours; wall particles see fluid neighbours only
(walls never interact with walls). For a wall particle `acc` holds the acceleration the
fluid gives it (pressure + viscosity, no gravity), so m * acc summed over a wall is the
force the fluid exerts on that wall; every pair term is antisymmetric, so that force is
exactly opposite to what the wall exerts on the fluid.

The laminar term takes its own regulariser eta2_visc (in units of h^2): with the usual
eta^2 = 0.01 h^2 it underestimates the Laplacian of a parabolic profile by 2.0 % at any
resolution (measured, tests/test_viscous_operator.py), which alone caps Poiseuille
accuracy at 2 %; particles never come closer than ~dp/2, so 1e-4 h^2 guards r -> 0.

The viscous term sees a wall particle's `vel_visc` (the mDBC no-slip or free-slip
velocity, or the wall velocity for DBC); continuity and the time-step factor see its
actual velocity `vel` (English et al. 2022).

2D runs in the x-z plane: arrays are (N, 2) with column 0 = x, column 1 = z. The loop body
works on three scalar components (y = 0 in 2D) so one source serves both dimensions.
"""
import math

from numba import njit, prange

from ..kernels import wendland_alpha
from ..kinds import FLUID, WALL_DBC
from ..neighbours import cell_coords
from .diffusion import diffusion_pair, hydrostatic_density_difference


# fast-math without the no-NaN/no-inf assumptions, so a blow-up still shows as NaN
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def interact(pos, vel, vel_visc, rho, press, mass, kind,
             lo, cell_size, cell_start, ncell3, nbr, shift, zrun, zshift, nzrun,
             h, rho0, c0, tait_b, gamma, nu, eta2_visc, art_alpha, delta_phi, hydrostatic_ddt,
             gravity, body_force, ddt_gravity,
             acc, drho, gradc, divr, dt_visc_factor):
    n = pos.shape[0]
    dim = pos.shape[1]
    iz = dim - 1
    three_d = dim == 3
    alpha = wendland_alpha(h, dim)
    inv_h = 1.0 / h
    f_coef = -5.0 * alpha / (h * h)
    eta2 = 0.01 * h * h
    eta2_v = eta2_visc * h * h
    cut2 = 4.0 * h * h
    ddt_scale = delta_phi * h * c0
    gx = gravity[0] + body_force[0]
    gz = gravity[iz] + body_force[iz]
    gy = gravity[1] + body_force[1] if three_d else 0.0
    hgx = ddt_gravity[0]
    hgz = ddt_gravity[iz]
    hgy = ddt_gravity[1] if three_d else 0.0
    for a in prange(n):
        ka = kind[a]
        a_fluid = ka == FLUID
        xa = pos[a, 0]
        za = pos[a, iz]
        ya = pos[a, 1] if three_d else 0.0
        uxa = vel[a, 0]
        uza = vel[a, iz]
        uya = vel[a, 1] if three_d else 0.0
        if a_fluid:
            wxa, wya, wza = uxa, uya, uza
        else:
            wxa = vel_visc[a, 0]
            wza = vel_visc[a, iz]
            wya = vel_visc[a, 1] if three_d else 0.0
        rhoa = rho[a]
        inv_rhoa = 1.0 / rhoa
        pa = press[a]
        ax = 0.0
        ay = 0.0
        az = 0.0
        cont = 0.0
        diff = 0.0
        gcx = 0.0
        gcy = 0.0
        gcz = 0.0
        div = 0.0
        dtf = 0.0
        cx, cy, cz = cell_coords(xa, ya, za, lo[0], lo[1] if three_d else 0.0, lo[iz],
                                 cell_size[0], cell_size[1] if three_d else 1.0,
                                 cell_size[iz], ncell3)
        for ox in range(nbr.shape[2]):
            nx = nbr[0, cx, ox]
            if nx < 0:
                continue
            sx = shift[0, cx, ox]
            for oy in range(nbr.shape[2]):
                ny = nbr[1, cy, oy]
                if ny < 0:
                    continue
                sy = shift[1, cy, oy]
                base = (nx * ncell3[1] + ny) * ncell3[2]
                for run in range(nzrun[cz]):
                    sz = zshift[cz, run]
                    for b in range(cell_start[base + zrun[cz, run, 0]],
                                   cell_start[base + zrun[cz, run, 1] + 1]):
                        rx = xa - pos[b, 0] - sx
                        rz = za - pos[b, iz] - sz
                        ry = (ya - pos[b, 1] - sy) if three_d else 0.0
                        r2 = rx * rx + ry * ry + rz * rz
                        if r2 >= cut2 or b == a:
                            continue
                        b_fluid = kind[b] == FLUID
                        if not (a_fluid or b_fluid):
                            continue
                        # Wendland C2 gradient factor F (kernels.wendland_f), inlined
                        t = 1.0 - 0.5 * math.sqrt(r2) * inv_h
                        fab = f_coef * t * t * t
                        rhob = rho[b]
                        mb = mass[b]
                        inv_rhob = 1.0 / rhob
                        volb = mb * inv_rhob
                        inv_r2e = 1.0 / (r2 + eta2)
                        vx = uxa - vel[b, 0]
                        vz = uza - vel[b, iz]
                        vy = (uya - vel[b, 1]) if three_d else 0.0
                        vdotr = vx * rx + vy * ry + vz * rz
                        cont += volb * vdotr * fab
                        # pressure gradient, symmetric form
                        pf = -mb * (pa + press[b]) * inv_rhoa * inv_rhob * fab
                        # laminar viscosity on the viscous velocity of walls
                        if b_fluid:
                            wx = wxa - vel[b, 0]
                            wz = wza - vel[b, iz]
                            wy = (wya - vel[b, 1]) if three_d else 0.0
                        else:
                            wx = wxa - vel_visc[b, 0]
                            wz = wza - vel_visc[b, iz]
                            wy = (wya - vel_visc[b, 1]) if three_d else 0.0
                        vf = mb * 4.0 * nu * r2 * fab / ((r2 + eta2_v) * (rhoa + rhob))
                        if art_alpha > 0.0:
                            wdotr = wx * rx + wy * ry + wz * rz
                            if wdotr < 0.0:
                                pi_ab = -art_alpha * c0 * h * wdotr * inv_r2e * 2.0 / (rhoa + rhob)
                                pf -= mb * pi_ab * fab
                        ax += pf * rx + vf * wx
                        ay += pf * ry + vf * wy
                        az += pf * rz + vf * wz
                        if a_fluid:
                            gcx += volb * fab * rx
                            gcy += volb * fab * ry
                            gcz += volb * fab * rz
                            div -= volb * fab * r2
                            tv = abs(h * vdotr * inv_r2e)
                            if tv > dtf:
                                dtf = tv
                            if b_fluid and ddt_scale > 0.0:
                                rho_h = 0.0
                                if hydrostatic_ddt:
                                    ph = rho0 * (hgx * rx + hgy * ry + hgz * rz)
                                    rho_h = hydrostatic_density_difference(ph, rho0, tait_b, gamma)
                                diff += diffusion_pair(rhoa, rhob, rho_h, fab, r2, eta2, volb)
        if a_fluid:
            acc[a, 0] = ax + gx
            acc[a, iz] = az + gz
            if three_d:
                acc[a, 1] = ay + gy
            drho[a] = rhoa * cont + ddt_scale * diff
            gradc[a, 0] = gcx
            gradc[a, iz] = gcz
            if three_d:
                gradc[a, 1] = gcy
            divr[a] = div
            dt_visc_factor[a] = dtf
        else:
            acc[a, 0] = ax
            acc[a, iz] = az
            if three_d:
                acc[a, 1] = ay
            drho[a] = rhoa * cont if ka == WALL_DBC else 0.0
            gradc[a, 0] = 0.0
            gradc[a, iz] = 0.0
            if three_d:
                gradc[a, 1] = 0.0
            divr[a] = 0.0
            dt_visc_factor[a] = 0.0
