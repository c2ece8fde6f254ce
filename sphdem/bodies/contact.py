"""Contacts between grains and with walls (soft-sphere DEM, METHOD.md section 9): the broad
phase, the Hertz-Mindlin contact law with per-contact history, and the sub-cycled
integration of the grains inside an SPH stage. Kernels are numba functions of arrays;
`Contacts` (below) owns the work space and drives them.

Contact law (materials.py for the pair rules and the damping that gives the restitution
exactly). For an overlap delta > 0 with unit normal n from grain i to its partner j and
the relative velocity of i's surface to j's at the contact point, v = v_n n + v_t:
  normal   F_n = max(k delta^(3/2) + alpha sqrt(m* k) delta^(1/4) v_n, 0),
           k = 4/3 E* sqrt(R*)                         3D: Hertz, damping of Tsuji et al. 1992
           F_n = max(k delta + alpha sqrt(m* k) v_n, 0), k = pi/4 E*
                                                        2D: line contact per unit length
  tangent  xi += v_t dt (the tangential spring's elongation, carried from step to step and
           turned into the current tangent plane at its length), k_t = 8 G* sqrt(R* delta)
           (3D, Mindlin 1949) or 4 G*/E* k (2D: the same ratio of tangential to normal
           stiffness), F_t = -k_t xi - c_t sqrt(m* k_t) v_t capped at mu F_n (Coulomb; when
           it slides the spring is reset to -F_t / k_t, Cundall & Strack 1979)
  rolling  'constant_torque': M_r = -mu_r R* F_n w / |w| for the relative angular velocity
           w = omega_i - omega_j (Zhou et al. 1999; Ai et al. 2011 model A), limited to
           the torque that stops w within the step (it never reverses it);
           'elastic_plastic' (Ai et al. 2011 model C): a rolling spring M_k -= k_r w_t dt
           (w_t: w in the tangent plane; carried, like xi, as the history's columns 3:6,
           and turned into the current tangent plane at its length), k_r = 2.25 k_n
           mu_r^2 R*^2 with k_n = dF_n/d delta, the slope of the elastic normal force, capped at
           |M_k| <= mu_r R* F_n; plus a damping -eta_r 2 sqrt(I_r k_r) w_t (I_r =
           1 / sum 1/(I + m r^2) over the two grains, the rolling inertia about the contact
           point; a wall counts as infinite) while the spring
           holds (none once it is fully mobilised), eta_r = ROLLING_DAMPING. Unlike the
           constant torque it holds a grain at rest under a torque below the cap (a
           sphere on a slope with tan(theta) < mu_r stays put); 'none'.
The force -F_n n + F_t acts on i at the middle of the overlap, its opposite on j; torques
about each centre of mass with minimum-image offsets across periodic axes.

Lubrication (grain_lubrication = 'squeeze'): the fluid a gap under ~dp cannot hold also
cannot drain: the SPH squeeze force between two disks saturates below ~1 dp (at the value
lubrication gives there; validation/lubrication.py) while the film's grows without bound.
For disks and spheres within `cutoff` of each other or of a wall (a plane, a* = R; each
partner has its own cutoff, where the SPH film saturates against it) the missing part of
the leading squeeze term is added along the normal,
  2D  F = -3 sqrt(2) pi mu a*^(3/2) (g^(-3/2) - cutoff^(-3/2)) v_n n   per unit length
  3D  F = -6 pi mu a*^2 (1/g - 1/cutoff) v_n n
(the Reynolds equation for the gap g + x^2 / 2a*: 2D integrated here, 3D Brenner 1961 /
Cox 1974), g clipped at min_gap a* (roughness; it also holds the force finite through a
contact), a* = R_i R_j / (R_i + R_j). It is integrated in the contact sub-steps with its
coefficient capped at LUB_STEP m* / dt_contact (m* = m_i m_j / (m_i + m_j), m for a wall), so
the explicit sub-steps stay stable without shortening them (c h / m* <= LUB_STEP for each
pair; a grain with n lubricated neighbours sees at most n LUB_STEP / 2): where the cap acts
the film would stop the relative motion within a sub-step, the capped damper stops it in a
few, letting the gap close by a few v dt_contact more, far under the roughness min_gap a*.
It is kept apart in `lubrication_force` so the SPH predictor's half-step kick leaves it
out (an explicit stiff damper there would send the half-step velocities the fluid pass
sees the wrong way; the corrector restarts from n).

Geometry: disks and spheres analytically, with each other and with walls. Other grains
(polygons, ellipses, ellipsoids, meshes) by level sets (levelset.py; Kawamoto et al.
2016): the surface nodes of each level-set grain against the partner's signed distance
(a sphere's, the other's grid in its body frame, or a wall's), the penetrating nodes
merged into one contact per pair at their depth-weighted normal and point; the overlap
is the deepest node's, refined by a quadratic fit of the depth over the nodes near it
(_peak_depth: without it a meshed sphere is up to 13 % low at delta = R/100; with it
within 0.4 %), and Hertz takes the volume-equivalent radii. Walls are planes (a tank is
its floor and sides, each a bounded plane: a grain in a corner touches two), solid
boxes, spheres (disks in 2D), cylinders and closed meshes (3D; the exact distance to the
nearest triangle, meshwall.py), each with its own signed distance; a moving wall carries
its displacement, a belt its surface velocity.

Broad phase: a cell grid of the grains' bounding spheres (cell >= the largest diameter
plus a skin) gives candidate pairs i < j within b_i + b_j + skin, kept as a Verlet list
until a grain has moved skin/2; a list per grain (CSR), built and searched in parallel.
The history xi lives with the candidate pair and moves with it when the list is rebuilt.

Time stepping (sub-cycling). The corrector of an SPH step restarts the grains from step
n and integrates them over dt with velocity Verlet (kick-drift-kick) in n_sub equal
sub-steps of at most the contact time step, recomputing the contacts in each and holding
the fluid's force and torque of the half step: the fluid step is not dragged down by the
contact stiffness. Without contacts the translation is exactly the one-stage corrector
of rigid.py; the rotation turns at the half-step angular momentum (rigid.py lets it vary
linearly over the stage), both second order.
The predictor advances the grains with the total force (fluid + contact) of step n. The
contact time step is the Hertz contact time of the stiffest pair (smallest, stiffest
grain) at the largest expected impact speed, divided by `steps_per_contact` (20). A
step whose grains can touch nothing within it (gap check) takes one sub-step; a scene
without fluid steps the grains alone (stepper.py).
"""
import math

import numba
import numpy as np
from numba import njit, prange

from ..neighbours import wrap_coordinate
from . import rigid
from .levelset import sample
from .materials import contact_time, pair_properties
from .meshwall import mesh_distance, mesh_wall_arrays

PLANE, BOX, SPHERE, CYLINDER, MESH = 0, 1, 2, 3, 4  # wall primitives (kernel codes)
NO_CONTACT, SPHERE_GRAIN, LEVELSET_GRAIN = -1, 0, 1   # grain contact geometry (kernel codes)
WALL_KINDS = {"plane": PLANE, "box": BOX, "sphere": SPHERE, "cylinder": CYLINDER,
              "mesh": MESH}
ROLLING = ("none", "constant_torque", "elastic_plastic")
ROLLING_DAMPING = 0.3   # eta_r of the elastic-plastic model: the value Ai et al. (2011) use
HISTORY = 6             # per-contact history: tangential spring xi (0:3), rolling spring (3:6)
BIG = 1e30
LUB_STEP = 0.25         # the squeeze damper's cap: c dt_contact / m* at most this


@njit(cache=True, inline="always")
def lubrication_coefficient(gap, rstar, mstar, cut, lub, law3d):
    """c in F = -c v_n n of the squeeze correction (module docstring) at surface gap `gap`
    for the reduced radius rstar and mass mstar, under the cutoff `cut` (the pair's or the
    wall's), capped at LUB_STEP mstar / dt_contact; lub = (mu, pair cutoff, wall cutoff,
    min_gap as a fraction of rstar, dt_contact)."""
    mu = lub[0]
    g = max(gap, lub[3] * rstar)
    if g >= cut:
        return 0.0
    if law3d:
        c = 6.0 * math.pi * mu * rstar * rstar * (1.0 / g - 1.0 / cut)
    else:
        c = 3.0 * math.sqrt(2.0) * math.pi * mu * rstar * math.sqrt(rstar) * (
            g ** -1.5 - cut ** -1.5)
    return min(c, LUB_STEP * mstar / lub[4])


# -- small vector helpers -------------------------------------------------------------
@njit(cache=True, inline="always")
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, inline="always")
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True, inline="always")
def _min_image(d, k, periodic, lo, hi):
    if periodic[k]:
        length = hi[k] - lo[k]
        if d > 0.5 * length:
            d -= length
        elif d < -0.5 * length:
            d += length
    return d


