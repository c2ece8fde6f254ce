"""The fused pair pass: one loop over every fluid particle and every solid particle with
fluid in reach, and their neighbours, that computes in a single sweep of memory

* continuity with density diffusion (METHOD.md sections 2, 5),
* momentum: symmetric pressure gradient (Monaghan 1992), laminar viscosity of
  Lo & Shao (2002) / Morris et al. (1997), optional Monaghan (1992) artificial viscosity,
* the concentration gradient and position divergence used by Lind et al. (2012) shifting
  and its free-surface detection,
* per thread, the largest fluid acceleration and the largest max_b |h v_ab.r_ab /
  (r^2 + eta^2)| (the force and acoustic time-step criteria), so no serial reduction
  follows the pass.

Fluid particles see fluid and solid neighbours; solids see solids only through the gap
pressure below. The force of the fluid on the solids is summed where the pair is evaluated,
on the fluid side: each fluid-solid pair adds its reaction -m_a (pf r_ab + vf w_ab) to the
force of the solid's body (and, in a scene with grains, its torque about the body's centre,
from the lever arm `arm` = r_b - X that bodies/coupling.py sets), into one
(bodies, 6) row of `body_buf` per chunk (thread), reduced afterwards. So the body's force
is exactly opposite to what it exerts on the fluid (except with the renormalised laminar
operator, whose per-particle factor on the fluid side is not applied to the reaction:
~1 % of the laminar part), and solids do not gather their neighbours a second time:
only DBC walls, whose density follows continuity, are items of the pass themselves
(their rho_b * sum V v.grad W). Before this, each active solid re-evaluated its fluid
pairs; with 2000 grains in 100k fluid particles that was 1.5 M extra pair visits a pass.

Gaps between solids (grain_pressure = 'solid_pairs'): a gap under ~2h between a grain and
a wall or another grain holds no resolved fluid, so with fluid pairs alone the pressure
that should push across it is missing (a disk touching the bed feels -1.24 x its buoyancy,
tests/test_grain_gaps.py). With 'solid_pairs' a grain's solids also exchange the pressure pair
with other bodies' solids in reach, each with its own (mDBC) pressure, so the other body's
particles stand in for the fluid the gap cannot hold, as they do for the fluid; the pair
acts and reacts exactly. Only pressure: friction across a closed gap is the contacts'.

Torque on a solid: the laminar pair force is along w_ab, not r_ab, so where along the
pair it acts matters. Applied at the solid particle (inside the body) the laminar torque
of a rigidly co-rotating fluid on a lattice disk came out 6-18 % short of its 2 mu V omega
at a/dp = 16-5 (so -0.028 to -0.088 of 4 pi mu a^2 omega net), an O(h/a) error in the
lever arm. Each pair's laminar reaction therefore also adds the moment
-m_a vf/2 r_ab x w_ab, which moves its lever arm to the pair's midpoint, the surface
between the two particles.

The laminar term takes its own regulariser eta2_visc (in units of h^2): with the usual
eta^2 = 0.01 h^2 it underestimates the Laplacian of a parabolic profile by 2.0 % at any
resolution, which alone caps Poiseuille accuracy at 2 %; particles never come closer than
~dp/2, so 1e-4 h^2 guards r -> 0.

The viscous term sees a solid particle's `vel_visc` (the mDBC no-slip or free-slip
velocity, or the wall velocity for DBC); continuity and the time-step factor see its
actual velocity `vel` (English et al. 2022).

`pair_pass(variant)` compiles one kernel per scene variant: the dimension and the model
switches are closure constants, so a 2D laminar scene runs a 2D laminar loop with no
branch for the others (numba caches each variant on disk, keyed by those constants).
2D runs in the x-z plane: arrays are (N, 2) with column 0 = x, column 1 = z.
"""
import math
from collections import namedtuple
from functools import lru_cache

import numpy as np
from numba import njit, prange

