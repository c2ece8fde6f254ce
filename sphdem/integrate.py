"""Compiled update kernels of the time-integration schemes, Lind et al. (2012) particle
shifting, prescribed wall motion, periodic wrapping and the per-step health check. The
order of calls lives in stepper.py.

* Symplectic position Verlet (Leimkuhler et al. 1996, as in Dominguez et al. 2022 and the
  supplement of Lapillonne et al. 2025, S.1-S.2): `predictor`, `corrector`.
* Verlet (Verlet 1967) with an Euler step every N steps to keep the two interleaved
  solutions together (Monaghan 1992; the default scheme of DualSPHysics, Dominguez et al.
  2022): `verlet_update`.

Fluid particles are the index range [0, n_fluid) (neighbours.py); the solid kernels take
the solid range or the list of solids with fluid in reach, so a static solid far from
fluid is never touched. Each parallel loop runs over one chunk per thread and returns
per-chunk maxima, so no serial reduction follows.
"""
import math

from numba import njit, prange

from .kernels import wendland_alpha, wendland_f
from .kinds import WALL_DBC
from .neighbours import fluid_within, point_xyz, run_buffers, stencil_runs


@njit(cache=True, parallel=True)
def set_solid_velocity(first, last, wall_id, rigid, motion, surface, set_motion, vel,
                       vel_visc):
    """Solid particles first .. last - 1 of walls (bodies not `rigid`): vel = the motion
    of their wall (if set_motion), vel_visc = the velocity of its surface (motion +
    sliding surface velocity), which DBC walls show the viscous term (mDBC overwrites
    vel_visc of the walls it treats). Rigid bodies' particles are placed by
    bodies/rigid.py."""
    dim = vel.shape[1]
    for i in prange(first, last):
        w = wall_id[i]
        if rigid[w]:
            continue
        for k in range(dim):
            if set_motion:
                vel[i, k] = motion[w, k]
            vel_visc[i, k] = surface[w, k]


@njit(cache=True, parallel=True)
def predictor(pos, vel, rho, acc, drho, dt, pos_n, vel_n, rho_n, bounds, chunk_max):
    """Fluid particles bounds[0] .. bounds[-1] - 1:
    r^{n+1/2} = r^n + dt/2 v^n, v^{n+1/2} = v^n + dt/2 a^n, rho^{n+1/2} = rho^n + dt/2 drho^n,
    keeping the state at n in pos_n, vel_n, rho_n; chunk_max[c] = max |v^n|^2 of chunk c."""
    dim = pos.shape[1]
    half = 0.5 * dt
    for c in prange(bounds.size - 1):
        vmax2 = 0.0
        for i in range(bounds[c], bounds[c + 1]):
            rho_n[i] = rho[i]
            rho[i] += half * drho[i]
            v2 = 0.0
            for k in range(dim):
                pos_n[i, k] = pos[i, k]
                vel_n[i, k] = vel[i, k]
                v2 += vel[i, k] * vel[i, k]
                pos[i, k] += half * vel[i, k]
                vel[i, k] += half * acc[i, k]
            if not (v2 <= vmax2):
                vmax2 = v2 if math.isfinite(v2) else math.inf
        chunk_max[c] = vmax2


@njit(cache=True, parallel=True)
def corrector(pos, vel, rho, acc, drho, dt, pos_n, vel_n, rho_n, bounds):
    """Fluid: v^{n+1} = v^n + dt a^{n+1/2}; r^{n+1} = r^n + dt (v^n + v^{n+1})/2;
    rho^{n+1} = rho^n (2 - eps)/(2 + eps), eps = -drho^{n+1/2} dt / rho^{n+1/2}."""
    dim = pos.shape[1]
    for c in prange(bounds.size - 1):
        for i in range(bounds[c], bounds[c + 1]):
            for k in range(dim):
                v = vel_n[i, k] + dt * acc[i, k]
                vel[i, k] = v
                pos[i, k] = pos_n[i, k] + 0.5 * dt * (vel_n[i, k] + v)
            eps = -drho[i] * dt / rho[i]
            rho[i] = rho_n[i] * (2.0 - eps) / (2.0 + eps)


@njit(cache=True, parallel=True)
def solid_predictor(first, last, body, rigid, pos, vel, dt, pos_n, vel_n):
    """Prescribed-motion walls' particles first .. last - 1 (bodies not `rigid`):
    r^{n+1/2} = r^n + dt/2 v^n, keeping r^n and v^n (dt = 2 x the step gives the Verlet
    update r^{n+1} = r^n + dt v^n)."""
    dim = pos.shape[1]
    for i in prange(first, last):
        if rigid[body[i]]:
            continue
        for k in range(dim):
            pos_n[i, k] = pos[i, k]
            vel_n[i, k] = vel[i, k]
            pos[i, k] += 0.5 * dt * vel[i, k]


