"""Modified dynamic boundary condition, mDBC (English et al. 2022, METHOD.md section 7).

Each wall particle b carries `normal[b]`, the vector from b to its ghost node g (its
mirror image across the wall surface, or through the corner point in a corner). Every
stage, over the fluid neighbours j of g, the first-order corrected system

    sum_j V_j f_j [W_gj ; grad W_gj] = A_g [f_g ; grad f_g]

is solved for f = rho (left side sum_j m_j [W ; grad W]), and rho_b = rho_g + grad rho_g .
(r_b - r_g). Where |det A_g| < 1e-3 the Shepard value sum m W / sum V W is used; with no
fluid near the ghost rho_b = rho0. rho_b >= rho0 keeps walls repulsive only.

The viscous velocity of b (`vel_visc`) is, with v_g the velocity at the ghost and v_wall
the velocity of the wall's surface (its motion plus any sliding surface velocity: a
conveyor belt slides while its particles stay in place):
  no-slip (`slip='noslip'`, code 1):   2 v_wall - v_g, the mirror image (English et al. 2022);
  quadratic no-slip (`'noslip_quadratic'`, code 2, plane walls): u - v_wall = alpha s +
      beta s^2, s the distance from the wall surface along its normal, fitted by least
      squares with the kernel weights V_j W_gj to the ghost's fluid neighbours (the same
      gather), evaluated at b (s = -|N|/2, N = r_g - r_b = `normal[b]`). The mirror image
      is odd about the surface, so a curved profile (u'' != 0, any channel flow) continues
      with the opposite curvature into the wall and the laminar sum near the wall sees a
      kink: its Laplacian is short within 2h of the wall, a slip of order u'' h^2. The
      fit reproduces any profile quadratic in s exactly, also where the ghost's support
      is cut by the wall (a quadratic built from the ghost's fitted value and gradient
      does not: the first layer's one-sided gradient is biased by the curvature itself).
      Its departure from the mirror image is capped at |v_g - v_wall| per component, so a
      fit from a few neighbours (a ghost at the free surface) cannot make the image wild;
      where the fit is singular the mirror image is used;
  free-slip (code 0): tangential part of v_g plus the normal part of v_wall.
For code 2 the fit record keeps 4 v_wall - u_b in place of v_g, so the refresh between
fits gives 4 v_wall' - (4 v_wall - u_b): the image's response to a change of the surface
velocity between fits is taken as 4 dv_wall instead of refitted (the exact factor depends
on the neighbours; the difference is of the order of the change over half a step, zero
for belts and fixed walls).
v_g comes from the same first-order corrected system as the density (METHOD.md asks for
the Shepard value; Shepard is biased where the ghost's kernel support crosses the wall,
which slowed the near-wall Poiseuille layer by 22 % at L/dp = 20), with the Shepard value
as the fallback where the system is ill-conditioned.

When: the fit is a gather of fluid around every ghost node, about a fluid particle's
cost per wall particle. With `mdbc_refit` = 'stage' it runs at both symplectic force
evaluations. With 'step' (the default) it runs once per step, at the first; the corrector
extrapolates each particle's fit by dt/2 at the rate between its last two fits and
re-evaluates vel_visc with its own stage's surface velocity (`mdbc_refresh_pass`).
DualSPHysics skips the corrector's fit too (MdbcCorrector = 0 by default, Dominguez et al.
2022) but keeps the predictor's values as they are: a lag of dt/2, which left a free-slip
channel's accelerating plug 1.3 % behind F t in tests/test_conservation.py (9.9e-7 with
the refit or the extrapolation, under the test's 3e-6). The fit record (rho_b, v_g, time) of each solid particle is
the state array `mdbc_fit` (checkpointed), so a restart continues bit for bit.
"""
import math

from functools import lru_cache

import numpy as np
from numba import njit, prange

from ..fluid.interaction import FASTMATH
from ..kernels import wendland_alpha, wendland_f, wendland_w
from ..neighbours import min_image, run_buffers, stencil_runs, wrap_coordinate

