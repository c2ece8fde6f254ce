"""The body table and rigid-body motion: every solid (wall, moving wall, grain) is a row;
grains move by Newton-Euler with orientation quaternions (METHOD.md section 8).

The table (`State.bodies`, a dict of arrays, one row per body, lab-frame 3-vectors also
in 2D, where y is the rotation axis):
  centre (nb, 3)   centre of mass X (walls: their displacement from the start)
  quat (nb, 4)     orientation q = (w, x, y, z), body -> lab
  vel (nb, 3)      linear velocity V
  omega (nb, 3)    angular velocity
  angmom (nb, 3)   angular momentum about X, lab frame, L = R I R^T omega
  mass (nb), volume (nb), inertia (nb, 3, 3) in the body frame, about X
  force, torque (nb, 3): the fluid's force and torque about X at the last stage
  free (nb, uint8): moved by forces; rigid (nb, uint8): particles placed from (X, q)
Walls keep their own (translation-only) update of integrate.py; their rows carry the
force the fluid exerts on them.

Newton-Euler: dV/dt = F/M, dL/dt = T, dq/dt = 1/2 (0, omega) q, omega = R I^-1 R^T L.
Integrating the lab angular momentum L rather than omega makes the gyroscopic term
omega x I omega of Euler's body-frame equations implicit and exact: a torque-free body
keeps L to round-off (the moment form of e.g. Omelyan 1998's rotational leapfrog).
Both stages of the symplectic scheme (Leimkuhler et al. 1996) advance the bodies with
that stage's force and torque, like the fluid:
  predictor: X += dt/2 V, V += dt/2 A^n, L += dt/2 T^n
  corrector: V = V^n + dt A^{n+1/2}, X = X^n + dt (V^n + V)/2, L = L^n + dt T^{n+1/2}
and the orientation follows dq/dt = 1/2 (0, omega(q, L(t))) q over the stage with L(t)
linear between its ends (constant torque), by one classical Runge-Kutta step: the
rotation is then 4th-order accurate, so a tumbling body's energy error stays far below
the fluid's (2e-11 relative over 1000 steps at omega dt = 0.016, tests/test_grains.py).
Prescribed bodies take the same update with L replaced by their set omega.
"""
import math

import numpy as np
from numba import njit, prange

from ..neighbours import wrap_coordinate

BODY_ARRAYS = ("centre", "quat", "vel", "omega", "angmom", "mass", "volume", "inertia",
               "force", "torque", "free", "rigid")


def lab_columns(dim):
    """Which lab axes (x, y, z) the columns of (N, dim) arrays are: x-z in 2D."""
    return np.array([0, 2] if dim == 2 else [0, 1, 2], dtype=np.int64)


def new_body_table(n_bodies):
    nb = n_bodies
    quat = np.zeros((nb, 4))
    quat[:, 0] = 1.0
    inertia = np.zeros((nb, 3, 3))
    inertia[:] = np.eye(3)
    return {"centre": np.zeros((nb, 3)), "quat": quat, "vel": np.zeros((nb, 3)),
            "omega": np.zeros((nb, 3)), "angmom": np.zeros((nb, 3)), "mass": np.ones(nb),
            "volume": np.zeros(nb), "inertia": inertia, "force": np.zeros((nb, 3)),
            "torque": np.zeros((nb, 3)), "free": np.zeros(nb, np.uint8),
            "rigid": np.zeros(nb, np.uint8)}


def quaternion(orientation, dim):
    """(w, x, y, z) from None (no rotation), a 2D angle (radians, right-handed about +y:
    x turns towards -z) or a quaternion (any norm)."""
    if orientation is None:
        return np.array([1.0, 0.0, 0.0, 0.0])
    o = np.asarray(orientation, float).reshape(-1)
    if o.size == 1:
        if dim != 2:
            raise ValueError("a single angle is a 2D orientation; in 3D give a quaternion "
                             "(w, x, y, z)")
        half = 0.5 * float(o[0])
        return np.array([math.cos(half), 0.0, math.sin(half), 0.0])
    if o.size != 4 or not np.all(np.isfinite(o)) or np.linalg.norm(o) == 0:
        raise ValueError(f"orientation {o.tolist()}: a quaternion (w, x, y, z), non-zero")
    q = o / np.linalg.norm(o)
    if dim == 2 and (abs(q[1]) > 1e-12 or abs(q[3]) > 1e-12):
        raise ValueError(f"orientation {o.tolist()}: a 2D grain rotates about y only; give "
                         f"an angle or a quaternion (cos a/2, 0, sin a/2, 0)")
    return q