@njit(cache=True, parallel=True)
def solid_corrector(first, last, body, rigid, pos, vel, dt, pos_n, vel_n):
    """r^{n+1} = r^n + dt (v^n + v^{n+1})/2, with v^{n+1} already in vel."""
    dim = pos.shape[1]
    for i in prange(first, last):
        if rigid[body[i]]:
            continue
        for k in range(dim):
            pos[i, k] = pos_n[i, k] + 0.5 * dt * (vel_n[i, k] + vel[i, k])


@njit(cache=True)
def dbc_density_predictor(kind, rho, drho, dt, rho_n, active, n_active):
    """DBC wall particles with fluid in reach: rho^{n+1/2} = rho^n + dt/2 drho^n (solids out
    of reach have drho = 0 and keep their density)."""
    for k in range(n_active):
        b = active[k]
        rho_n[b] = rho[b]
        if kind[b] == WALL_DBC:
            rho[b] += 0.5 * dt * drho[b]


@njit(cache=True)
def dbc_density_corrector(kind, rho, drho, dt, rho0, rho_n, active, n_active):
    """As `corrector` for the density of DBC walls, floored at rho0 so walls stay
    repulsive (Crespo et al. 2007 practice)."""
    for k in range(n_active):
        b = active[k]
        if kind[b] == WALL_DBC:
            eps = -drho[b] * dt / rho[b]
            r = rho_n[b] * (2.0 - eps) / (2.0 + eps)
            rho[b] = r if r >= rho0 else rho0


@njit(cache=True, parallel=True)
def verlet_update(pos, vel, rho, acc, drho, dt, euler, vel_prev, rho_prev, bounds, chunk_max):
    """Fluid particles bounds[0] .. bounds[-1] - 1, one Verlet step (Verlet 1967):
      r^{n+1} = r^n + dt v^n + dt^2/2 a^n,
      v^{n+1} = v^{n-1} + 2 dt a^n, rho^{n+1} = rho^{n-1} + 2 dt drho^n,
    or, when `euler`, v^{n+1} = v^n + dt a^n, rho^{n+1} = rho^n + dt drho^n (Monaghan 1992).
    vel_prev, rho_prev hold the state at n-1 and leave with the state at n;
    chunk_max[c] = max |v^n|^2 of chunk c."""
    dim = pos.shape[1]
    half_dt2 = 0.5 * dt * dt
    for c in prange(bounds.size - 1):
        vmax2 = 0.0
        for i in range(bounds[c], bounds[c + 1]):
            v2 = 0.0
            for k in range(dim):
                v = vel[i, k]
                v2 += v * v
                pos[i, k] += dt * v + half_dt2 * acc[i, k]
                if euler:
                    vel[i, k] = v + dt * acc[i, k]
                else:
                    vel[i, k] = vel_prev[i, k] + 2.0 * dt * acc[i, k]
                vel_prev[i, k] = v
            r = rho[i]
            rho[i] = (r + dt * drho[i]) if euler else (rho_prev[i] + 2.0 * dt * drho[i])
            rho_prev[i] = r
            if not (v2 <= vmax2):
                vmax2 = v2 if math.isfinite(v2) else math.inf
        chunk_max[c] = vmax2


@njit(cache=True)
def dbc_density_verlet(kind, rho, drho, dt, euler, rho0, rho_prev, active, n_active):
    """`verlet_update` for the density of DBC walls with fluid in reach, floored at rho0.
    Out of reach, drho = 0 and rho_prev = rho, so the density stays as it is."""
    for k in range(n_active):
        b = active[k]
        r = rho[b]
        if kind[b] == WALL_DBC:
            new = (r + dt * drho[b]) if euler else (rho_prev[b] + 2.0 * dt * drho[b])
            rho[b] = new if new >= rho0 else rho0
        rho_prev[b] = r


@njit(cache=True, parallel=True)
def apply_shifting(pos, gradc, divr, coef, surface_div, max_shift, bounds):
    """Lind et al. (2012), fluid particles bounds[0] .. bounds[-1] - 1: dr = -coef grad C,
    coef = A h^2 / 2, each component capped at `max_shift` (0.1 dp, as DualSPHysics).
    Particles whose position divergence is below `surface_div` lie on the free surface,
    where only the part of dr tangent to the surface may be kept; with the surface normal
    taken as -grad C/|grad C| (Lind et al. 2012) that part is zero, so surface particles
    are not shifted."""
    for c in prange(bounds.size - 1):
        for i in range(bounds[c], bounds[c + 1]):
            if divr[i] >= surface_div:
                _shift_particle(pos, gradc, i, coef, max_shift)


