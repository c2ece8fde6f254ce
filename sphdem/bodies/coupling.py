"""Fluid -> body coupling: the force and torque the fluid exerts on each body, summed from
its boundary particles (METHOD.md section 8): F = sum_k m_k a_k, T = sum_k (r_k - X) x
m_k a_k + M_k, with a_k the pair-pass acceleration of solid particle k, which holds only
the pair forces of its fluid neighbours (pressure and viscosity) and is exactly opposite
to what it exerts on them, and M_k the pass's laminar moment that moves each (non-central)
laminar pair force's lever arm from r_k to the pair's midpoint (fluid/interaction.py).
r_k - X takes the minimum image across periodic axes.

One parallel pass over the solids with fluid in reach; each thread sums into its own row
of a (threads, bodies, 7) buffer, reduced afterwards (no atomics, no Python loop). The
seventh column counts each body's wetted surface particles (within dp of its surface,
|normal_body| < 2 dp), for the rigid-rotation torque the stepper adds."""
import numpy as np
from numba import njit, prange

from ..neighbours import min_image


@njit(cache=True, parallel=True)
def body_force_torque(items, bounds, body, pos, acc, moment, mass, centre, periodic, lo, hi,
                      normal_body, surface2, buf):
    """buf[c, b] = (F, T, wetted surface particles) of body b (lab 3-vectors) summed over
    the solid particles items[bounds[c] : bounds[c+1]]; `moment` (lab 3-vectors) is each
    particle's torque beyond (r - X) x m a (the laminar lever-arm shift of the pair pass);
    periodic, lo, hi per array column; a particle is on the surface where
    |normal_body|^2 < surface2."""
    dim = pos.shape[1]
    for c in prange(bounds.size - 1):
        buf[c, :, :] = 0.0
        for k in range(bounds[c], bounds[c + 1]):
            i = items[k]
            b = body[i]
            m = mass[i]
            if dim == 2:
                f0, f1, f2 = m * acc[i, 0], 0.0, m * acc[i, 1]
                r0 = min_image(pos[i, 0] - centre[b, 0], 0, periodic, lo, hi)
                r1 = 0.0
                r2 = min_image(pos[i, 1] - centre[b, 2], 1, periodic, lo, hi)
            else:
                f0, f1, f2 = m * acc[i, 0], m * acc[i, 1], m * acc[i, 2]
                r0 = min_image(pos[i, 0] - centre[b, 0], 0, periodic, lo, hi)
                r1 = min_image(pos[i, 1] - centre[b, 1], 1, periodic, lo, hi)
                r2 = min_image(pos[i, 2] - centre[b, 2], 2, periodic, lo, hi)
            buf[c, b, 0] += f0
            buf[c, b, 1] += f1
            buf[c, b, 2] += f2
            buf[c, b, 3] += r1 * f2 - r2 * f1 + moment[i, 0]
            buf[c, b, 4] += r2 * f0 - r0 * f2 + moment[i, 1]
            buf[c, b, 5] += r0 * f1 - r1 * f0 + moment[i, 2]
            n2 = 0.0
            for k2 in range(dim):
                n2 += normal_body[i, k2] * normal_body[i, k2]
            if n2 < surface2:
                buf[c, b, 6] += 1.0


@njit(cache=True)
def reduce_chunks(buf, force, torque, wet):
    """force[b], torque[b], wet[b] = the sums over threads of buf[:, b]."""
    nb = buf.shape[1]
    for b in range(nb):
        w = 0.0
        for c in range(buf.shape[0]):
            w += buf[c, b, 6]
        wet[b] = w
        for d in range(3):
            f = 0.0
            t = 0.0
            for c in range(buf.shape[0]):
                f += buf[c, b, d]
                t += buf[c, b, 3 + d]
            force[b, d] = f
            torque[b, d] = t


def sum_forces(items, bounds, body, pos, acc, moment, mass, centre, periodic, lo, hi,
               normal_body, surface2, buf, force, torque, wet):
    """Per-body fluid force and torque into `force`, `torque` (nb, 3), and the count of
    wetted surface particles into `wet` (nb)."""
    body_force_torque(items, bounds, body, pos, acc, moment, mass, centre, periodic, lo, hi,
                      normal_body, surface2, buf)
    reduce_chunks(buf, force, torque, wet)
    return force, torque


def numpy_force_torque(body, pos, acc, moment, mass, centre, periodic, lo, hi, n_bodies):
    """The same sums, by plain numpy over all given particles (the reference the tests
    compare the compiled pass with)."""
    dim = pos.shape[1]
    cols = [0, 2] if dim == 2 else [0, 1, 2]
    f = np.zeros((len(body), 3))
    r = np.zeros((len(body), 3))
    f[:, cols] = mass[:, None] * acc
    d = pos - centre[body][:, cols]
    for k in range(dim):
        if periodic[k]:
            length = hi[k] - lo[k]
            d[:, k] -= length * np.round(d[:, k] / length)
    r[:, cols] = d
    t = np.cross(r, f) + moment
    force = np.zeros((n_bodies, 3))
    torque = np.zeros((n_bodies, 3))
    np.add.at(force, body, f)
    np.add.at(torque, body, t)
    return force, torque