DET_MIN = 1e-3


@njit(cache=True, inline="always")
def _solve_in_place(m, n, nrhs):
    """Gauss elimination with partial pivoting of the n x (n + nrhs) augmented matrix m;
    the solutions are left in m[:, n:]. Returns det of the n x n block (0 if singular)."""
    det = 1.0
    for col in range(n):
        piv = col
        big = abs(m[col, col])
        for r in range(col + 1, n):
            if abs(m[r, col]) > big:
                big = abs(m[r, col])
                piv = r
        if big == 0.0:
            return 0.0
        if piv != col:
            det = -det
            for c in range(n + nrhs):
                t = m[col, c]
                m[col, c] = m[piv, c]
                m[piv, c] = t
        det *= m[col, col]
        for r in range(col + 1, n):
            f = m[r, col] / m[col, col]
            for c in range(col, n + nrhs):
                m[r, c] -= f * m[col, c]
    for q in range(n, n + nrhs):
        for r in range(n - 1, -1, -1):
            s = m[r, q]
            for c in range(r + 1, n):
                s -= m[r, c] * m[c, q]
            m[r, q] = s / m[r, r]
    return det


@lru_cache(maxsize=None)
def mdbc_pass(dim):
    """The compiled mDBC pass for a dimension (a closure constant, see interaction.py)."""
    dim = int(dim)
    nsys = dim + 1

    @njit(cache=True, parallel=True, fastmath=FASTMATH)
    def mdbc_kernel(pos, vel, vel_visc, fit, fit_rate, t, n_fluid, rho, mass, normal, noslip,
                    body, surface, centre, omega, items, bounds, fluid_start, st, grid_lo,
                    grid_hi, periodic, h, rho0):
        """Update rho and vel_visc of the mDBC wall particles items[0 : bounds[-1]] from
        their ghost nodes at time t; chunk c (one per thread) takes bounds[c] ..
        bounds[c+1] - 1. Per solid (row b - n_fluid) fit = (rho_b, v_g, time of the fit)
        is kept, and fit_rate = d(rho_b, v_g)/dt from the previous fit (0 without one),
        for `mdbc_surface_refresh`.
        The surface velocity at the ghost's surface point r_s = r_b + normal/2 is
        surface[w] + omega[w] x (r_s - centre[w]) for body w: surface[w] is its motion
        plus any sliding surface velocity (a conveyor belt), omega and centre (lab
        3-vectors) its rotation (zero for walls), so a spinning grain's surface moves."""
        alpha = wendland_alpha(h, dim)
        cut2 = 4.0 * h * h
        for c in prange(bounds.size - 1):
            cell_lo, cell_hi, run_shift = run_buffers()
            m = np.empty((nsys, 2 * dim + 2))
            v_wall = np.empty(dim)
            for k in range(bounds[c], bounds[c + 1]):
                b = items[k]
                _surface_velocity(b, body[b], dim, pos, normal, surface, centre, omega,
                                  periodic, grid_lo, grid_hi, v_wall)
                _mdbc_one(b, dim, nsys, pos, vel, vel_visc, fit, fit_rate, b - n_fluid, t, rho,
                          mass, normal, noslip, v_wall, fluid_start, st, grid_lo, grid_hi,
                          periodic, h, rho0, alpha, cut2, cell_lo, cell_hi, run_shift, m)

    return mdbc_kernel