from ..kernels import wendland_alpha
from ..kinds import WALL_DBC
from ..neighbours import point_xyz, run_buffers, stencil_runs
from .diffusion import (diffusion_pair, hydrostatic_density_difference,
                        local_hydrostatic_density_difference)

# fast-math without the no-NaN/no-inf assumptions, so a blow-up still shows as NaN
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}

# What a scene selects at compile time. diffusion: "none", "molteni", "fourtakas" or
# "fourtakas_local" (HYDROSTATIC_PART: which hydrostatic part the term subtracts).
# torques: the scene has rigid grains, whose torque needs the laminar lever-arm moment.
Variant = namedtuple("Variant", "dim laminar artificial diffusion shifting renormalised "
                     "torques grain_pressure", defaults=(False, False, "fluid_pairs"))

HYDROSTATIC_PART = {"fourtakas": 1, "fourtakas_local": 2}

# The scalars of the pass, one record: gravity g = gravity + body force; hg = the
# gravity of the hydrostatic part of the Fourtakas term.
PairParams = namedtuple("PairParams", "h rho0 c0 tait_b gamma nu eta2_visc art_alpha "
                        "delta_phi gx gy gz hgx hgy hgz")


@njit(cache=True, inline="always")
def momentum_pair(laminar, artificial, mb, pa, pb, rhoa, rhob, inv_rhoa, inv_rhob, fab, r2,
                  wdotr, inv_r2e, nu, eta2_v, art_c):
    """(pressure + artificial viscosity factor, laminar factor) of a pair: the
    acceleration of a is pf r_ab + vf w_ab.
    Pressure: -m_b (P_a + P_b)/(rho_a rho_b) F_ab (Monaghan 1992, symmetric form).
    Laminar: m_b 4 nu r^2 F_ab / ((r^2 + eta_v^2)(rho_a + rho_b)) (Lo & Shao 2002).
    Artificial: -m_b Pi_ab F_ab, Pi_ab = -alpha c0 h w.r/(r^2 + eta^2) 2/(rho_a + rho_b)
    for approaching pairs (Monaghan 1992); art_c = alpha c0 h."""
    pf = -mb * (pa + pb) * inv_rhoa * inv_rhob * fab
    vf = 0.0
    if laminar or artificial:
        mf_sum = mb * fab / (rhoa + rhob)
        if laminar:
            vf = 4.0 * nu * r2 * mf_sum / (r2 + eta2_v)
        if artificial:
            # approaching pairs only; min() rather than a branch the splash mispredicts
            pf += 2.0 * art_c * min(wdotr, 0.0) * inv_r2e * mf_sum
    return pf, vf