@njit(cache=True, inline="always")
def _rotation(q, R):
    """R = the rotation matrix of the unit quaternion q = (w, x, y, z)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - w * z)
    R[0, 2] = 2.0 * (x * z + w * y)
    R[1, 0] = 2.0 * (x * y + w * z)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - w * x)
    R[2, 0] = 2.0 * (x * z - w * y)
    R[2, 1] = 2.0 * (y * z + w * x)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@njit(cache=True)
def rotations(quat, rot):
    """rot[b] = R(quat[b]) for every body."""
    for b in range(quat.shape[0]):
        _rotation(quat[b], rot[b])


@njit(cache=True, inline="always")
def _omega_from_angmom(q, inv_inertia, L, omega, R):
    """omega = R I^-1 R^T L."""
    _rotation(q, R)
    a0 = R[0, 0] * L[0] + R[1, 0] * L[1] + R[2, 0] * L[2]
    a1 = R[0, 1] * L[0] + R[1, 1] * L[1] + R[2, 1] * L[2]
    a2 = R[0, 2] * L[0] + R[1, 2] * L[1] + R[2, 2] * L[2]
    b0 = inv_inertia[0, 0] * a0 + inv_inertia[0, 1] * a1 + inv_inertia[0, 2] * a2
    b1 = inv_inertia[1, 0] * a0 + inv_inertia[1, 1] * a1 + inv_inertia[1, 2] * a2
    b2 = inv_inertia[2, 0] * a0 + inv_inertia[2, 1] * a1 + inv_inertia[2, 2] * a2
    for k in range(3):
        omega[k] = R[k, 0] * b0 + R[k, 1] * b1 + R[k, 2] * b2


@njit(cache=True)
def omegas_from_angmom(rows, quat, inv_inertia, angmom, omega):
    """omega[b] = R I^-1 R^T L[b] for the bodies `rows`."""
    R = np.zeros((3, 3))
    for b in rows:
        _omega_from_angmom(quat[b], inv_inertia[b], angmom[b], omega[b], R)


def angular_momentum(quat, inertia, omega):
    """L = R I R^T omega for every body (numpy; at build and for diagnostics)."""
    rot = np.zeros((quat.shape[0], 3, 3))
    rotations(quat, rot)
    lab_inertia = rot @ inertia @ np.transpose(rot, (0, 2, 1))
    return np.einsum("bij,bj->bi", lab_inertia, omega)


@njit(cache=True, inline="always")
def _quat_rate(q, omega, out):
    """out = dq/dt = 1/2 (0, omega) q for a lab-frame angular velocity."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    out[0] = 0.5 * (-omega[0] * x - omega[1] * y - omega[2] * z)
    out[1] = 0.5 * (omega[0] * w + omega[1] * z - omega[2] * y)
    out[2] = 0.5 * (-omega[0] * z + omega[1] * w + omega[2] * x)
    out[3] = 0.5 * (omega[0] * y - omega[1] * x + omega[2] * w)


@njit(cache=True, inline="always")
def _stage_omega(q, L0, torque, s, inv_inertia, free, omega_set, omega, R, L):
    """omega at time s into the stage: from L0 + s T for a free body, else omega_set."""
    if free:
        for d in range(3):
            L[d] = L0[d] + s * torque[d]
        _omega_from_angmom(q, inv_inertia, L, omega, R)
    else:
        for d in range(3):
            omega[d] = omega_set[d]


@njit(cache=True)
def _orientation_rk4(q0, L0, torque, h, inv_inertia, free, omega_set, q_out):
    """q_out = q0 advanced over a time h by dq/dt = 1/2 (0, omega) q (one RK4 step),
    normalised."""
    orientation_rk4(q0, L0, torque, h, inv_inertia, free, omega_set, q_out,
                    np.empty((10, 4)))


@njit(cache=True)
def orientation_rk4(q0, L0, torque, h, inv_inertia, free, omega_set, q_out, scratch):
    """_orientation_rk4 with caller-owned work space (10, 4): no allocation."""
    R = scratch[0:3, 0:3]
    L = scratch[3, :3]
    w = scratch[4, :3]
    qt = scratch[5]
    k = scratch[6:10]
    for stage in range(4):
        frac = (0.0, 0.5, 0.5, 1.0)[stage]
        for d in range(4):
            qt[d] = q0[d] + (frac * h * k[stage - 1, d] if stage > 0 else 0.0)
        norm = math.sqrt(qt[0] ** 2 + qt[1] ** 2 + qt[2] ** 2 + qt[3] ** 2)
        for d in range(4):
            qt[d] /= norm
        _stage_omega(qt, L0, torque, frac * h, inv_inertia, free, omega_set, w, R, L)
        _quat_rate(qt, w, k[stage])
    for d in range(4):
        q_out[d] = q0[d] + h / 6.0 * (k[0, d] + 2.0 * k[1, d] + 2.0 * k[2, d] + k[3, d])
    norm = math.sqrt(q_out[0] ** 2 + q_out[1] ** 2 + q_out[2] ** 2 + q_out[3] ** 2)
    for d in range(4):
        q_out[d] /= norm