@lru_cache(maxsize=None)
def mdbc_refresh_pass(dim):
    """The compiled refresh for a dimension: with mdbc_refit = 'step' the symplectic
    corrector does not refit; each mDBC particle takes its last fit advanced by `since`
    (the time since the fit) at the fit's rate from the step before, rho_b = rho_fit +
    since d rho_b/dt and v_g likewise (second order in dt, where the lagged fit alone
    left a free-slip channel's accelerating plug 1.3 % behind), and vel_visc with its
    body's surface velocity now, so a wall's or grain's no-slip follows its motion at
    every stage. No gather: a few flops per particle."""
    dim = int(dim)

    @njit(cache=True, parallel=True)
    def mdbc_surface_refresh(pos, vel_visc, rho, fit, fit_rate, since, n_fluid, rho0, normal,
                             noslip, body, surface, centre, omega, items, bounds, grid_lo,
                             grid_hi, periodic):
        """rho and vel_visc of the mDBC particles items[0 : bounds[-1]] from their fit
        advanced by `since` and the surface velocity of their body now."""
        for c in prange(bounds.size - 1):
            v_wall = np.empty(dim)
            for k in range(bounds[c], bounds[c + 1]):
                b = items[k]
                i = b - n_fluid
                rho[b] = max(fit[i, 0] + since * fit_rate[i, 0], rho0)
                vg0 = fit[i, 1] + since * fit_rate[i, 1]
                vg1 = fit[i, 2] + since * fit_rate[i, 2]
                vg2 = fit[i, 3] + since * fit_rate[i, 3] if dim == 3 else 0.0
                _surface_velocity(b, body[b], dim, pos, normal, surface, centre, omega,
                                  periodic, grid_lo, grid_hi, v_wall)
                _viscous_velocity(b, dim, vel_visc, normal, noslip, v_wall, vg0, vg1, vg2)

    return mdbc_surface_refresh


@njit(cache=True, inline="always")
def _surface_velocity(b, w, dim, pos, normal, surface, centre, omega, periodic, lo, hi,
                      v_wall):
    """v_wall = surface[w] + omega[w] x (r_s - X_w), r_s = r_b + normal_b / 2."""
    for k in range(dim):
        v_wall[k] = surface[w, k]
    w0, w1, w2 = omega[w, 0], omega[w, 1], omega[w, 2]
    if w0 == 0.0 and w1 == 0.0 and w2 == 0.0:
        return
    if dim == 2:
        d0 = min_image(pos[b, 0] + 0.5 * normal[b, 0] - centre[w, 0], 0, periodic, lo, hi)
        d2 = min_image(pos[b, 1] + 0.5 * normal[b, 1] - centre[w, 2], 1, periodic, lo, hi)
        v_wall[0] += w1 * d2
        v_wall[1] -= w1 * d0
    else:
        d0 = min_image(pos[b, 0] + 0.5 * normal[b, 0] - centre[w, 0], 0, periodic, lo, hi)
        d1 = min_image(pos[b, 1] + 0.5 * normal[b, 1] - centre[w, 1], 1, periodic, lo, hi)
        d2 = min_image(pos[b, 2] + 0.5 * normal[b, 2] - centre[w, 2], 2, periodic, lo, hi)
        v_wall[0] += w1 * d2 - w2 * d1
        v_wall[1] += w2 * d0 - w0 * d2
        v_wall[2] += w0 * d1 - w1 * d0