@njit(cache=True, inline="always", fastmath=FASTMATH)
def neighbour_sums(a_fluid, b_fluid, flags, k, pa_, sums, b0, b1, sx, sy, sz,
                   pos, vel, vel_visc, rho, inv_rho, press, mass, ma, body_of, arm, bbuf):
    """Adds the pairs (a, b), b = b0 .. b1 - 1 imaged by (sx, sy, sz), to `sums` and
    returns it; for a fluid a and solid b, adds b's reaction (force, and with torques
    the torque about its body's centre, lever arm arm[b]) to bbuf[body_of[b]] (ma: the
    mass of a). a_fluid, b_fluid and flags = (three_d, laminar, artificial, ddt,
    hydrostatic, shifting, renormalised, torques) are constants where the kernel calls it,
    so each of its three uses (fluid-fluid, fluid-solid, solid-fluid) compiles to a loop
    without their branches.
    k = (h, inv_h, f_coef, eta2, eta2_v, cut2, nu, art_c, rho0, tait_b, gamma, hgx, hgy, hgz);
    pa_ = (x, y, z, u, v, w, viscous u, v, w, rho, 1/rho, P) of a;
    sums = (ax, ay, az, continuity, diffusion, grad C x, y, z, div r, max dt factor,
            viscous ax, ay, az) -- the laminar term is summed apart so that the kernel can
    renormalise it per particle."""
    three_d, laminar, artificial, ddt, hydrostatic, shifting, renormalised, torques = flags
    h, inv_h, f_coef, eta2, eta2_v, cut2, nu, art_c, rho0, tait_b, gamma, hgx, hgy, hgz = k
    xa, ya, za, uxa, uya, uza, wxa, wya, wza, rhoa, inv_rhoa, pa = pa_
    ax, ay, az, cont, diff, gcx, gcy, gcz, div, tv_max, lx, ly, lz = sums
    iz = 2 if three_d else 1
    for b in range(b0, b1):
        rx = xa - pos[b, 0] - sx
        rz = za - pos[b, iz] - sz
        ry = (ya - pos[b, 1] - sy) if three_d else 0.0
        r2 = rx * rx + ry * ry + rz * rz
        # the pair a-a adds exactly zero to every sum: no test for it
        if r2 >= cut2:
            continue
        # Wendland C2 gradient factor F (kernels.wendland_f), inlined
        t = 1.0 - 0.5 * math.sqrt(r2) * inv_h
        fab = f_coef * t * t * t
        rhob = rho[b]
        inv_rhob = inv_rho[b]
        mb = mass[b]
        volb = mb * inv_rhob
        inv_r2e = 1.0 / (r2 + eta2)
        vx = uxa - vel[b, 0]
        vz = uza - vel[b, iz]
        vy = (uya - vel[b, 1]) if three_d else 0.0
        vdotr = vx * rx + vy * ry + vz * rz
        cont += volb * vdotr * fab
        # viscous velocity difference: solids enter by vel_visc
        if b_fluid:
            wx = wxa - vel[b, 0]
            wz = wza - vel[b, iz]
            wy = (wya - vel[b, 1]) if three_d else 0.0
        else:
            wx = wxa - vel_visc[b, 0]
            wz = wza - vel_visc[b, iz]
            wy = (wya - vel_visc[b, 1]) if three_d else 0.0
        pf, vf = momentum_pair(laminar, artificial, mb, pa, press[b], rhoa, rhob, inv_rhoa,
                               inv_rhob, fab, r2, wx * rx + wy * ry + wz * rz, inv_r2e, nu,
                               eta2_v, art_c)
        ax += pf * rx
        ay += pf * ry
        az += pf * rz
        lx += vf * wx
        ly += vf * wy
        lz += vf * wz
        if a_fluid and not b_fluid:
            # the reaction on solid b, into its body's row (module docstring)
            fx = -ma * (pf * rx + vf * wx)
            fy = -ma * (pf * ry + vf * wy)
            fz = -ma * (pf * rz + vf * wz)
            bb = body_of[b]
            bbuf[bb, 0] += fx
            bbuf[bb, 1] += fy
            bbuf[bb, 2] += fz
            if torques:
                ex = arm[b, 0]
                ey = arm[b, 1]
                ez = arm[b, 2]
                # arm x F, and the laminar lever-arm shift to the pair's midpoint
                hk = 0.5 * ma * vf
                bbuf[bb, 3] += ey * fz - ez * fy - hk * (ry * wz - rz * wy)
                bbuf[bb, 4] += ez * fx - ex * fz - hk * (rz * wx - rx * wz)
                bbuf[bb, 5] += ex * fy - ey * fx - hk * (rx * wy - ry * wx)
        if a_fluid:
            if shifting:
                gcx += volb * fab * rx
                gcy += volb * fab * ry
                gcz += volb * fab * rz
            if shifting or renormalised:
                div -= volb * fab * r2
            tv = abs(h * vdotr * inv_r2e)
            tv_max = max(tv_max, tv)
            if ddt and b_fluid:
                rho_h = 0.0
                if hydrostatic:
                    ph = rho0 * (hgx * rx + hgy * ry + hgz * rz)
                    if hydrostatic == 2:
                        # at the pair's own pressure level: d rho / dP = rho / (gamma (B + P))
                        rho_h = local_hydrostatic_density_difference(
                            ph, 0.5 * (rhoa + rhob), 0.5 * (pa + press[b]), tait_b, gamma)
                    else:
                        rho_h = hydrostatic_density_difference(ph, rho0, tait_b, gamma)
                diff += diffusion_pair(rhoa, rhob, rho_h, fab, r2 * inv_r2e, volb)
    return ax, ay, az, cont, diff, gcx, gcy, gcz, div, tv_max, lx, ly, lz