# -- the contact law ------------------------------------------------------------------
@njit(cache=True)
def contact_law(delta, n, vrel, vdrift, wrel, wdrift, xi, mstar, rstar, istar, iroll, prop,
                law3d, rolling, h, force, moment):
    """Force on i (`force`) and rolling moment on i (`moment`) of one contact; updates the
    history `xi` (HISTORY long) in place by the tangential part of `vdrift` h (the relative
    motion over the last drift) and, with the elastic-plastic rolling model, by `wdrift` h
    (the relative rotation over it); returns F_n. `vrel`, `wrel`: the relative velocity
    and angular velocity now (damping, friction). istar: the pair's inertia for relative
    rotation, 1 / (1/I_i + 1/I_j); iroll: Ai et al.'s rolling inertia about the contact
    point, 1 / (1/(I_i + m_i r_i^2) + 1/(I_j + m_j r_j^2)). prop = (E*, G*, alpha, c_t, mu,
    mu_r)."""
    estar, gstar, alpha, ct, mu, mur = prop[0], prop[1], prop[2], prop[3], prop[4], prop[5]
    vn = _dot(vrel, n)
    if law3d:
        k = 4.0 / 3.0 * estar * math.sqrt(rstar)
        root = math.sqrt(delta)
        fn = k * delta * root + alpha * math.sqrt(mstar * k) * math.sqrt(root) * vn
        kt = 8.0 * gstar * math.sqrt(rstar * delta)
        kn = 1.5 * k * root
    else:
        k = 0.25 * math.pi * estar
        fn = k * delta + alpha * math.sqrt(mstar * k) * vn
        kt = 4.0 * gstar / estar * k
        kn = k
    if fn < 0.0:
        fn = 0.0
    _into_tangent_plane(xi, 0, n)
    ctk = ct * math.sqrt(mstar * kt)
    ft2 = 0.0
    vdn = _dot(vdrift, n)
    for d in range(3):
        vt = vrel[d] - vn * n[d]
        xi[d] += (vdrift[d] - vdn * n[d]) * h
        force[d] = -kt * xi[d] - ctk * vt
        ft2 += force[d] * force[d]
    cap = mu * fn
    if ft2 > cap * cap:
        scale = cap / math.sqrt(ft2)
        for d in range(3):
            force[d] *= scale
            xi[d] = -force[d] / kt if kt > 0 else 0.0
    for d in range(3):
        force[d] -= fn * n[d]
        moment[d] = 0.0
    if rolling == 1 and mur > 0.0:
        w = math.sqrt(_dot(wrel, wrel))
        if w > 0.0:
            m = min(mur * rstar * fn, w * istar / h)
            for d in range(3):
                moment[d] = -m * wrel[d] / w
    elif rolling == 2 and mur > 0.0:
        _rolling_spring(n, wrel, wdrift, xi, kn * 2.25 * (mur * rstar) ** 2, mur * rstar * fn,
                        iroll, h, moment)
    return fn


@njit(cache=True, inline="always")
def _into_tangent_plane(xi, start, n):
    """The spring xi[start : start + 3] turned into the plane normal to n, at its length
    (the contact plane turns as the grains roll)."""
    old = 0.0
    xin = 0.0
    for d in range(3):
        old += xi[start + d] * xi[start + d]
        xin += xi[start + d] * n[d]
    new = 0.0
    for d in range(3):
        xi[start + d] -= xin * n[d]
        new += xi[start + d] * xi[start + d]
    if new > 0.0:
        scale = math.sqrt(old) / math.sqrt(new)
        for d in range(3):
            xi[start + d] *= scale


@njit(cache=True, inline="always")
def _inverse(x):
    """1 / x, BIG for x == 0 (an infinite inertia)."""
    return 1.0 / x if x > 0.0 else BIG


@njit(cache=True, inline="always")
def _rolling_compliance(inv_mass, inv_inertia, radius):
    """1 / (I + m r^2) of a grain (0 for a fixed or prescribed one: infinite inertia)."""
    if inv_mass == 0.0 or inv_inertia == 0.0:
        return 0.0
    return inv_mass * inv_inertia / (inv_mass + radius * radius * inv_inertia)


@njit(cache=True, inline="always")
def _rolling_spring(n, wrel, wdrift, xi, kr, cap, inertia, h, moment):
    """Elastic-plastic rolling moment (Ai et al. 2011 model C) into `moment`; the spring
    is xi[3:6]. Rolling is the relative rotation in the tangent plane (twist excluded).
    `inertia`: I_r, the rolling inertia about the contact point (Ai et al. 2011) that
    sets the critical damping 2 sqrt(I_r k_r)."""
    _into_tangent_plane(xi, 3, n)
    wn = _dot(wrel, n)
    wdn = _dot(wdrift, n)
    m2 = 0.0
    for d in range(3):
        xi[3 + d] -= kr * (wdrift[d] - wdn * n[d]) * h
        m2 += xi[3 + d] * xi[3 + d]
    if m2 >= cap * cap:
        # fully mobilised: the spring slides at the cap, no damping (none at F_n = 0)
        scale = cap / math.sqrt(m2) if m2 > 0.0 else 0.0
        for d in range(3):
            xi[3 + d] *= scale
            moment[d] = xi[3 + d]
    else:
        c = ROLLING_DAMPING * 2.0 * math.sqrt(inertia * kr)
        for d in range(3):
            moment[d] = xi[3 + d] - c * (wrel[d] - wn * n[d])


# -- walls ----------------------------------------------------------------------------
@njit(cache=True)
def wall_distance(kind, par, p, tol, grad, geo):
    """Signed distance from p to the wall's surface (positive on the open side) and its
    gradient (the outward normal at the nearest surface point); BIG when p is off a
    bounded plane's extent (grown by tol), or farther than tol from a mesh."""
    if kind == MESH:
        # geo[11:19]: the mesh walls (literal indices: numba types a tuple item by them)
        return mesh_distance(int(par[0]), p, tol, grad, geo[11], geo[12], geo[13], geo[14],
                             geo[15], geo[16], geo[17], geo[18])
    if kind == PLANE:
        d = 0.0
        for k in range(3):
            d += (p[k] - par[k]) * par[3 + k]
            grad[k] = par[3 + k]
        for k in range(3):
            q = p[k] - d * par[3 + k]
            if q < par[6 + k] - tol or q > par[9 + k] + tol:
                return BIG
        return d
    if kind == SPHERE:
        r = 0.0
        for k in range(3):
            grad[k] = p[k] - par[k]
            r += grad[k] * grad[k]
        r = math.sqrt(r)
        for k in range(3):
            grad[k] = grad[k] / r if r > 0 else 0.0
        return r - par[3]
    if kind == BOX:
        # outside: distance to the clamped point; inside: to the nearest face
        out2 = 0.0
        inside = -BIG
        face = 0
        for k in range(3):
            q = max(par[k] - p[k], p[k] - par[3 + k])
            if q > 0:
                out2 += q * q
            if q > inside:
                inside, face = q, k
        if out2 > 0:
            r = math.sqrt(out2)
            for k in range(3):
                c = min(max(p[k], par[k]), par[3 + k])
                grad[k] = (p[k] - c) / r
            return r
        for k in range(3):
            grad[k] = 0.0
        grad[face] = 1.0 if p[face] - par[3 + face] > par[face] - p[face] else -1.0
        return inside
    # CYLINDER: centre par[0:3], unit axis par[3:6], radius par[6], length par[7]
    t = 0.0
    for k in range(3):
        t += (p[k] - par[k]) * par[3 + k]
    r0 = p[0] - par[0] - t * par[3]
    r1 = p[1] - par[1] - t * par[4]
    r2 = p[2] - par[2] - t * par[5]
    rr = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    dr = rr - par[6]
    da = abs(t) - 0.5 * par[7]
    sign_t = 1.0 if t >= 0 else -1.0
    inv = 1.0 / rr if rr > 0 else 0.0
    if dr > 0 and da > 0:
        r = math.sqrt(dr * dr + da * da)
        grad[0] = (dr * r0 * inv + da * sign_t * par[3]) / r
        grad[1] = (dr * r1 * inv + da * sign_t * par[4]) / r
        grad[2] = (dr * r2 * inv + da * sign_t * par[5]) / r
        return r
    if dr > da:
        grad[0], grad[1], grad[2] = r0 * inv, r1 * inv, r2 * inv
        return dr
    for k in range(3):
        grad[k] = sign_t * par[3 + k]
    return da


@njit(cache=True)
def _accumulate(depth, x, normal, acc):
    """One penetrating node into acc = (sum w, sum w n (3), sum w x (3), max depth)."""
    acc[0] += depth
    for d in range(3):
        acc[1 + d] += depth * normal[d]
        acc[4 + d] += depth * x[d]
    acc[7] = max(acc[7], depth)


@njit(cache=True)
def _resolve(acc, mask3, n, arm):
    """Overlap (the deepest node's), unit normal and lever arm from the node sums."""
    if acc[0] <= 0.0:
        return 0.0
    norm = 0.0
    for d in range(3):
        n[d] = acc[1 + d] * mask3[d]
        norm += n[d] * n[d]
    norm = math.sqrt(norm)
    if norm == 0.0:
        return 0.0
    for d in range(3):
        n[d] /= norm
        arm[d] = acc[4 + d] / acc[0] * mask3[d]
    return acc[7]