@njit(cache=True, inline="always")
def _mdbc_one(b, dim, nsys, pos, vel, vel_visc, fit, fit_rate, i, t, rho, mass, normal, noslip,
              v_wall, fluid_start, st, grid_lo, grid_hi, periodic, h, rho0, alpha, cut2,
              cell_lo, cell_hi, run_shift, m):
    """mDBC density and viscous velocity of wall particle b, and its fit record (inlined
    in the pass)."""
    # ghost position, wrapped into periodic axes
    gp0 = pos[b, 0] + normal[b, 0]
    gp1 = pos[b, 1] + normal[b, 1]
    gp2 = pos[b, 2] + normal[b, 2] if dim == 3 else 0.0
    gp0 = wrap_coordinate(gp0, 0, periodic, grid_lo, grid_hi)
    gp1 = wrap_coordinate(gp1, 1, periodic, grid_lo, grid_hi)
    if dim == 3:
        gp2 = wrap_coordinate(gp2, 2, periodic, grid_lo, grid_hi)
    # (x, y, z) of the ghost: columns are (x, z) in 2D, (x, y, z) in 3D
    gz = gp1 if dim == 2 else gp2
    gy = gp1 if dim == 3 else 0.0
    nr = stencil_runs(gp0, gy, gz, st, cell_lo, cell_hi, run_shift)
    # moments of the corrected system, accumulated in registers (A is symmetric in
    # structure: row 0 = [W, W d], rows 1.. = [gradW, gradW d^T])
    s_w = 0.0
    s_w0 = 0.0
    s_w1 = 0.0
    s_w2 = 0.0
    s_g0 = 0.0
    s_g1 = 0.0
    s_g2 = 0.0
    s_00 = 0.0
    s_01 = 0.0
    s_02 = 0.0
    s_10 = 0.0
    s_11 = 0.0
    s_12 = 0.0
    s_20 = 0.0
    s_21 = 0.0
    s_22 = 0.0
    r_w = 0.0
    r_g0 = 0.0
    r_g1 = 0.0
    r_g2 = 0.0
    sv0 = 0.0
    sv1 = 0.0
    sv2 = 0.0
    # gradient rows of the velocity right-hand sides: t{component}{row}
    t00 = 0.0
    t01 = 0.0
    t02 = 0.0
    t10 = 0.0
    t11 = 0.0
    t12 = 0.0
    t20 = 0.0
    t21 = 0.0
    t22 = 0.0
    # the quadratic image (code 2): weighted moments of s, the distance of neighbour j
    # from the wall surface along the unit normal, and of s u, s^2 u
    quad = noslip[b] == 2
    half = 0.0
    e0 = 0.0
    e1 = 0.0
    e2 = 0.0
    if quad:
        half = 0.5 * math.sqrt(normal[b, 0] ** 2 + normal[b, 1] ** 2
                               + (normal[b, 2] ** 2 if dim == 3 else 0.0))
        e0 = 0.5 * normal[b, 0] / half
        e1 = 0.5 * normal[b, 1] / half
        e2 = 0.5 * normal[b, 2] / half if dim == 3 else 0.0
    q1 = 0.0
    q2 = 0.0
    q3 = 0.0
    q4 = 0.0
    p10 = 0.0
    p11 = 0.0
    p12 = 0.0
    p20 = 0.0
    p21 = 0.0
    p22 = 0.0
    for q in range(nr):
        # image shift of neighbours per column
        s0 = run_shift[q, 0]
        s1 = run_shift[q, 2] if dim == 2 else run_shift[q, 1]
        s2 = run_shift[q, 2]
        for j in range(fluid_start[cell_lo[q]], fluid_start[cell_hi[q]]):
            # d = r_j - r_g
            d0 = pos[j, 0] + s0 - gp0
            d1 = pos[j, 1] + s1 - gp1
            d2 = (pos[j, 2] + s2 - gp2) if dim == 3 else 0.0
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            if r2 >= cut2:
                continue
            dist = math.sqrt(r2)
            w = wendland_w(dist, h, alpha)
            f = wendland_f(dist, h, alpha)
            mj = mass[j]
            vj = mj / rho[j]
            # grad_g W_gj = F (r_g - r_j) = -F d
            g0 = -f * d0 * vj
            g1 = -f * d1 * vj
            g2 = -f * d2 * vj
            vw = vj * w
            s_w += vw
            s_w0 += vw * d0
            s_w1 += vw * d1
            s_w2 += vw * d2
            s_g0 += g0
            s_g1 += g1
            s_g2 += g2
            s_00 += g0 * d0
            s_01 += g0 * d1
            s_02 += g0 * d2
            s_10 += g1 * d0
            s_11 += g1 * d1
            s_12 += g1 * d2
            s_20 += g2 * d0
            s_21 += g2 * d1
            s_22 += g2 * d2
            r_w += mj * w
            r_g0 += g0 * rho[j]
            r_g1 += g1 * rho[j]
            r_g2 += g2 * rho[j]
            u0 = vel[j, 0]
            u1 = vel[j, 1]
            sv0 += vw * u0
            sv1 += vw * u1
            t00 += g0 * u0
            t01 += g1 * u0
            t10 += g0 * u1
            t11 += g1 * u1
            if dim == 3:
                u2 = vel[j, 2]
                sv2 += vw * u2
                t02 += g2 * u0
                t12 += g2 * u1
                t20 += g0 * u2
                t21 += g1 * u2
                t22 += g2 * u2
            if quad:
                sj = d0 * e0 + d1 * e1 + d2 * e2 + half
                ws = vw * sj
                ws2 = ws * sj
                q1 += ws
                q2 += ws2
                q3 += ws2 * sj
                q4 += ws2 * sj * sj
                p10 += ws * u0
                p11 += ws * u1
                p20 += ws2 * u0
                p21 += ws2 * u1
                if dim == 3:
                    p12 += ws * vel[j, 2]
                    p22 += ws2 * vel[j, 2]
    sum_vw = s_w
    fitted = False      # the quadratic image was fitted
    m[0, 0] = s_w
    m[0, 1] = s_w0
    m[0, 2] = s_w1
    m[1, 0] = s_g0
    m[1, 1] = s_00
    m[1, 2] = s_01
    m[2, 0] = s_g1
    m[2, 1] = s_10
    m[2, 2] = s_11
    m[0, nsys] = r_w
    m[1, nsys] = r_g0
    m[2, nsys] = r_g1
    m[0, nsys + 1] = sv0
    m[1, nsys + 1] = t00
    m[2, nsys + 1] = t01
    m[0, nsys + 2] = sv1
    m[1, nsys + 2] = t10
    m[2, nsys + 2] = t11
    if dim == 3:
        m[3, nsys + 1] = t02
        m[3, nsys + 2] = t12
        m[0, nsys + 3] = sv2
        m[1, nsys + 3] = t20
        m[2, nsys + 3] = t21
        m[3, nsys + 3] = t22
        m[0, 3] = s_w2
        m[1, 3] = s_02
        m[2, 3] = s_12
        m[3, 0] = s_g2
        m[3, 1] = s_20
        m[3, 2] = s_21
        m[3, 3] = s_22
        m[3, nsys] = r_g2
    if sum_vw <= 0.0:
        rho_b = rho0
        vg0 = 0.0
        vg1 = 0.0
        vg2 = 0.0
    else:
        vg0 = sv0 / sum_vw
        vg1 = sv1 / sum_vw
        vg2 = sv2 / sum_vw
        shepard = m[0, nsys] / sum_vw
        rho_b = shepard
        if abs(_solve_in_place(m, nsys, dim + 1)) >= DET_MIN:
            # rho_b = rho_g + grad rho_g . (r_b - r_g), r_b - r_g = -normal
            rho_b = m[0, nsys] - m[1, nsys] * normal[b, 0] - m[2, nsys] * normal[b, 1]
            if dim == 3:
                rho_b -= m[3, nsys] * normal[b, 2]
            # first-order corrected ghost velocity (exact for linear fields, where
            # Shepard is biased when the ghost's support crosses the wall)
            vg0 = m[0, nsys + 1]
            vg1 = m[0, nsys + 2]
            if dim == 3:
                vg2 = m[0, nsys + 3]
    det_q = q2 * q4 - q3 * q3
    if quad and sum_vw > 0.0 and det_q > 1e-9 * q2 * q4:
        vg0 = _quadratic_record(q1, q2, q3, q4, det_q, p10, p20, half, vg0, v_wall[0])
        vg1 = _quadratic_record(q1, q2, q3, q4, det_q, p11, p21, half, vg1, v_wall[1])
        if dim == 3:
            vg2 = _quadratic_record(q1, q2, q3, q4, det_q, p12, p22, half, vg2, v_wall[2])
        fitted = True
    if quad and not fitted:
        # a singular fit or no fluid: the mirror image, 4 v_w - (2 v_w + v_g)
        vg0 += 2.0 * v_wall[0]
        vg1 += 2.0 * v_wall[1]
        if dim == 3:
            vg2 += 2.0 * v_wall[2]
    if rho_b < rho0:
        rho_b = rho0
    rho[b] = rho_b
    _record_fit(i, dim, fit, fit_rate, t, rho_b, vg0, vg1, vg2)
    _viscous_velocity(b, dim, vel_visc, normal, noslip, v_wall, vg0, vg1, vg2)