@njit(cache=True, inline="always", fastmath=FASTMATH)
def solid_pressure_sums(a, pos, inv_rho, press, mass, body_of, arm, exchange, near, n_fluid,
                        solid_start, st, k, dim, torques, cell_lo, cell_hi, run_shift, bbuf):
    """grain_pressure = 'solid_pairs': the pressure pairs of grain solid a with the solids
    of other bodies in reach (those with fluid in reach, near[j - n_fluid], so their
    pressure is fitted), in the symmetric form of the fluid pairs (momentum_pair): a gap
    under ~2h holds no fluid, and the other body's particles, with their mDBC pressure,
    stand in for it as they do for the fluid. The force (and torque) on a's body is added
    here; on j's body too where j does not exchange (a wall: its items do not visit
    solids), else by j's own visit, so each pair acts and reacts once. Returns the
    candidates visited. The pair's factor is built from commutative products of a's and
    j's values, so both visits of a grain-grain pair compute the same magnitude."""
    h, inv_h, f_coef = k[0], k[1], k[2]
    cut2 = k[5]
    xa, ya, za = point_xyz(pos[a], dim)
    iz = dim - 1
    three_d = dim == 3
    ba = body_of[a]
    pa = press[a]
    inv_rhoa = inv_rho[a]
    ma = mass[a]
    visited = 0
    nr = stencil_runs(xa, ya, za, st, cell_lo, cell_hi, run_shift)
    for r in range(nr):
        s0 = solid_start[cell_lo[r]]
        s1 = solid_start[cell_hi[r]]
        visited += s1 - s0
        for j in range(s0, s1):
            bj = body_of[j]
            if bj == ba or not near[j - n_fluid]:
                continue
            rx = xa - pos[j, 0] - run_shift[r, 0]
            rz = za - pos[j, iz] - run_shift[r, 2]
            ry = (ya - pos[j, 1] - run_shift[r, 1]) if three_d else 0.0
            r2 = rx * rx + ry * ry + rz * rz
            if r2 >= cut2:
                continue
            t = 1.0 - 0.5 * math.sqrt(r2) * inv_h
            fab = f_coef * t * t * t
            # m_a times the pressure acceleration of a from j (momentum_pair's form)
            s = -(ma * mass[j]) * (pa + press[j]) * (inv_rhoa * inv_rho[j]) * fab
            fx = s * rx
            fy = s * ry
            fz = s * rz
            bbuf[ba, 0] += fx
            bbuf[ba, 1] += fy
            bbuf[ba, 2] += fz
            if torques:
                bbuf[ba, 3] += arm[a, 1] * fz - arm[a, 2] * fy
                bbuf[ba, 4] += arm[a, 2] * fx - arm[a, 0] * fz
                bbuf[ba, 5] += arm[a, 0] * fy - arm[a, 1] * fx
            if exchange[bj] <= 0.0:
                bbuf[bj, 0] -= fx
                bbuf[bj, 1] -= fy
                bbuf[bj, 2] -= fz
                if torques:
                    bbuf[bj, 3] -= arm[j, 1] * fz - arm[j, 2] * fy
                    bbuf[bj, 4] -= arm[j, 2] * fx - arm[j, 0] * fz
                    bbuf[bj, 5] -= arm[j, 0] * fy - arm[j, 1] * fx
    return visited