@njit(cache=True)
def _rotate(R, v, out, transpose):
    for r in range(3):
        out[r] = 0.0
        for c in range(3):
            out[r] += (R[c, r] if transpose else R[r, c]) * v[c]


@njit(cache=True)
def _sample_grid(geo, grid, p, grad):
    """phi and grad of level-set grid `grid` at the body-frame point p."""
    phi, goff, gshape, gorigin, gspacing = geo[4], geo[5], geo[6], geo[7], geo[8]
    nx, ny, nz = gshape[grid, 0], gshape[grid, 1], gshape[grid, 2]
    view = phi[goff[grid]:goff[grid + 1]].reshape((nx, ny, nz))
    dim = 2 if ny == 1 else 3
    return sample(view, gorigin[grid], gspacing[grid], gshape[grid], dim, p, grad)


@njit(cache=True)
def _partner_phi(mode, x, pc, row, grid, radius, wkind, wpar, tol, geo, mask3, grad, tmp):
    """Signed distance from x (relative to grain a's centre) to a partner, and its unit
    outward normal `grad`: mode 0 a sphere of `radius` centred at pc; 1 the level set
    `grid` of body `row` centred at pc; 2 a wall, x + pc being the point in the wall's
    frame (pc = a's centre minus the wall's displacement)."""
    if mode == 2:
        for d in range(3):
            tmp[d] = (x[d] + pc[d]) * mask3[d]
        return wall_distance(wkind, wpar, tmp, tol, grad, geo)
    for d in range(3):
        tmp[d] = x[d] - pc[d]
    if mode == 0:
        r = math.sqrt(_dot(tmp, tmp))
        for d in range(3):
            grad[d] = tmp[d] / r if r > 0 else 0.0
        return r - radius
    rot = geo[9]
    _rotate(rot[row], tmp, tmp[3:6], True)
    phi = _sample_grid(geo, grid, tmp[3:6], tmp[6:9])
    _rotate(rot[row], tmp[6:9], grad, False)
    gn = math.sqrt(_dot(grad, grad))
    for d in range(3):
        grad[d] = grad[d] / gn if gn > 0 else 0.0
    return phi


@njit(cache=True)
def _solve(m, n):
    """Solve the n x n system m[:, :n] x = m[:, n] in place (Gauss, partial pivoting);
    False when singular."""
    for c in range(n):
        piv = c
        for r in range(c + 1, n):
            if abs(m[r, c]) > abs(m[piv, c]):
                piv = r
        if abs(m[piv, c]) < 1e-300:
            return False
        for k in range(n + 1):
            m[c, k], m[piv, k] = m[piv, k], m[c, k]
        for r in range(n):
            if r != c:
                f = m[r, c] / m[c, c]
                for k in range(c, n + 1):
                    m[r, k] -= f * m[c, k]
    for r in range(n):
        m[r, n] /= m[r, r]
    return True


@njit(cache=True)
def _peak_depth(src_row, src_grid, shift, sign, mode, pc, row, grid, radius, wkind, wpar,
                tol, deep, n, reach, band, geo, mask3, work):
    """The overlap of a level-set grain into its partner, from a quadratic fit of the
    depth -phi_partner over the grain's surface nodes within `reach` of its deepest node
    deep[:3] (in the tangent plane normal to n): the deepest node alone misses the true
    overlap by up to s^2 / (8 R*) for a node spacing s (13 % of the force of a meshed
    sphere at delta = R / 100); the fitted peak recovers it where the surfaces are curved.
    Only nodes at most `band` shallower than the deepest enter the fit (not the far side
    of a corner); a flat contact (no maximum) keeps the deepest node's depth. The result
    may be negative: no contact."""
    node_start, nodes, rot = geo[1], geo[2], geo[9]
    x, gb, tmp, m = work[7], work[8], work[10:12].ravel(), work[14:21]
    e1, e2 = work[9], work[21]
    law3d = mask3[1] > 0
    # a tangent basis
    if law3d:
        a = 0 if abs(n[0]) < 0.9 else 1
        for d in range(3):
            e1[d] = (1.0 if d == a else 0.0) - n[a] * n[d]
        norm = math.sqrt(_dot(e1, e1))
        for d in range(3):
            e1[d] /= norm
        _cross(n, e1, e2)
    else:
        e1[0], e1[1], e1[2] = n[2], 0.0, -n[0]
    nu = 6 if law3d else 3
    m[:, :] = 0.0
    count = 0
    basis = work[24]
    for k in range(node_start[src_grid], node_start[src_grid + 1]):
        _rotate(rot[src_row], nodes[k], x, False)
        for d in range(3):
            x[d] = (x[d] - (shift[d] if sign < 0 else 0.0)) * mask3[d]
        r2 = 0.0
        for d in range(3):
            r2 += (x[d] - deep[d]) ** 2
        if r2 > reach * reach:
            continue
        p = x
        if sign > 0 and mode != 2:
            for d in range(3):
                tmp[9 + d] = x[d]
            p = tmp[9:12]
        phi = _partner_phi(mode, p, pc, row, grid, radius, wkind, wpar, tol, geo, mask3, gb,
                           tmp)
        if phi >= BIG or -phi < deep[3] - band:
            continue
        u = v = 0.0
        for d in range(3):
            u += (x[d] - deep[d]) * e1[d]
            v += (x[d] - deep[d]) * e2[d] if law3d else 0.0
        if law3d:
            basis[0], basis[1], basis[2] = 1.0, u, v
            basis[3], basis[4], basis[5] = u * u, u * v, v * v
        else:
            basis[0], basis[1], basis[2] = 1.0, u, u * u
        for r in range(nu):
            for c in range(nu):
                m[r, c] += basis[r] * basis[c]
            m[r, nu] -= basis[r] * phi
        count += 1
    if count < nu + 2 or not _solve(m, nu):
        return deep[3]
    c = m[:nu, nu]
    if law3d:
        det = 4.0 * c[3] * c[5] - c[4] * c[4]
        if not (c[3] < 0.0 and det > 0.0):
            return deep[3]
        us = (-2.0 * c[5] * c[1] + c[4] * c[2]) / det
        vs = (c[4] * c[1] - 2.0 * c[3] * c[2]) / det
        if us * us + vs * vs > reach * reach:
            return deep[3]
        peak = c[0] + c[1] * us + c[2] * vs + c[3] * us * us + c[4] * us * vs + c[5] * vs * vs
    else:
        if not c[2] < 0.0:
            return deep[3]
        us = -c[1] / (2.0 * c[2])
        if abs(us) > reach:
            return deep[3]
        peak = c[0] - c[1] * c[1] / (4.0 * c[2])
    return max(peak, deep[3])


@njit(cache=True)
def _track_deepest(depth, x, normal, deep, deep_n):
    if depth > deep[3]:
        deep[3] = depth
        for d in range(3):
            deep[d] = x[d]
            deep_n[d] = normal[d]


@njit(cache=True)
def _finish_levelset(acc, best, fallback, mask3, n, arm):
    """The contact of the node sums and the fitted peak `best`: where nodes penetrate,
    their normal and point with the larger of the two overlaps; where only the fit
    reaches (a curved surface between nodes), the deepest node's normal and point."""
    delta = _resolve(acc, mask3, n, arm)
    if delta > 0.0:
        return max(delta, best)
    if best <= 0.0:
        return 0.0
    for d in range(3):
        arm[d] = fallback[d] * mask3[d]
        n[d] = fallback[4 + d]
    return best


@njit(cache=True)
def levelset_wall(g, b, centre, wall_kind, wall_par, wall_shift, w, bound, radius, geo,
                  mask3, n, arm, work):
    """Overlap of level-set grain g (body row b) with wall w: its surface nodes against
    the wall's signed distance (Kawamoto et al. 2016), the deepest refined by a fit
    (_peak_depth); fills the normal (grain to wall) and lever arm."""
    node_start, nodes, grid, rot = geo[1], geo[2], geo[3][g], geo[9]
    acc, x, p, grad, nrm, deep = work[0], work[1], work[2], work[3], work[4], work[5]
    deep_n = work[22]
    acc[:] = 0.0
    deep[3] = -BIG
    for k in range(node_start[grid], node_start[grid + 1]):
        _rotate(rot[b], nodes[k], x, False)
        for d in range(3):
            p[d] = (centre[b, d] + x[d] - wall_shift[w, d]) * mask3[d]
        dist = wall_distance(wall_kind[w], wall_par[w], p, bound, grad, geo)
        if dist >= BIG or dist < -bound:
            continue
        for d in range(3):
            nrm[d] = -grad[d] * mask3[d]
        _track_deepest(-dist, x, nrm, deep, deep_n)
        if dist < 0.0:
            _accumulate(-dist, x, nrm, acc)
    reach = geo[10][grid]
    band = reach * reach / radius
    best = -BIG
    if deep[3] > -band:
        pc, zero = work[6], work[13]
        for d in range(3):
            pc[d] = centre[b, d] - wall_shift[w, d]
            zero[d] = 0.0
        best = _peak_depth(b, grid, zero, 1.0, 2, pc, 0, 0, 0.0, wall_kind[w], wall_par[w],
                           bound, deep, deep_n, reach, band, geo, mask3, work)
    fallback = work[23]
    for d in range(3):
        fallback[d] = deep[d]
        fallback[4 + d] = deep_n[d]
    return _finish_levelset(acc, best, fallback, mask3, n, arm)


