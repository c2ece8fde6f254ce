"""Fluid -> body coupling: the force and torque the fluid exerts on each body, summed from
its boundary particles (METHOD.md section 8): F = sum_k f_k, T = sum_k (r_k - X) x f_k
+ M_k, with f_k the sum of the pair forces solid particle k feels from its fluid
neighbours (pressure and viscosity), exactly opposite to what it exerts on them, and M_k
the laminar moment that moves each (non-central) laminar pair force's lever arm from r_k
to the pair's midpoint.

The pair pass (fluid/interaction.py) adds each fluid-solid pair's reaction into a
(chunks, bodies, 6) buffer, one row of bodies per thread, with the lever arms r_k - X
(minimum image across periodic axes) that `solid_arms` sets before it; `reduce_chunks`
sums the threads' rows (no atomics, no Python loop). `count_wetted` counts each body's
wetted surface particles (in the fluid's reach, within dp of its surface:
|normal_body| < 2 dp), for the rigid-rotation torque the stepper adds."""
import numpy as np
from numba import njit, prange

from ..neighbours import min_image


@njit(cache=True, parallel=True)
def solid_arms(items, n_items, body, pos, centre, periodic, lo, hi, arm):
    """arm[i] = r_i - X_body(i) (lab 3-vector, minimum image) of the solids items[:n_items]."""
    dim = pos.shape[1]
    for k in prange(n_items):
        i = items[k]
        b = body[i]
        if dim == 2:
            arm[i, 0] = min_image(pos[i, 0] - centre[b, 0], 0, periodic, lo, hi)
            arm[i, 1] = 0.0
            arm[i, 2] = min_image(pos[i, 1] - centre[b, 2], 1, periodic, lo, hi)
        else:
            for d in range(3):
                arm[i, d] = min_image(pos[i, d] - centre[b, d], d, periodic, lo, hi)


@njit(cache=True)
def reduce_chunks(buf, force, torque):
    """force[b], torque[b] = the sums over chunks of buf[:, b, 0:3] and buf[:, b, 3:6]."""
    for b in range(buf.shape[1]):
        for d in range(3):
            f = 0.0
            t = 0.0
            for c in range(buf.shape[0]):
                f += buf[c, b, d]
                t += buf[c, b, 3 + d]
            force[b, d] = f
            torque[b, d] = t


@njit(cache=True)
def count_wetted(items, n_items, body, normal_body, surface2, wet):
    """wet[b] = the solids items[:n_items] of body b with |normal_body|^2 < surface2."""
    wet[:] = 0.0
    dim = normal_body.shape[1]
    for k in range(n_items):
        i = items[k]
        n2 = 0.0
        for d in range(dim):
            n2 += normal_body[i, d] * normal_body[i, d]
        if n2 < surface2:
            wet[body[i]] += 1.0


def numpy_force_torque(body, pos, force, moment, centre, periodic, lo, hi, n_bodies):
    """Per-body force and torque, by plain numpy, from per-particle forces `force` (dim
    columns) and extra moments `moment` (lab 3-vectors) of the given particles: the
    reference the tests compare the compiled pass with."""
    dim = pos.shape[1]
    cols = [0, 2] if dim == 2 else [0, 1, 2]
    f = np.zeros((len(body), 3))
    r = np.zeros((len(body), 3))
    f[:, cols] = force
    d = pos - centre[body][:, cols]
    for k in range(dim):
        if periodic[k]:
            length = hi[k] - lo[k]
            d[:, k] -= length * np.round(d[:, k] / length)
    r[:, cols] = d
    t = np.cross(r, f) + moment
    out_f = np.zeros((n_bodies, 3))
    out_t = np.zeros((n_bodies, 3))
    np.add.at(out_f, body, f)
    np.add.at(out_t, body, t)
    return out_f, out_t