@lru_cache(maxsize=None)
def pair_pass(variant):
    """The compiled pair pass of one Variant (see the module docstring)."""
    dim = int(variant.dim)
    three_d = dim == 3
    iz = dim - 1
    flags = (three_d, bool(variant.laminar), bool(variant.artificial),
             variant.diffusion != "none", HYDROSTATIC_PART.get(variant.diffusion, 0),
             bool(variant.shifting), bool(variant.renormalised), bool(variant.torques))
    # grain_pressure = 'solid_pairs': grains' solids exchange pressure with other bodies'
    solid_pressure = variant.grain_pressure == "solid_pairs"
    shifting = flags[5]
    renormalised = flags[6]
    torques = flags[7]

    @njit(cache=True, parallel=True, fastmath=FASTMATH)
    def pair_kernel(pos, vel, vel_visc, rho, inv_rho, press, mass, kind, n_fluid, active,
                    bounds, fluid_start, solid_start, st, prm, acc, drho, gradc, divr,
                    body_of, arm, modelled, near, body_buf, work, chunk_max):
        """Items [0, n_fluid) are the fluid particles, items n_fluid + k the solid
        active[k]; chunk c (one per thread) takes items bounds[c] .. bounds[c+1] - 1.
        Writes acc, drho (and gradc, divr with shifting) of every fluid item, drho of
        every DBC wall item, body_buf[c] = the (force, torque) lab 3-vectors of every body
        from chunk c's fluid pairs (torque only with torques; arm[b] = r_b - X of the
        active solids; with grain_pressure = 'solid_pairs' the solids of the bodies with
        modelled[body] = 1 also exchange pressure with other bodies' solids in reach,
        near[solid]), work[item] = the candidates it visited, chunk_max[c] = (max
        fluid |a|^2, max time-step factor)."""
        h = prm.h
        alpha = wendland_alpha(h, dim)
        k = (h, 1.0 / h, -5.0 * alpha / (h * h), 0.01 * h * h, prm.eta2_visc * h * h,
             4.0 * h * h, prm.nu, prm.art_alpha * prm.c0 * h, prm.rho0, prm.tait_b,
             prm.gamma, prm.hgx, prm.hgy, prm.hgz)
        ddt_scale = prm.delta_phi * h * prm.c0
        zero = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        for c in prange(bounds.size - 1):
            cell_lo, cell_hi, run_shift = run_buffers()
            bbuf = body_buf[c]
            bbuf[:, :] = 0.0
            amax2 = 0.0
            tmax = 0.0
            # fluid items: fluid and solid neighbours
            for a in range(bounds[c], min(bounds[c + 1], n_fluid)):
                xa, ya, za = point_xyz(pos[a], dim)
                uxa, uya, uza = point_xyz(vel[a], dim)
                pa_ = (xa, ya, za, uxa, uya, uza, uxa, uya, uza, rho[a], inv_rho[a], press[a])
                ma = mass[a]
                sums = zero
                visited = 0
                nr = stencil_runs(xa, ya, za, st, cell_lo, cell_hi, run_shift)
                for r in range(nr):
                    f0 = fluid_start[cell_lo[r]]
                    f1 = fluid_start[cell_hi[r]]
                    s0 = solid_start[cell_lo[r]]
                    s1 = solid_start[cell_hi[r]]
                    visited += f1 - f0 + s1 - s0
                    sums = neighbour_sums(True, True, flags, k, pa_, sums, f0, f1,
                                          run_shift[r, 0], run_shift[r, 1], run_shift[r, 2],
                                          pos, vel, vel_visc, rho, inv_rho, press, mass,
                                          ma, body_of, arm, bbuf)
                    sums = neighbour_sums(True, False, flags, k, pa_, sums, s0, s1,
                                          run_shift[r, 0], run_shift[r, 1], run_shift[r, 2],
                                          pos, vel, vel_visc, rho, inv_rho, press, mass,
                                          ma, body_of, arm, bbuf)
                ax, ay, az, cont, diff, gcx, gcy, gcz, div, tv_max, lx, ly, lz = sums
                work[a] = visited
                if renormalised:
                    # -sum V_b F_ab r_ab^2 = div r is dim for a complete support; scaling
                    # the laminar sum by dim / div r makes it exact for quadratic fields
                    # on a lattice (the trace of the Fatehi & Manzari 2011 correction);
                    # truncated supports (free surface, div r < 0.95 dim) keep the plain
                    # operator rather than amplify it
                    lam = dim / div if div > 0.95 * dim else 1.0
                    lx *= lam
                    ly *= lam
                    lz *= lam
                ax += lx + prm.gx
                ay += ly + prm.gy
                az += lz + prm.gz
                acc[a, 0] = ax
                acc[a, iz] = az
                if three_d:
                    acc[a, 1] = ay
                drho[a] = rho[a] * cont + ddt_scale * diff
                if shifting:
                    gradc[a, 0] = gcx
                    gradc[a, iz] = gcz
                    if three_d:
                        gradc[a, 1] = gcy
                    divr[a] = div
                a2 = ax * ax + ay * ay + az * az
                if not (a2 <= amax2):   # catches NaN
                    amax2 = a2 if math.isfinite(a2) else math.inf
                if not (tv_max <= tmax):
                    tmax = tv_max if math.isfinite(tv_max) else math.inf
            # solid items: DBC walls (continuity, fluid neighbours), and with solid_pressure
            # the exchanging grains' solids (pressure from other bodies' solids)
            for item in range(max(bounds[c], n_fluid), bounds[c + 1]):
                a = active[item - n_fluid]
                if solid_pressure and modelled[body_of[a]] > 0.0:
                    work[item] = solid_pressure_sums(a, pos, inv_rho, press, mass, body_of, arm,
                                                     modelled, near, n_fluid,
                                                     solid_start, st, k, dim, torques,
                                                     cell_lo, cell_hi, run_shift, bbuf)
                    continue
                if kind[a] != WALL_DBC:
                    work[item] = 0
                    continue
                xa, ya, za = point_xyz(pos[a], dim)
                uxa, uya, uza = point_xyz(vel[a], dim)
                wxa, wya, wza = point_xyz(vel_visc[a], dim)
                pa_ = (xa, ya, za, uxa, uya, uza, wxa, wya, wza, rho[a], inv_rho[a], press[a])
                sums = zero
                visited = 0
                nr = stencil_runs(xa, ya, za, st, cell_lo, cell_hi, run_shift)
                for r in range(nr):
                    f0 = fluid_start[cell_lo[r]]
                    f1 = fluid_start[cell_hi[r]]
                    visited += f1 - f0
                    sums = neighbour_sums(False, True, flags, k, pa_, sums, f0, f1,
                                          run_shift[r, 0], run_shift[r, 1], run_shift[r, 2],
                                          pos, vel, vel_visc, rho, inv_rho, press, mass,
                                          mass[a], body_of, arm, bbuf)
                work[item] = visited
                drho[a] = rho[a] * sums[3]
            chunk_max[c, 0] = amax2
            chunk_max[c, 1] = tmax

    return pair_kernel


def make_pair_params(h, rho0, c0, tait_b, gamma, nu, eta2_visc, art_alpha, delta_phi,
                     gravity, body_force, ddt_gravity):
    """PairParams from the stepper's parameters (vectors are (dim,) columns)."""
    def xyz(v):
        v = np.asarray(v, float)
        return (v[0], v[1], v[2]) if v.size == 3 else (v[0], 0.0, v[1])
    g = xyz(np.asarray(gravity, float) + np.asarray(body_force, float))
    hg = xyz(ddt_gravity)
    return PairParams(float(h), float(rho0), float(c0), float(tait_b), float(gamma),
                      float(nu), float(eta2_visc), float(art_alpha), float(delta_phi),
                      *map(float, g), *map(float, hg))