@njit(cache=True, parallel=True)
def wall_contacts(first_row, centre, vel, omega, vel_d, omega_d, radius, bound, inv_mass,
                  inv_inertia_s, mat, wall_kind, wall_par, wall_mat, wall_shift, wall_vel,
                  wall_xi, wall_on, table, nmat, law3d, rolling, h, mask3, geo, lub, force,
                  torque, count, normal_force, lub_force, nthreads):
    """Every grain against every wall: force and torque into rows first_row + g of
    `force`, `torque` (overwritten), touching walls into count, |F_n| into normal_force;
    with lub[0] > 0 the squeeze correction of disks and spheres within lub[2] of a wall
    (in force, and apart in lub_force, overwritten)."""
    ng = radius.size
    nw = wall_kind.size
    kind = geo[0]
    # one scratch set per thread, not per grain (no allocation per item)
    nchunk = max(1, min(nthreads, ng))
    for chunk in prange(nchunk):
        p = np.empty(3)
        grad = np.empty(3)
        n = np.empty(3)
        arm = np.empty(3)
        vrel = np.empty(3)
        vdr = np.empty(3)
        wxr = np.empty(3)
        f = np.empty(3)
        m = np.empty(3)
        tq = np.empty(3)
        work = np.empty((25, 9))
        for g in range(chunk * ng // nchunk, (chunk + 1) * ng // nchunk):
            b = first_row + g
            for d in range(3):
                force[b, d] = 0.0
                torque[b, d] = 0.0
            count[b] = 0
            normal_force[b] = 0.0
            for d in range(3):
                lub_force[b, d] = 0.0
            for w in range(nw):
                lubricated = False
                if kind[g] == SPHERE_GRAIN:
                    for d in range(3):
                        p[d] = (centre[b, d] - wall_shift[w, d]) * mask3[d]
                    dist = wall_distance(wall_kind[w], wall_par[w], p, radius[g] + lub[2],
                                         grad, geo)
                    delta = radius[g] - dist
                    if dist >= BIG or dist < -radius[g]:
                        delta = 0.0
                    else:
                        lubricated = lub[0] > 0.0 and -delta < lub[2]
                    for d in range(3):
                        n[d] = -grad[d] * mask3[d]
                        arm[d] = n[d] * (radius[g] - 0.5 * delta)
                elif kind[g] == LEVELSET_GRAIN:
                    delta = levelset_wall(g, b, centre, wall_kind, wall_par, wall_shift, w,
                                          bound[g], radius[g], geo, mask3, n, arm, work)
                else:
                    delta = 0.0
                if delta <= 0.0:
                    wall_on[g, w] = 0
                    for d in range(HISTORY):
                        wall_xi[g, w, d] = 0.0
                if lubricated:
                    # the wall is a plane to the film: a* = R
                    c = lubrication_coefficient(-delta, radius[g], 1.0 / max(inv_mass[g], 1e-300),
                                                lub[2], lub, law3d)
                    vn = 0.0
                    for d in range(3):
                        vn += (vel[b, d] - wall_vel[w, d]) * mask3[d] * n[d]
                    for d in range(3):
                        fl = -c * vn * n[d]
                        force[b, d] += fl
                        lub_force[b, d] += fl
                if delta <= 0.0:
                    continue
                _cross(omega[b], arm, wxr)
                for d in range(3):
                    vrel[d] = (vel[b, d] + wxr[d] - wall_vel[w, d]) * mask3[d]
                _cross(omega_d[b], arm, wxr)
                for d in range(3):
                    vdr[d] = (vel_d[b, d] + wxr[d] - wall_vel[w, d]) * mask3[d]
                prop = table[mat[g] * nmat + wall_mat[w]]
                fn = contact_law(delta, n, vrel, vdr, omega[b], omega_d[b], wall_xi[g, w],
                                 1.0 / inv_mass[g], radius[g], 1.0 / inv_inertia_s[g],
                                 _inverse(_rolling_compliance(inv_mass[g], inv_inertia_s[g],
                                                              radius[g])),
                                 prop, law3d, rolling, h, f, m)
                wall_on[g, w] = 1
                _cross(arm, f, tq)
                for d in range(3):
                    force[b, d] += f[d]
                    torque[b, d] += tq[d] + m[d]
                count[b] += 1
                normal_force[b] += fn


    # -- grain pairs ----------------------------------------------------------------------
@njit(cache=True)
def bin_grains(centre, first_row, lo, cell, ncell, cell_of, order, cell_start):
    """Counting sort of the grains by the cell of their centre (clamped into the grid)."""
    ng = cell_of.size
    total = ncell[0] * ncell[1] * ncell[2]
    cell_start[:] = 0
    for g in range(ng):
        idx = 0
        for k in range(3):
            c = int(math.floor((centre[first_row + g, k] - lo[k]) / cell[k]))
            c = min(max(c, 0), ncell[k] - 1)
            idx = idx * ncell[k] + c
        cell_of[g] = idx
        cell_start[idx + 1] += 1
    for c in range(total):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:-1].copy()
    for g in range(ng):
        c = cell_of[g]
        order[fill[c]] = g
        fill[c] += 1


@njit(cache=True, inline="always")
def _axis_cells(c, n, periodic, out):
    """The distinct neighbouring cell indices of c along one axis (1 to 3 of them)."""
    m = 0
    for off in (-1, 0, 1):
        x = c + off
        if periodic:
            x = (x + n) % n
        elif x < 0 or x >= n:
            continue
        dup = False
        for q in range(m):
            if out[q] == x:
                dup = True
        if not dup:
            out[m] = x
            m += 1
    return m