@njit(cache=True, inline="always")
def _quadratic_record(q1, q2, q3, q4, det, p1, p2, half, vg, vw):
    """The fit record 4 v_w - u_b of one velocity component for the quadratic image u_b
    (module docstring): u - v_w = alpha s + beta s^2 fitted to the ghost's neighbours by
    least squares with the kernel weights V_j W_gj (moments q_k = sum w s^k, p_k =
    sum w s^k u), evaluated at the wall particle, s = -half; its departure from the
    mirror image 2 v_w - v_g capped at |v_g - v_w|."""
    r1 = p1 - vw * q1
    r2 = p2 - vw * q2
    alpha = (r1 * q4 - r2 * q3) / det
    beta = (q2 * r2 - q3 * r1) / det
    u_b = vw - alpha * half + beta * half * half
    mirror = 2.0 * vw - vg
    cap = abs(vg - vw)
    u_b = min(max(u_b, mirror - cap), mirror + cap)
    return 4.0 * vw - u_b


@njit(cache=True, inline="always")
def _record_fit(i, dim, fit, fit_rate, t, rho_b, vg0, vg1, vg2):
    """fit_rate[i] = (new - previous fit) / (t - its time), 0 without a previous fit (the
    particle was never in reach, or the run starts); a refit at the same time (a frame's
    rates) keeps the rate. A particle back in reach after an absence gets the mean rate
    over that absence (its fluid is then at the edge of its support). Then fit[i] =
    (rho_b, v_g, t)."""
    tc = dim + 1
    t_prev = fit[i, tc]
    if t_prev >= 0.0 and t > t_prev:
        inv = 1.0 / (t - t_prev)
        fit_rate[i, 0] = (rho_b - fit[i, 0]) * inv
        fit_rate[i, 1] = (vg0 - fit[i, 1]) * inv
        fit_rate[i, 2] = (vg1 - fit[i, 2]) * inv
        if dim == 3:
            fit_rate[i, 3] = (vg2 - fit[i, 3]) * inv
    elif not (t_prev >= 0.0):
        for k in range(dim + 1):
            fit_rate[i, k] = 0.0
    fit[i, 0] = rho_b
    fit[i, 1] = vg0
    fit[i, 2] = vg1
    if dim == 3:
        fit[i, 3] = vg2
    fit[i, tc] = t