@njit(cache=True)
def bodies_predictor(moving, free, dt, centre, quat, vel, omega, angmom, force, torque,
                     external, mass, inv_inertia, centre_n, quat_n, vel_n, angmom_n, omega_n):
    """First stage for the bodies listed in `moving` (free: with the force and torque of
    stage n; prescribed: with their set V, omega), keeping the state at n."""
    R = np.empty((3, 3))
    half = 0.5 * dt
    for k in range(moving.size):
        b = moving[k]
        for d in range(3):
            centre_n[b, d] = centre[b, d]
            vel_n[b, d] = vel[b, d]
            angmom_n[b, d] = angmom[b, d]
            omega_n[b, d] = omega[b, d]
            centre[b, d] += half * vel[b, d]
        for d in range(4):
            quat_n[b, d] = quat[b, d]
        _orientation_rk4(quat_n[b], angmom_n[b], torque[b], half, inv_inertia[b], free[b],
                         omega_n[b], quat[b])
        if free[b]:
            for d in range(3):
                vel[b, d] += half * (force[b, d] + external[b, d]) / mass[b]
                angmom[b, d] += half * torque[b, d]
            _omega_from_angmom(quat[b], inv_inertia[b], angmom[b], omega[b], R)


@njit(cache=True)
def bodies_corrector(moving, free, dt, centre, quat, vel, omega, angmom, force, torque,
                     external, mass, inv_inertia, centre_n, quat_n, vel_n, angmom_n,
                     periodic, lo, hi):
    """Second stage: the half-step force and torque take the bodies from n to n + 1;
    centres wrap into periodic axes (lab axes x, y, z)."""
    R = np.empty((3, 3))
    for k in range(moving.size):
        b = moving[k]
        # prescribed: the half-step angular velocity over the whole step
        _orientation_rk4(quat_n[b], angmom_n[b], torque[b], dt, inv_inertia[b], free[b],
                         omega[b], quat[b])
        if free[b]:
            for d in range(3):
                vel[b, d] = vel_n[b, d] + dt * (force[b, d] + external[b, d]) / mass[b]
                angmom[b, d] = angmom_n[b, d] + dt * torque[b, d]
            _omega_from_angmom(quat[b], inv_inertia[b], angmom[b], omega[b], R)
        for d in range(3):
            x = centre_n[b, d] + 0.5 * dt * (vel_n[b, d] + vel[b, d])
            if periodic[d]:
                length = hi[d] - lo[d]
                if x >= hi[d]:
                    x -= length
                elif x < lo[d]:
                    x += length
            centre[b, d] = x


@njit(cache=True, inline="always")
def _lab(a, i, dim):
    """Row i of an (N, dim) array as a lab 3-vector (x, 0, z) in 2D."""
    if dim == 2:
        return a[i, 0], 0.0, a[i, 1]
    return a[i, 0], a[i, 1], a[i, 2]


@njit(cache=True, parallel=True)
def place_rigid_particles(first, last, body, rigid, centre, rot, vel_b, omega, offset,
                          normal_body, periodic, lo, hi, pos, vel, vel_visc, normal):
    """Solid particles first .. last - 1 of rigid bodies: r = X + R r_body (wrapped into
    periodic axes; lo, hi, periodic per array column), v = V + omega x (R r_body),
    normal = R n_body: the exact rigid transform of their body-frame offset and normal.
    Particles of other bodies are left alone."""
    dim = pos.shape[1]
    for i in prange(first, last):
        b = body[i]
        if not rigid[b]:
            continue
        R = rot[b]
        o0, o1, o2 = _lab(offset, i, dim)
        m0, m1, m2 = _lab(normal_body, i, dim)
        r0 = R[0, 0] * o0 + R[0, 1] * o1 + R[0, 2] * o2
        r1 = R[1, 0] * o0 + R[1, 1] * o1 + R[1, 2] * o2
        r2 = R[2, 0] * o0 + R[2, 1] * o1 + R[2, 2] * o2
        w0, w1, w2 = omega[b, 0], omega[b, 1], omega[b, 2]
        v0 = vel_b[b, 0] + w1 * r2 - w2 * r1
        v1 = vel_b[b, 1] + w2 * r0 - w0 * r2
        v2 = vel_b[b, 2] + w0 * r1 - w1 * r0
        n0 = R[0, 0] * m0 + R[0, 1] * m1 + R[0, 2] * m2
        n1 = R[1, 0] * m0 + R[1, 1] * m1 + R[1, 2] * m2
        n2 = R[2, 0] * m0 + R[2, 1] * m1 + R[2, 2] * m2
        if dim == 2:
            pos[i, 0] = wrap_coordinate(centre[b, 0] + r0, 0, periodic, lo, hi)
            pos[i, 1] = wrap_coordinate(centre[b, 2] + r2, 1, periodic, lo, hi)
            vel[i, 0] = v0
            vel[i, 1] = v2
            normal[i, 0] = n0
            normal[i, 1] = n2
        else:
            pos[i, 0] = wrap_coordinate(centre[b, 0] + r0, 0, periodic, lo, hi)
            pos[i, 1] = wrap_coordinate(centre[b, 1] + r1, 1, periodic, lo, hi)
            pos[i, 2] = wrap_coordinate(centre[b, 2] + r2, 2, periodic, lo, hi)
            vel[i, 1] = v1
            vel[i, 0] = v0
            vel[i, 2] = v2
            normal[i, 0] = n0
            normal[i, 1] = n1
            normal[i, 2] = n2
        for k in range(dim):
            vel_visc[i, k] = vel[i, k]