@njit(cache=True, parallel=True)
def apply_shifting_velocity(pos, vel, gradc, divr, coef, surface_div, max_shift, bounds):
    """Skillen et al. (2013), time-consistent: dr = -coef |u| grad C, coef = A h dt, so the
    shift per unit time scales with the flow speed, not with c0/h as the Lind form does;
    the same cap and free-surface treatment as `apply_shifting`."""
    dim = pos.shape[1]
    for c in prange(bounds.size - 1):
        for i in range(bounds[c], bounds[c + 1]):
            if divr[i] >= surface_div:
                speed2 = 0.0
                for k in range(dim):
                    speed2 += vel[i, k] * vel[i, k]
                _shift_particle(pos, gradc, i, coef * math.sqrt(speed2), max_shift)


@njit(cache=True, parallel=True)
def shift_vectors(vel, gradc, divr, coef, by_speed, surface_div, max_shift, bounds, shift):
    """shift[i] = the displacement `apply_shifting` (by_speed False: -coef grad C) or
    `apply_shifting_velocity` (by_speed True: -coef |u| grad C) would give fluid particle
    i, capped the same way; 0 where divr[i] < surface_div. Moves nothing."""
    dim = shift.shape[1]
    for c in prange(bounds.size - 1):
        for i in range(bounds[c], bounds[c + 1]):
            scale = 0.0
            if divr[i] >= surface_div:
                scale = coef
                if by_speed:
                    speed2 = 0.0
                    for k in range(dim):
                        speed2 += vel[i, k] * vel[i, k]
                    scale *= math.sqrt(speed2)
            for k in range(dim):
                d = -scale * gradc[i, k]
                shift[i, k] = min(max(d, -max_shift), max_shift)


@njit(cache=True, parallel=True)
def shift_with_density(pos, vel, vel_visc, rho, rho_prev, mass, inv_rho, shift, h, n_fluid,
                       taylor, st, fluid_start, solid_start, bounds, dvel):
    """Moves fluid particle i by shift[i] and counts the move in its density, as if the
    shift were part of its velocity in the continuity equation: rho_i *= 1 - div(dr)_i,
    div(dr)_i = sum_j V_j (dr_j - dr_i) . grad_i W_ij over fluid and solid neighbours
    (solids are not shifted). The particles keep their mass, so the density follows their
    spacing: a shift that crowds particles raises their pressure instead of adding volume
    no flux carried (the -rho div(du) term of the consistent shifting of Sun et al. 2019,
    CMAME 348:912, without its mass-flux term). rho_prev (the Verlet scheme's second
    level) is scaled alike. With `taylor`, the velocity is also carried to the new
    position, u_i += dr_i . grad u_i with grad u_i = sum_j V_j (u_j - u_i) grad_i W_ij
    (Lind et al. 2012's correction; solids count with vel_visc, their no-slip image), so
    a shift across a shear layer does not move momentum with it. dvel is scratch."""
    dim = pos.shape[1]
    iz = dim - 1
    alpha = wendland_alpha(h, dim)
    cut2 = 4.0 * h * h
    for c in prange(bounds.size - 1):
        cell_lo, cell_hi, run_shift = run_buffers()
        for i in range(bounds[c], bounds[c + 1]):
            x, y, z = point_xyz(pos[i], dim)
            sxi, syi, szi = point_xyz(shift[i], dim)
            uxi, uyi, uzi = point_xyz(vel[i], dim)
            div = 0.0
            gxx = gxy = gxz = gyx = gyy = gyz = gzx = gzy = gzz = 0.0
            nr = stencil_runs(x, y, z, st, cell_lo, cell_hi, run_shift)
            for r in range(nr):
                for part in range(2):
                    table = fluid_start if part == 0 else solid_start
                    for j in range(table[cell_lo[r]], table[cell_hi[r]]):
                        dx = x - pos[j, 0] - run_shift[r, 0]
                        dz = z - pos[j, iz] - run_shift[r, 2]
                        dy = (y - pos[j, 1] - run_shift[r, 1]) if dim == 3 else 0.0
                        r2 = dx * dx + dy * dy + dz * dz
                        if r2 >= cut2 or j == i:
                            continue
                        f = wendland_f(math.sqrt(r2), h, alpha) * mass[j] * inv_rho[j]
                        if j < n_fluid:
                            sxj, syj, szj = point_xyz(shift[j], dim)
                            uxj, uyj, uzj = point_xyz(vel[j], dim)
                        else:
                            sxj, syj, szj = 0.0, 0.0, 0.0
                            uxj, uyj, uzj = point_xyz(vel_visc[j], dim)
                        div += f * ((sxj - sxi) * dx + (syj - syi) * dy + (szj - szi) * dz)
                        if taylor:
                            # g_ab = d u_a / d x_b
                            gxx += f * (uxj - uxi) * dx
                            gxy += f * (uxj - uxi) * dy
                            gxz += f * (uxj - uxi) * dz
                            gyx += f * (uyj - uyi) * dx
                            gyy += f * (uyj - uyi) * dy
                            gyz += f * (uyj - uyi) * dz
                            gzx += f * (uzj - uzi) * dx
                            gzy += f * (uzj - uzi) * dy
                            gzz += f * (uzj - uzi) * dz
            factor = 1.0 - div
            rho[i] *= factor
            if rho_prev.shape[0] > 0:
                rho_prev[i] *= factor
            if taylor:
                dvel[i, 0] = gxx * sxi + gxy * syi + gxz * szi
                dvel[i, iz] = gzx * sxi + gzy * syi + gzz * szi
                if dim == 3:
                    dvel[i, 1] = gyx * sxi + gyy * syi + gyz * szi
    # positions and velocities move after every sum is taken: the sums above read them
    for i in prange(bounds[0], bounds[-1]):
        for k in range(dim):
            pos[i, k] += shift[i, k]
            if taylor:
                vel[i, k] += dvel[i, k]