@njit(cache=True, inline="always")
def _viscous_velocity(b, dim, vel_visc, normal, noslip, v_wall, vg0, vg1, vg2):
    """vel_visc[b] from the ghost velocity and the surface velocity (module docstring)."""
    vw0 = v_wall[0]
    vw1 = v_wall[1]
    vw2 = v_wall[2] if dim == 3 else 0.0
    if noslip[b]:
        # code 1: the mirror image; code 2: vg holds the record 4 v_w - u_b (quadratic)
        k = 2.0 if noslip[b] == 1 else 4.0
        vel_visc[b, 0] = k * vw0 - vg0
        vel_visc[b, 1] = k * vw1 - vg1
        if dim == 3:
            vel_visc[b, 2] = k * vw2 - vg2
    else:
        n0 = normal[b, 0]
        n1 = normal[b, 1]
        n2 = normal[b, 2] if dim == 3 else 0.0
        nn = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        n0 /= nn
        n1 /= nn
        n2 /= nn
        gn = vg0 * n0 + vg1 * n1 + vg2 * n2
        wn = vw0 * n0 + vw1 * n1 + vw2 * n2
        vel_visc[b, 0] = vg0 + (wn - gn) * n0
        vel_visc[b, 1] = vg1 + (wn - gn) * n1
        if dim == 3:
            vel_visc[b, 2] = vg2 + (wn - gn) * n2