@njit(cache=True, parallel=True)
def candidate_pairs(centre, first_row, bound, skin, lo, cell, ncell, periodic, plo, phi,
                    cell_of, order, cell_start, counts, start, partner, fill_pass):
    """Pairs i < j whose bounding spheres are within skin: counted (fill_pass False) into
    counts, or written (True) into partner[start[i]:start[i+1]]."""
    ng = cell_of.size
    for i in prange(ng):
        cx = np.empty(3, np.int64)
        cy = np.empty(3, np.int64)
        cz = np.empty(3, np.int64)
        idx = cell_of[i]
        c2 = idx % ncell[2]
        c1 = (idx // ncell[2]) % ncell[1]
        c0 = idx // (ncell[2] * ncell[1])
        n0 = _axis_cells(c0, ncell[0], periodic[0], cx)
        n1 = _axis_cells(c1, ncell[1], periodic[1], cy)
        n2 = _axis_cells(c2, ncell[2], periodic[2], cz)
        k = start[i] if fill_pass else 0
        bi = first_row + i
        for a in range(n0):
            for b in range(n1):
                for c in range(n2):
                    cc = (cx[a] * ncell[1] + cy[b]) * ncell[2] + cz[c]
                    for s in range(cell_start[cc], cell_start[cc + 1]):
                        j = order[s]
                        if j <= i:
                            continue
                        bj = first_row + j
                        r2 = 0.0
                        for d in range(3):
                            dd = _min_image(centre[bj, d] - centre[bi, d], d, periodic, plo, phi)
                            r2 += dd * dd
                        reach = bound[i] + bound[j] + skin
                        if r2 < reach * reach:
                            if fill_pass:
                                partner[k] = j
                            k += 1
        if not fill_pass:
            counts[i] = k


@njit(cache=True, parallel=True)
def carry_history(old_start, old_partner, old_xi, old_on, start, partner, xi, on):
    """The history of pairs that stay candidates moves to their place in the new list."""
    ng = start.size - 1
    for i in prange(ng):
        for k in range(start[i], start[i + 1]):
            j = partner[k]
            for d in range(HISTORY):
                xi[k, d] = 0.0
            on[k] = 0
            for q in range(old_start[i], old_start[i + 1]):
                if old_partner[q] == j:
                    for d in range(HISTORY):
                        xi[k, d] = old_xi[q, d]
                    on[k] = old_on[q]
                    break


@njit(cache=True)
def _nodes_into(src, src_row, dst, dst_row, shift, sign, centre, radius, geo, mask3, acc,
                work):
    """Surface nodes of level-set grain src, placed relative to grain a's centre by
    `shift` (0 for a itself, -D for b), against grain dst (a sphere or a level set):
    the penetrating ones into acc with the normal from a to b (`sign` +1 when src is a)."""
    kind, node_start, nodes, grid_of, rot = geo[0], geo[1], geo[2], geo[3], geo[9]
    x, p, grad, nrm, deep, deep_n = work[1], work[2], work[3], work[4], work[5], work[22]
    deep[3] = -BIG
    grid = grid_of[src]
    for k in range(node_start[grid], node_start[grid + 1]):
        _rotate(rot[src_row], nodes[k], x, False)      # relative to src's centre
        for d in range(3):
            if sign > 0:            # src = a: x stays, p relative to b = x - D
                p[d] = (x[d] + shift[d]) * mask3[d]
                x[d] *= mask3[d]
            else:                   # src = b: relative to a = x + D, and dst = a
                x[d] = (x[d] - shift[d]) * mask3[d]
                p[d] = x[d]
        if kind[dst] == SPHERE_GRAIN:
            r2 = 0.0
            for d in range(3):
                r2 += p[d] * p[d]
            r = math.sqrt(r2)
            phi = r - radius[dst]
            for d in range(3):
                grad[d] = p[d] / r if r > 0 else 0.0
        else:
            _rotate(rot[dst_row], p, nrm, True)
            phi = _sample_grid(geo, grid_of[dst], nrm, grad)
            _rotate(rot[dst_row], grad, nrm, False)
            gn = math.sqrt(_dot(nrm, nrm))
            for d in range(3):
                grad[d] = nrm[d] / gn if gn > 0 else 0.0
        if phi >= BIG:
            continue
        for d in range(3):
            nrm[d] = -sign * grad[d] * mask3[d]
        _track_deepest(-phi, x, nrm, deep, deep_n)
        if phi < 0.0:
            _accumulate(-phi, x, nrm, acc)


@njit(cache=True)
def levelset_pair(i, j, bi, bj, dvec, centre, radius, geo, mask3, n, ai, work):
    """Overlap of grains i and j when either is a level set: the nodes of each level set
    against the other (Kawamoto et al. 2016), merged into one contact (deepest overlap,
    depth-weighted normal and point). dvec = X_j - X_i (minimum image)."""
    kind, grid_of = geo[0], geo[3]
    acc, deep = work[0], work[5]
    acc[:] = 0.0
    shift, zero = work[12], work[13]
    for d in range(3):
        zero[d] = 0.0
        shift[d] = -dvec[d]
    best = -BIG
    fallback, deep_n = work[23], work[22]
    for side in range(2):
        # (int64 each: a prange index is unsigned and would unify to float)
        src = np.int64(i) if side == 0 else np.int64(j)
        dst = np.int64(j) if side == 0 else np.int64(i)
        src_row = np.int64(bi) if side == 0 else np.int64(bj)
        dst_row = np.int64(bj) if side == 0 else np.int64(bi)
        if kind[src] != LEVELSET_GRAIN:
            continue
        sign = 1.0 if side == 0 else -1.0
        _nodes_into(src, src_row, dst, dst_row, shift, sign, centre, radius, geo, mask3, acc,
                    work)
        reach = geo[10][grid_of[src]]
        band = reach * reach / radius[src]
        if deep[3] <= -band:
            continue
        # the deepest node refined by a fit; the partner's centre relative to X_i
        pc = dvec if side == 0 else zero
        mode = 0 if kind[dst] == SPHERE_GRAIN else 1
        peak = _peak_depth(src_row, grid_of[src], shift, sign, mode, pc, dst_row,
                           grid_of[dst], radius[dst], 0, geo[8][:1], 0.0, deep, deep_n,
                           reach, band, geo, mask3, work)
        if peak > best:
            best = peak
            for d in range(3):
                fallback[d] = deep[d]
                fallback[4 + d] = deep_n[d]
    return _finish_levelset(acc, best, fallback, mask3, n, ai)


@njit(cache=True, parallel=True)
def pair_contacts(first_row, start, partner, xi, on, centre, vel, omega, vel_d, omega_d,
                  radius, inv_mass, inv_inertia_s, mat, table, nmat, law3d, rolling, h,
                  periodic, plo, phi, mask3, geo, lub, pair_force, pair_ti, pair_tj, pair_fn,
                  pair_lub, nthreads):
    """Candidate pairs: force on i, torques on i and j, |F_n| per pair. Disks and spheres
    analytically, level-set grains by their nodes; with lub[0] > 0 the squeeze correction
    of disks and spheres within lub[1] of each other (in the pair force, and apart in
    pair_lub)."""
    ng = start.size - 1
    kind = geo[0]
    # one scratch set per thread, not per grain (no allocation per item)
    nchunk = max(1, min(nthreads, ng))
    for chunk in prange(nchunk):
        n = np.empty(3)
        dvec = np.empty(3)
        ai = np.empty(3)
        aj = np.empty(3)
        vi = np.empty(3)
        vj = np.empty(3)
        vrel = np.empty(3)
        vdr = np.empty(3)
        wrel = np.empty(3)
        wdr = np.empty(3)
        f = np.empty(3)
        m = np.empty(3)
        work = np.empty((25, 9))
        for i in range(chunk * ng // nchunk, (chunk + 1) * ng // nchunk):
            bi = first_row + i
            for k in range(start[i], start[i + 1]):
                j = partner[k]
                bj = first_row + j
                r2 = 0.0
                for d in range(3):
                    dvec[d] = _min_image(centre[bj, d] - centre[bi, d], d, periodic, plo, phi) * mask3[d]
                    r2 += dvec[d] * dvec[d]
                dist = math.sqrt(r2)
                lubricated = False
                if kind[i] < 0 or kind[j] < 0:
                    delta = 0.0
                elif kind[i] == SPHERE_GRAIN and kind[j] == SPHERE_GRAIN:
                    delta = radius[i] + radius[j] - dist
                    if dist > 0.0:
                        lubricated = lub[0] > 0.0 and -delta < lub[1]
                        for d in range(3):
                            n[d] = dvec[d] / dist
                            ai[d] = n[d] * (radius[i] - 0.5 * delta)
                else:
                    delta = levelset_pair(i, j, bi, bj, dvec, centre, radius, geo, mask3, n, ai,
                                          work)
                touching = delta > 0.0 and dist > 0.0
                if not touching:
                    on[k] = 0
                    pair_fn[k] = 0.0
                    for d in range(HISTORY):
                        xi[k, d] = 0.0
                    for d in range(3):
                        pair_force[k, d] = 0.0
                        pair_ti[k, d] = 0.0
                        pair_tj[k, d] = 0.0
                        pair_lub[k, d] = 0.0
                    if not lubricated:
                        continue
                for d in range(3):
                    aj[d] = ai[d] - dvec[d]
                _cross(omega[bi], ai, vi)
                _cross(omega[bj], aj, vj)
                for d in range(3):
                    vrel[d] = (vel[bi, d] + vi[d] - vel[bj, d] - vj[d]) * mask3[d]
                    wrel[d] = omega[bi, d] - omega[bj, d]
                    wdr[d] = omega_d[bi, d] - omega_d[bj, d]
                _cross(omega_d[bi], ai, vi)
                _cross(omega_d[bj], aj, vj)
                for d in range(3):
                    vdr[d] = (vel_d[bi, d] + vi[d] - vel_d[bj, d] - vj[d]) * mask3[d]
                rstar = radius[i] * radius[j] / (radius[i] + radius[j])
                if touching:
                    # fixed and prescribed grains have zero inverse mass and inertia
                    mstar = 1.0 / (inv_mass[i] + inv_mass[j])
                    istar = 1.0 / (inv_inertia_s[i] + inv_inertia_s[j])
                    iroll = _inverse(_rolling_compliance(inv_mass[i], inv_inertia_s[i], radius[i])
                                     + _rolling_compliance(inv_mass[j], inv_inertia_s[j],
                                                           radius[j]))
                    prop = table[mat[i] * nmat + mat[j]]
                    pair_fn[k] = contact_law(delta, n, vrel, vdr, wrel, wdr, xi[k], mstar, rstar,
                                             istar, iroll, prop, law3d, rolling, h, f, m)
                    on[k] = 1
                else:
                    for d in range(3):
                        f[d] = 0.0
                        m[d] = 0.0
                if lubricated:
                    c = lubrication_coefficient(-delta, rstar,
                                                1.0 / max(inv_mass[i] + inv_mass[j], 1e-300),
                                                lub[1], lub, law3d)
                    vn = _dot(vrel, n)
                    for d in range(3):
                        pair_lub[k, d] = -c * vn * n[d]
                        f[d] += pair_lub[k, d]
                else:
                    for d in range(3):
                        pair_lub[k, d] = 0.0
                _cross(ai, f, vi)
                _cross(aj, f, vj)
                for d in range(3):
                    pair_force[k, d] = f[d]
                    pair_ti[k, d] = vi[d] + m[d]
                    pair_tj[k, d] = -vj[d] - m[d]


@njit(cache=True)
def add_pairs(first_row, start, partner, on, pair_force, pair_ti, pair_tj, pair_fn, pair_lub,
              force, torque, count, normal_force, lub_force):
    """Pair forces and torques into the grains' rows (serial: no write conflicts); a pair
    out of reach has them zero, a lubricated one not touching is not counted."""
    ng = start.size - 1
    for i in range(ng):
        bi = first_row + i
        for k in range(start[i], start[i + 1]):
            bj = first_row + partner[k]
            for d in range(3):
                force[bi, d] += pair_force[k, d]
                force[bj, d] -= pair_force[k, d]
                torque[bi, d] += pair_ti[k, d]
                torque[bj, d] += pair_tj[k, d]
                lub_force[bi, d] += pair_lub[k, d]
                lub_force[bj, d] -= pair_lub[k, d]
            if not on[k]:
                continue
            count[bi] += 1
            count[bj] += 1
            normal_force[bi] += pair_fn[k]
            normal_force[bj] += pair_fn[k]


@njit(cache=True)
def max_displacement2(centre, first_row, ref, periodic, plo, phi):
    worst = 0.0
    for g in range(ref.shape[0]):
        r2 = 0.0
        for d in range(3):
            dd = _min_image(centre[first_row + g, d] - ref[g, d], d, periodic, plo, phi)
            r2 += dd * dd
        worst = max(worst, r2)
    return worst


# -- sub-stepping ---------------------------------------------------------------------
@njit(cache=True)
def kick(first_row, ng, free, half, vel, angmom, omega, quat, inv_inertia, mass, held_force,
         held_torque, cforce, ctorque, mask3):
    """V += half (F_held + F_contact)/M, L += half (T_held + T_contact) for free grains."""
    R = np.empty((3, 3))
    for g in range(ng):
        b = first_row + g
        if not free[b]:
            continue
        for d in range(3):
            vel[b, d] += half * (held_force[b, d] + cforce[b, d]) / mass[b] * mask3[d]
            angmom[b, d] += half * (held_torque[b, d] + ctorque[b, d])
        rigid._omega_from_angmom(quat[b], inv_inertia[b], angmom[b], omega[b], R)


@njit(cache=True)
def drift_predict(first_row, ng, moving, free, h, centre, quat, vel, angmom, omega,
                  inv_inertia, periodic, lo, hi, mask3, mass, held_force, held_torque,
                  cforce, ctorque, vel_p, omega_p, ref):
    """One pass over the grains: the drift (X += h V; the orientation over h at constant
    L for free grains or omega for prescribed ones: exactly where omega stays constant,
    in 2D about y and for isotropic inertia, else by RK4, rigid.py), the velocities at
    the drift's end V + h/2 (F_held + F_contact)/M with the last contact force (contact
    damping and friction act at them: the drift velocity would lag by half a sub-step, a
    first-order error in the restitution), and the largest displacement^2 since the
    candidate list was built. Grains not free keep their velocities."""
    planar = mask3[1] == 0.0
    zero = np.zeros(3)
    R = np.empty((3, 3))
    L = np.empty(3)
    scratch = np.empty((10, 4))
    half = 0.5 * h
    worst = 0.0
    for g in range(ng):
        b = first_row + g
        if moving[b]:
            for d in range(3):
                centre[b, d] = wrap_coordinate(centre[b, d] + h * vel[b, d], d, periodic, lo,
                                               hi)
            ii = inv_inertia[b]
            isotropic = (ii[0, 1] == 0.0 and ii[0, 2] == 0.0 and ii[1, 2] == 0.0
                         and ii[0, 0] == ii[1, 1] and ii[1, 1] == ii[2, 2])
            if planar or isotropic or not free[b]:
                _turn(quat[b], omega[b], h)
            else:
                rigid.orientation_rk4(quat[b], angmom[b], zero, h, inv_inertia[b], free[b],
                                      omega[b], quat[b], scratch)
                rigid._omega_from_angmom(quat[b], inv_inertia[b], angmom[b], omega[b], R)
        for d in range(3):
            vel_p[b, d] = vel[b, d]
            omega_p[b, d] = omega[b, d]
        if free[b]:
            for d in range(3):
                vel_p[b, d] += half * (held_force[b, d] + cforce[b, d]) / mass[b] * mask3[d]
                L[d] = angmom[b, d] + half * (held_torque[b, d] + ctorque[b, d])
            rigid._omega_from_angmom(quat[b], inv_inertia[b], L, omega_p[b], R)
        r2 = 0.0
        for d in range(3):
            dd = _min_image(centre[b, d] - ref[g, d], d, periodic, lo, hi)
            r2 += dd * dd
        worst = max(worst, r2)
    return worst


@njit(cache=True)
def _turn(q, omega, h):
    """q <- exp(h omega / 2) q: the exact rotation at a constant angular velocity."""
    w = math.sqrt(omega[0] ** 2 + omega[1] ** 2 + omega[2] ** 2)
    if w == 0.0:
        return
    half = 0.5 * w * h
    c, sn = math.cos(half), math.sin(half) / w
    a0, a1, a2, a3 = c, sn * omega[0], sn * omega[1], sn * omega[2]
    w0, x0, y0, z0 = q[0], q[1], q[2], q[3]
    q[0] = a0 * w0 - a1 * x0 - a2 * y0 - a3 * z0
    q[1] = a0 * x0 + a1 * w0 + a2 * z0 - a3 * y0
    q[2] = a0 * y0 - a1 * z0 + a2 * w0 + a3 * x0
    q[3] = a0 * z0 + a1 * y0 - a2 * x0 + a3 * w0
    norm = math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
    for d in range(4):
        q[d] /= norm


@njit(cache=True)
def min_gap(first_row, centre, radius, start, partner, wall_kind, wall_par, wall_shift,
            periodic, plo, phi, mask3, geo, reach):
    """Smallest gap between the bounding spheres (`radius`) of candidate pairs, and
    between them and walls (negative where they overlap)."""
    gap = BIG
    p = np.empty(3)
    grad = np.empty(3)
    for g in range(radius.size):
        if radius[g] <= 0.0:
            continue
        b = first_row + g
        for w in range(wall_kind.size):
            for d in range(3):
                p[d] = (centre[b, d] - wall_shift[w, d]) * mask3[d]
            # a mesh is searched within reach of the bounding sphere (farther: BIG)
            dist = wall_distance(wall_kind[w], wall_par[w], p, radius[g] + reach, grad, geo)
            gap = min(gap, dist - radius[g])
        for k in range(start[g], start[g + 1]):
            bj = first_row + partner[k]
            r2 = 0.0
            for d in range(3):
                dd = _min_image(centre[bj, d] - centre[b, d], d, periodic, plo, phi) * mask3[d]
                r2 += dd * dd
            gap = min(gap, math.sqrt(r2) - radius[g] - radius[partner[k]])
    return gap


@njit(cache=True)
def subcycle(nsub, h, first, free, moving, centre, quat, vel, angmom, omega, inv_inertia,
             mass, held_force, held_torque, cforce, ctorque, count, normal_force, vel_p,
             omega_p, wall_shift, wall_motion, wall_vel, radius, bound, inv_mass,
             inv_inertia_s, mat, wall_kind, wall_par, wall_mat, wall_xi, wall_on, table, nmat,
             law3d, rolling, start, partner, xi, on, pair_force, pair_ti, pair_tj, pair_fn,
             ref, half_skin2, periodic, lo, hi, mask3, geo, has_levelset, lub, pair_lub,
             lub_force, nthreads):
    """Up to nsub velocity-Verlet sub-steps of h with the contacts recomputed in each
    (module docstring); stops early, returning the sub-steps done, when a grain has moved
    half the skin since the candidate list was built (the caller rebuilds it)."""
    ng = radius.size
    kick(first, ng, free, 0.5 * h, vel, angmom, omega, quat, inv_inertia, mass, held_force,
         held_torque, cforce, ctorque, mask3)
    for k in range(nsub):
        moved2 = drift_predict(first, ng, moving, free, h, centre, quat, vel, angmom, omega,
                               inv_inertia, periodic, lo, hi, mask3, mass, held_force,
                               held_torque, cforce, ctorque, vel_p, omega_p, ref)
        for w in range(wall_motion.shape[0]):
            for d in range(3):
                wall_shift[w, d] += h * wall_motion[w, d]
        if has_levelset:
            rigid.rotations(quat, geo[9])
        wall_contacts(first, centre, vel_p, omega_p, vel, omega, radius, bound, inv_mass,
                      inv_inertia_s, mat, wall_kind, wall_par, wall_mat, wall_shift, wall_vel,
                      wall_xi, wall_on, table, nmat, law3d, rolling, h, mask3, geo, lub,
                      cforce, ctorque, count, normal_force, lub_force, nthreads)
        if partner.size:
            pair_contacts(first, start, partner, xi, on, centre, vel_p, omega_p, vel, omega,
                          radius, inv_mass, inv_inertia_s, mat, table, nmat, law3d, rolling,
                          h, periodic, lo, hi, mask3, geo, lub, pair_force, pair_ti, pair_tj,
                          pair_fn, pair_lub, nthreads)
            add_pairs(first, start, partner, on, pair_force, pair_ti, pair_tj, pair_fn,
                      pair_lub, cforce, ctorque, count, normal_force, lub_force)
        # the closing half kick of this sub-step and the opening one of the next, fused
        last = k == nsub - 1 or moved2 > half_skin2
        kick(first, ng, free, 0.5 * h if last else h, vel, angmom, omega, quat, inv_inertia,
             mass, held_force, held_torque, cforce, ctorque, mask3)
        if last:
            return k + 1
    return nsub


class Contacts:
    """The contact work space of a scene with grains (see the module docstring). Its
    persistent state lives in `state.bodies` under the keys CONTACT_STATE, so it is
    checkpointed with the body table and a restart continues bit for bit."""

    def __init__(self, setup, state, grid_lo3, grid_hi3, periodic3, dim):
        self.s = setup
        self.state = state
        self.dim = dim
        self.law3d = dim == 3
        self.mask3 = np.array([1.0, 0.0, 1.0]) if dim == 2 else np.ones(3)
        self.periodic3 = periodic3
        self.lo3, self.hi3 = grid_lo3.copy(), grid_hi3.copy()
        if dim == 2:
            self.lo3[1], self.hi3[1] = -1.0, 1.0
        s = setup
        self.first, self.ng = s["first_row"], s["radius"].size
        self.radius = s["radius"]          # Hertz radius (level sets: volume-equivalent)
        self.bound = s["bound"]            # bounding sphere, for the broad phase
        self.has_levelset = bool((s["kind"] == LEVELSET_GRAIN).any())
        nb = state.bodies["centre"].shape[0]
        self.geo = (s["kind"], s["node_start"], s["nodes"], s["grid_of"], s["grid_phi"],
                    s["grid_offset"], s["grid_shape"], s["grid_origin"], s["grid_spacing"],
                    np.zeros((nb, 3, 3)), s["fit_reach"]) + tuple(s["mesh_walls"])
        self.inv_mass = s["inv_mass"]
        self.inv_inertia_s = s["inv_inertia_scalar"]
        self.mat = s["material_index"]
        self.table, self.nmat = s["pair_table"], s["n_materials"]
        self.rolling = ROLLING.index(s["rolling"])
        self.wall_kind, self.wall_par = s["wall_kind"], s["wall_par"]
        self.wall_mat, self.wall_body = s["wall_material"], s["wall_body"]
        self.skin = 0.2 * s["bound_min"]
        # (mu, pair cutoff, wall cutoff, min_gap / a*, dt_contact) of the squeeze
        # correction; mu = 0: none
        self.lub = s.get("lubrication", np.zeros(5))
        self.lub_reach = float(self.lub[1]) if self.lub[0] > 0 else 0.0
        # the farther of the two cutoffs: no film acts beyond it, from a grain or a wall
        self.film_reach = float(max(self.lub[1], self.lub[2])) if self.lub[0] > 0 else 0.0
        # pairs within the cutoff of each other stay listed until one moved skin / 2
        self.list_reach = self.skin + self.lub_reach
        diameter = 2.0 * float(self.bound[s["kind"] >= 0].max()) + self.list_reach
        extent = self.hi3 - self.lo3
        self.ncell = np.maximum(np.floor(extent / diameter), 1).astype(np.int64)
        if dim == 2:
            self.ncell[1] = 1
        self.cell = extent / self.ncell
        self.cell_of = np.zeros(self.ng, np.int64)
        self.order = np.zeros(self.ng, np.int64)
        self.cell_start = np.zeros(int(np.prod(self.ncell)) + 1, np.int64)
        self.counts = np.zeros(self.ng, np.int64)
        self.dt_contact = s["dt_contact"]
        self.n_builds = 0
        self.substeps = 0
        b = state.bodies
        if "pair_start" not in b:
            self.reset_state()
        if "lubrication_force" not in b:     # a checkpoint from before the model
            b["lubrication_force"] = np.zeros((nb, 3))

    # -- persistent state ---------------------------------------------------------
    def reset_state(self):
        b, ng, nw = self.state.bodies, self.ng, self.wall_kind.size
        nb = b["centre"].shape[0]
        b["contact_force"] = np.zeros((nb, 3))
        b["contact_torque"] = np.zeros((nb, 3))
        b["contact_count"] = np.zeros(nb, np.int64)
        b["contact_normal_force"] = np.zeros(nb)
        b["pair_start"] = np.zeros(ng + 1, np.int64)
        b["pair_partner"] = np.zeros(0, np.int64)
        b["pair_xi"] = np.zeros((0, HISTORY))
        b["pair_on"] = np.zeros(0, np.uint8)
        b["pair_ref"] = np.full((ng, 3), np.inf)
        b["wall_xi"] = np.zeros((ng, max(nw, 1), HISTORY))
        b["wall_on"] = np.zeros((ng, max(nw, 1)), np.uint8)
        b["wall_shift"] = np.zeros((max(nw, 1), 3))
        b["lubrication_force"] = np.zeros((nb, 3))
        self._pair_work(0)

    def _pair_work(self, n):
        self.pair_force = np.zeros((n, 3))
        self.pair_ti = np.zeros((n, 3))
        self.pair_tj = np.zeros((n, 3))
        self.pair_fn = np.zeros(n)
        self.pair_lub = np.zeros((n, 3))

    def _rebuild_if_needed(self):
        b = self.state.bodies
        moved2 = max_displacement2(b["centre"], self.first, b["pair_ref"], self.periodic3,
                                   self.lo3, self.hi3)
        if moved2 <= (0.5 * self.skin) ** 2:
            if self.pair_force.shape[0] != b["pair_partner"].size:
                self._pair_work(b["pair_partner"].size)
            return
        bin_grains(b["centre"], self.first, self.lo3, self.cell, self.ncell, self.cell_of,
                   self.order, self.cell_start)
        start = np.zeros(self.ng + 1, np.int64)
        args = (b["centre"], self.first, self.bound, self.list_reach, self.lo3, self.cell,
                self.ncell, self.periodic3, self.lo3, self.hi3, self.cell_of, self.order,
                self.cell_start, self.counts, start)
        candidate_pairs(*args, np.zeros(0, np.int64), False)
        np.cumsum(self.counts, out=start[1:])
        partner = np.zeros(int(start[-1]), np.int64)
        candidate_pairs(*args, partner, True)
        xi = np.zeros((partner.size, HISTORY))
        on = np.zeros(partner.size, np.uint8)
        carry_history(b["pair_start"], b["pair_partner"], b["pair_xi"], b["pair_on"], start,
                      partner, xi, on)
        b["pair_start"], b["pair_partner"], b["pair_xi"], b["pair_on"] = start, partner, xi, on
        b["pair_ref"] = b["centre"][self.first:self.first + self.ng].copy()
        self._pair_work(partner.size)
        self.n_builds += 1

    def evaluate(self, h, wall_vel, vel=None, omega=None):
        """Contact force and torque on every grain at the table's state, the histories
        advanced by the relative motion over h (0 at the first evaluation) at the table's
        velocities; damping and friction at `vel`, `omega` (default: the table's)."""
        b = self.state.bodies
        self._rebuild_if_needed()
        vel = b["vel"] if vel is None else vel
        omega = b["omega"] if omega is None else omega
        if self.has_levelset:
            rigid.rotations(b["quat"], self.geo[9])
        wall_contacts(self.first, b["centre"], vel, omega, b["vel"], b["omega"], self.radius,
                      self.bound, self.inv_mass, self.inv_inertia_s, self.mat, self.wall_kind,
                      self.wall_par, self.wall_mat, b["wall_shift"], wall_vel, b["wall_xi"],
                      b["wall_on"], self.table, self.nmat, self.law3d, self.rolling, h,
                      self.mask3, self.geo, self.lub, b["contact_force"], b["contact_torque"],
                      b["contact_count"], b["contact_normal_force"], b["lubrication_force"],
                      numba.get_num_threads())
        if b["pair_partner"].size:
            pair_contacts(self.first, b["pair_start"], b["pair_partner"], b["pair_xi"],
                          b["pair_on"], b["centre"], vel, omega, b["vel"], b["omega"],
                          self.radius,
                          self.inv_mass, self.inv_inertia_s, self.mat, self.table, self.nmat,
                          self.law3d, self.rolling, h, self.periodic3, self.lo3, self.hi3,
                          self.mask3, self.geo, self.lub, self.pair_force, self.pair_ti,
                          self.pair_tj, self.pair_fn, self.pair_lub, numba.get_num_threads())
            add_pairs(self.first, b["pair_start"], b["pair_partner"], b["pair_on"],
                      self.pair_force, self.pair_ti, self.pair_tj, self.pair_fn, self.pair_lub,
                      b["contact_force"], b["contact_torque"], b["contact_count"],
                      b["contact_normal_force"], b["lubrication_force"])

    def advance(self, nsub, h, free, moving, inv_inertia, mass, held_force, held_torque,
                wall_motion, wall_vel):
        """nsub sub-steps of h from the table's state (`subcycle`), the candidate list
        rebuilt whenever a grain has moved half the skin."""
        b = self.state.bodies
        vel_p, omega_p = b["vel"].copy(), b["omega"].copy()
        done = 0
        while done < nsub:
            self._rebuild_if_needed()
            done += subcycle(
                nsub - done, h, self.first, free, moving, b["centre"], b["quat"], b["vel"],
                b["angmom"], b["omega"], inv_inertia, mass, held_force, held_torque,
                b["contact_force"], b["contact_torque"], b["contact_count"],
                b["contact_normal_force"], vel_p, omega_p, b["wall_shift"], wall_motion,
                wall_vel, self.radius, self.bound, self.inv_mass, self.inv_inertia_s, self.mat,
                self.wall_kind, self.wall_par, self.wall_mat, b["wall_xi"], b["wall_on"],
                self.table, self.nmat, self.law3d, self.rolling, b["pair_start"],
                b["pair_partner"], b["pair_xi"], b["pair_on"], self.pair_force, self.pair_ti,
                self.pair_tj, self.pair_fn, b["pair_ref"], (0.5 * self.skin) ** 2,
                self.periodic3, self.lo3, self.hi3, self.mask3, self.geo, self.has_levelset,
                self.lub, self.pair_lub, b["lubrication_force"], numba.get_num_threads())
        self.substeps += nsub

    def gap(self, reach=0.0):
        """Smallest gap between grains, and between grains and walls; a mesh wall farther
        than `reach` from a grain's bounding sphere counts as out of reach (BIG)."""
        b = self.state.bodies
        self._rebuild_if_needed()
        return min_gap(self.first, b["centre"], self.bound, b["pair_start"],
                       b["pair_partner"], self.wall_kind, self.wall_par, b["wall_shift"],
                       self.periodic3, self.lo3, self.hi3, self.mask3, self.geo, reach)

    def time_step(self, grain_speed=0.0):
        """The contact time step; a Hertz contact shortens as v^(-1/5), so grains faster
        than the impact speed it was set for (two of them head on) shorten it."""
        v = 2.0 * grain_speed
        v0 = self.s["impact_speed"]
        dt = self.dt_contact
        if self.law3d and v > v0:
            dt = self.dt_contact * (v0 / v) ** 0.2
        return dt

    def n_substeps(self, dt, grain_speed=0.0):
        return max(1, int(math.ceil(dt / self.time_step(grain_speed) * (1.0 - 1e-12))))


def _levelset_arrays(grains):
    """Contact geometry per grain (kind, bounding radius) and the level sets' nodes and
    grids, one per distinct shape, flattened for the kernels."""
    kind = np.array([{"sphere": SPHERE_GRAIN, "levelset": LEVELSET_GRAIN}.get(
        g.get("kind", "sphere"), NO_CONTACT) for g in grains], np.int64)
    bound = np.array([g.get("bound", g["radius"]) for g in grains], float)
    sets, grid_of = [], np.full(len(grains), -1, np.int64)
    for k, g in enumerate(grains):
        ls = g.get("levelset")
        if ls is None:
            continue
        for q, other in enumerate(sets):
            if other is ls:
                grid_of[k] = q
                break
        else:
            sets.append(ls)
            grid_of[k] = len(sets) - 1
    node_start = np.zeros(len(sets) + 1, np.int64)
    node_start[1:] = np.cumsum([ls.nodes.shape[0] for ls in sets])
    grid_offset = np.zeros(len(sets) + 1, np.int64)
    grid_offset[1:] = np.cumsum([ls.phi.size for ls in sets])
    cat = (lambda arrays, shape: np.ascontiguousarray(np.concatenate(arrays))
           if arrays else np.zeros(shape))
    return {"kind": kind, "bound": bound, "grid_of": grid_of, "node_start": node_start,
            "nodes": cat([ls.nodes for ls in sets], (0, 3)),
            "grid_phi": cat([ls.phi.ravel() for ls in sets], (0,)),
            "grid_offset": grid_offset,
            "grid_shape": np.array([ls.shape for ls in sets], np.int64).reshape(-1, 3),
            "grid_origin": np.array([ls.origin for ls in sets], float).reshape(-1, 3),
            "grid_spacing": np.array([ls.spacing for ls in sets], float),
            # the depth fit (_peak_depth) uses the nodes within 2.5 node spacings
            "fit_reach": np.array([2.5 * (ls.node_weights.mean() if ls.dim == 2 else
                                          math.sqrt(ls.node_weights.mean())) for ls in sets],
                                  float)}


def _peak_overlap(pair, mstar, rstar, speed, dim):
    """Largest overlap of an elastic collision at `speed` (Hertz 1882; linear: v/omega)."""
    if dim == 3:
        return (15.0 * mstar * speed ** 2 / (16.0 * pair["estar"] * math.sqrt(rstar))) ** 0.4
    return speed * math.sqrt(mstar / (0.25 * math.pi * pair["estar"]))


def contact_setup(grains, walls, dim, first_row, rolling, steps_per_contact, impact_speed,
                  stiffness_scale=1.0, bound_min=None, meshes=(), lubrication=None):
    """The constant part of a scene's contacts. `grains`: dicts with radius, mass,
    inertia_scalar, material (Material); `walls`: dicts with kind, par (12), material,
    body (row); a 'mesh' wall's par[0] indexes `meshes` (closed trimesh meshes);
    `lubrication`: None or (mu, pair cutoff, wall cutoff, min_gap as a fraction of a*) of
    the squeeze correction. Returns the arrays `Contacts` uses, the contact time step and
    what it is limited by (and, under "lubrication", (mu, pair cutoff, wall cutoff,
    min_gap, dt_contact))."""
    lub = np.zeros(5)
    if lubrication is not None:
        lub[:4] = lubrication
    mats = []
    for item in list(grains) + list(walls):
        if item["material"] not in mats:
            mats.append(item["material"])
    nm = len(mats)
    table = np.zeros((nm * nm, 6))
    props = {}
    for a in range(nm):
        for c in range(nm):
            pp = pair_properties(mats[a], mats[c], dim)
            pp["estar"] *= stiffness_scale
            pp["gstar"] *= stiffness_scale
            props[(a, c)] = pp
            table[a * nm + c] = (pp["estar"], pp["gstar"], pp["alpha"],
                                 pp["tangential_damping"], pp["friction"],
                                 pp["rolling_friction"])
    gm = np.array([mats.index(g["material"]) for g in grains], np.int64)
    radius = np.array([g["radius"] for g in grains], float)
    # fixed and prescribed grains take any blow: an infinite mass
    free = np.array([g["free"] for g in grains], bool)
    inv_mass = np.where(free, 1.0 / np.array([g["mass"] for g in grains], float), 0.0)
    inv_inertia = np.where(free, 1.0 / np.array([g["inertia_scalar"] for g in grains], float),
                           0.0)
    mass = np.where(free, 1.0 / np.maximum(inv_mass, 1e-300), np.inf)
    # the stiffest (shortest) collision: each grain against its own kind and every wall
    worst, why, peak = math.inf, "", (0.0, 1.0)
    touching = np.flatnonzero(radius > 0)
    # per material, the free grain of smallest m^2 / R (3D Hertz: t_c ~ (m^2/R)^(1/5)) or
    # mass (2D: t_c ~ sqrt(m)) has the shortest contacts
    kinds = sorted(set(int(x) for x in gm[touching]))
    candidates = []
    for mat_index in kinds:
        rows = touching[(gm[touching] == mat_index) & np.isfinite(mass[touching])]
        if rows.size:
            key = mass[rows] ** 2 / radius[rows] if dim == 3 else mass[rows]
            candidates.append(int(rows[np.argmin(key)]))
    for g in candidates:
        mg = mass[g]
        cases = [(props[(gm[g], c)], 0.5 * mg, 0.5 * radius[g], "its like") for c in kinds]
        cases += [(props[(gm[g], mats.index(w["material"]))], mg, radius[g],
                   f"wall '{w['name']}'") for w in walls]
        for pair, mstar, rstar, other in cases:
            if not np.isfinite(mass[g]):
                continue        # a fixed grain does not move: its partner's case counts
            t = contact_time(pair, mstar, rstar, impact_speed, dim)
            if t < worst:
                worst, why = t, f"grain '{grains[g]['name']}' against {other}"
                peak = (_peak_overlap(pair, mstar, rstar, impact_speed, dim), radius[g])
    if not math.isfinite(worst):
        raise ValueError("contacts need at least one free disk or sphere")
    warning = (f"contact stiffness scaled by {stiffness_scale:g} (scene.soften_contacts): "
               f"a collision at {impact_speed:.3g} m/s now overlaps up to {peak[0]:.3g} m, "
               f"{peak[0] / peak[1]:.2%} of the radius of {why.split(' against')[0]}, "
               f"{stiffness_scale ** (-0.4 if dim == 3 else -0.5):.3g} x the true overlap")
    dt_contact = worst / steps_per_contact
    lub[4] = dt_contact
    geometry = _levelset_arrays(grains)
    kinds = np.array([WALL_KINDS[w["kind"]] for w in walls], np.int64)
    par = np.array([w["par"] for w in walls], float).reshape(len(walls), 12)
    return geometry | {"first_row": first_row, "radius": radius, "inv_mass": inv_mass,
            "inv_inertia_scalar": inv_inertia,
            "material_index": gm, "pair_table": table, "n_materials": nm,
            "rolling": rolling, "wall_kind": kinds, "wall_par": par,
            "wall_material": np.array([mats.index(w["material"]) for w in walls], np.int64),
            "wall_body": np.array([w["body"] for w in walls], np.int64),
            "mesh_walls": mesh_wall_arrays(list(meshes), 2.0 * float(geometry["bound"].max())),
            "dt_contact": dt_contact, "contact_time": worst,
            "contact_time_pair": why, "impact_speed": impact_speed,
            "materials": [m.name for m in mats], "softening_warning": warning,
            "lubrication": lub,
            "bound_min": (float(geometry["bound"][touching].min()) if bound_min is None
                          else bound_min)}
