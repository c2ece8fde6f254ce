"""Compiled update kernels of the symplectic position-Verlet scheme (Leimkuhler et al.
1996, as in Dominguez et al. 2022 and the supplement of Lapillonne et al. 2025, S.1-S.2),
Lind et al. (2012) particle shifting, prescribed wall motion, periodic wrapping and the
per-step health check. The order of calls lives in stepper.py.
"""
import math

from numba import njit, prange

from .kinds import FLUID, WALL_DBC


@njit(cache=True, parallel=True)
def set_wall_velocity(kind, wall_id, wall_vel, vel, vel_visc):
    """Wall particles take the velocity of their wall; DBC walls also see it in viscosity."""
    dim = vel.shape[1]
    for i in prange(kind.size):
        if kind[i] != FLUID:
            for k in range(dim):
                vel[i, k] = wall_vel[wall_id[i], k]
                vel_visc[i, k] = wall_vel[wall_id[i], k]


@njit(cache=True, parallel=True)
def predictor(kind, pos, vel, rho, acc, drho, dt, pos_n, vel_n, rho_n):
    """r^{n+1/2} = r^n + dt/2 v^n, v^{n+1/2} = v^n + dt/2 a^n, rho^{n+1/2} = rho^n + dt/2 drho^n.
    Keeps the state at n in pos_n, vel_n, rho_n. Wall velocities are set separately."""
    dim = pos.shape[1]
    half = 0.5 * dt
    for i in prange(kind.size):
        rho_n[i] = rho[i]
        for k in range(dim):
            pos_n[i, k] = pos[i, k]
            vel_n[i, k] = vel[i, k]
            pos[i, k] += half * vel[i, k]
        if kind[i] == FLUID:
            for k in range(dim):
                vel[i, k] += half * acc[i, k]
            rho[i] += half * drho[i]
        elif kind[i] == WALL_DBC:
            rho[i] += half * drho[i]


@njit(cache=True, parallel=True)
def corrector(kind, pos, vel, rho, acc, drho, dt, rho0, pos_n, vel_n, rho_n):
    """v^{n+1} = v^n + dt a^{n+1/2}; r^{n+1} = r^n + dt (v^n + v^{n+1})/2;
    rho^{n+1} = rho^n (2 - eps)/(2 + eps), eps = -drho^{n+1/2} dt / rho^{n+1/2}.
    Wall velocities at n+1 must already be in `vel` for wall particles."""
    dim = pos.shape[1]
    for i in prange(kind.size):
        ki = kind[i]
        if ki == FLUID:
            for k in range(dim):
                vel[i, k] = vel_n[i, k] + dt * acc[i, k]
        for k in range(dim):
            pos[i, k] = pos_n[i, k] + 0.5 * dt * (vel_n[i, k] + vel[i, k])
        if ki == FLUID or ki == WALL_DBC:
            eps = -drho[i] * dt / rho[i]
            r = rho_n[i] * (2.0 - eps) / (2.0 + eps)
            if ki == WALL_DBC and r < rho0:
                r = rho0  # walls stay repulsive (Crespo et al. 2007 practice)
            rho[i] = r


@njit(cache=True, parallel=True)
def apply_shifting(kind, pos, gradc, divr, coef, surface_div, max_shift):
    """Lind et al. (2012): dr = -coef grad C, coef = A h^2 / 2, each component capped at
    `max_shift` (0.1 dp, as DualSPHysics). Particles whose position divergence is below
    `surface_div` lie on the free surface, where only the part of dr tangent to the
    surface may be kept; with the surface normal taken as -grad C/|grad C| (Lind et al.
    2012) that part is zero, so surface particles are not shifted."""
    dim = pos.shape[1]
    for i in prange(kind.size):
        if kind[i] != FLUID or divr[i] < surface_div:
            continue
        for k in range(dim):
            d = -coef * gradc[i, k]
            if d > max_shift:
                d = max_shift
            elif d < -max_shift:
                d = -max_shift
            pos[i, k] += d


@njit(cache=True, parallel=True)
def wrap_periodic(pos, lo, hi, periodic):
    dim = pos.shape[1]
    for i in prange(pos.shape[0]):
        for k in range(dim):
            if periodic[k]:
                length = hi[k] - lo[k]
                if pos[i, k] >= hi[k]:
                    pos[i, k] -= length
                elif pos[i, k] < lo[k]:
                    pos[i, k] += length


@njit(cache=True)
def health_check(kind, pos, vel, rho, lo, hi, periodic, rho_min, rho_max, v_max, bad):
    """Flags, per fluid particle, bad[i] = 1 non-finite, 2 density outside the band,
    3 outside the domain, 4 speed above v_max; returns the number flagged."""
    dim = pos.shape[1]
    count = 0
    for i in range(kind.size):
        bad[i] = 0
        if kind[i] != FLUID:
            continue
        finite = math.isfinite(rho[i])
        for k in range(dim):
            finite = finite and math.isfinite(pos[i, k]) and math.isfinite(vel[i, k])
        if not finite:
            bad[i] = 1
        elif rho[i] < rho_min or rho[i] > rho_max:
            bad[i] = 2
        else:
            v2 = 0.0
            for k in range(dim):
                v2 += vel[i, k] * vel[i, k]
            if v2 > v_max * v_max:
                bad[i] = 4
            for k in range(dim):
                if bad[i] == 0 and not periodic[k] and (pos[i, k] < lo[k] or pos[i, k] > hi[k]):
                    bad[i] = 3
        if bad[i] != 0:
            count += 1
    return count


@njit(cache=True)
def max_speed(vel):
    """max_i |v_i| without a temporary array."""
    best = 0.0
    for i in range(vel.shape[0]):
        v2 = 0.0
        for k in range(vel.shape[1]):
            v2 += vel[i, k] * vel[i, k]
        if v2 > best:
            best = v2
    return math.sqrt(best)


@njit(cache=True)
def fluid_max_accel(kind, acc):
    """max |a| over fluid particles and its index (NaN propagates as +inf)."""
    n = kind.size
    dim = acc.shape[1]
    best = 0.0
    for i in range(n):
        if kind[i] == FLUID:
            a2 = 0.0
            for k in range(dim):
                a2 += acc[i, k] * acc[i, k]
            if not (a2 <= best):  # catches NaN
                best = a2 if math.isfinite(a2) else math.inf
    return math.sqrt(best)