@njit(cache=True, parallel=True)
def surface_band_div(pos, divr, surface_div, reach, st, fluid_start, bounds, band_div):
    """band_div[i] = divr[i], or 0 where fluid particle i has a free-surface particle
    (div r < surface_div) closer than `reach` (its kernel support): shifting then spares
    the whole band under the surface and acts only where the support holds no surface
    particle (the near-surface region of Sun et al. 2017, CMAME 315:25, left unshifted
    rather than projected)."""
    dim = pos.shape[1]
    reach2 = reach * reach
    for c in prange(bounds.size - 1):
        cell_lo, cell_hi, run_shift = run_buffers()
        for i in range(bounds[c], bounds[c + 1]):
            band_div[i] = divr[i]
            if divr[i] < surface_div:
                continue
            x, y, z = point_xyz(pos[i], dim)
            if fluid_within(x, y, z, pos, st, fluid_start, reach2, cell_lo, cell_hi,
                            run_shift, divr, surface_div):
                band_div[i] = 0.0


@njit(cache=True, inline="always")
def _shift_particle(pos, gradc, i, scale, max_shift):
    """pos[i] += -scale grad C[i], each component capped at +/- max_shift."""
    for k in range(pos.shape[1]):
        d = -scale * gradc[i, k]
        if d > max_shift:
            d = max_shift
        elif d < -max_shift:
            d = -max_shift
        pos[i, k] += d


@njit(cache=True, parallel=True)
def wrap_periodic(pos, first, last, lo, hi, periodic):
    dim = pos.shape[1]
    for i in prange(first, last):
        for k in range(dim):
            if periodic[k]:
                length = hi[k] - lo[k]
                if pos[i, k] >= hi[k]:
                    pos[i, k] -= length
                elif pos[i, k] < lo[k]:
                    pos[i, k] += length


@njit(cache=True, parallel=True)
def health_check(pos, vel, rho, lo, hi, periodic, rho_min, rho_max, v_warn, bounds, bad,
                 chunk_count):
    """Flags, per fluid particle (bounds[0] .. bounds[-1] - 1), bad[i] = 1 non-finite,
    2 density outside the band, 3 outside the domain, 4 speed above v_warn (0 if fine);
    chunk_count[c] = (flagged 1-3, flagged 4) of chunk c."""
    dim = pos.shape[1]
    for c in prange(bounds.size - 1):
        broken = 0
        fast = 0
        for i in range(bounds[c], bounds[c + 1]):
            flag = 0
            finite = math.isfinite(rho[i])
            for k in range(dim):
                finite = finite and math.isfinite(pos[i, k]) and math.isfinite(vel[i, k])
            if not finite:
                flag = 1
            elif rho[i] < rho_min or rho[i] > rho_max:
                flag = 2
            else:
                for k in range(dim):
                    if not periodic[k] and (pos[i, k] < lo[k] or pos[i, k] > hi[k]):
                        flag = 3
                if flag == 0:
                    v2 = 0.0
                    for k in range(dim):
                        v2 += vel[i, k] * vel[i, k]
                    if v2 > v_warn * v_warn:
                        flag = 4
            bad[i] = flag
            if flag == 4:
                fast += 1
            elif flag != 0:
                broken += 1
        chunk_count[c, 0] = broken
        chunk_count[c, 1] = fast


@njit(cache=True)
def fluid_max_speed(vel, n_fluid):
    """max |v| over the fluid (for the Mach report)."""
    best = 0.0
    for i in range(n_fluid):
        v2 = 0.0
        for k in range(vel.shape[1]):
            v2 += vel[i, k] * vel[i, k]
        if v2 > best:
            best = v2
    return math.sqrt(best)
