"""The simulation state: flat structure-of-arrays particle data plus the scalars that
travel with it (time, step count). Owns which arrays persist across steps (and are
therefore reordered by cell and written to checkpoints) and which are per-step work
space.

Persistent per-particle arrays (all reordered together):
  pos (N, dim), vel (N, dim), vel_visc (N, dim), rho (N), mass (N), kind (N, int8),
  pid (N, int64: stable particle id), wall_id (N, int32: -1 for fluid),
  normal (N, dim: vector from a wall particle to its ghost node), noslip (N, uint8);
  with rigid bodies (grains) also offset and normal_body (N, dim: a solid particle's
  position and normal in its body's frame, relative to the centre of mass).
With mDBC walls the state also holds mdbc_fit (N_solid, dim + 2), row b - n_fluid: a
solid particle's last ghost fit rho_b, v_g and its time, -1 before the first
(walls/mdbc.py); the stepper reorders it with the solids.
`wall_id` is the particle's body: a row of the body table `bodies` (bodies/rigid.py),
walls first, then grains. The body table is part of the state (checkpointed).
"""
from dataclasses import dataclass, field

import numpy as np

PERSISTENT = ("pos", "vel", "vel_visc", "rho", "mass", "kind", "pid", "wall_id",
              "normal", "noslip", "offset", "normal_body")


@dataclass
class State:
    arrays: dict
    time: float = 0.0
    step: int = 0
    extra: dict = field(default_factory=dict)
    bodies: dict = field(default_factory=dict)

    def __getattr__(self, name):
        arrays = self.__dict__.get("arrays")
        if arrays is not None and name in arrays:
            return arrays[name]
        raise AttributeError(name)

    @property
    def n(self):
        return self.arrays["pos"].shape[0]

    @property
    def dim(self):
        return self.arrays["pos"].shape[1]

    def copy(self):
        return State({k: v.copy() for k, v in self.arrays.items()}, self.time, self.step,
                     dict(self.extra), {k: v.copy() for k, v in self.bodies.items()})

    def by_pid(self, name):
        """The array `name` in particle-id order (independent of the cell sort)."""
        order = np.argsort(self.arrays["pid"], kind="stable")
        return self.arrays[name][order]


def new_state(pos, vel, rho, mass, kind, wall_id, normal, noslip):
    n, dim = pos.shape
    arrays = {
        "pos": np.ascontiguousarray(pos, dtype=np.float64),
        "vel": np.ascontiguousarray(vel, dtype=np.float64),
        "vel_visc": np.ascontiguousarray(vel, dtype=np.float64).copy(),
        "rho": np.ascontiguousarray(rho, dtype=np.float64),
        "mass": np.ascontiguousarray(mass, dtype=np.float64),
        "kind": np.ascontiguousarray(kind, dtype=np.int8),
        "pid": np.arange(n, dtype=np.int64),
        "wall_id": np.ascontiguousarray(wall_id, dtype=np.int32),
        "normal": np.ascontiguousarray(normal, dtype=np.float64),
        "noslip": np.ascontiguousarray(noslip, dtype=np.uint8),
    }
    return State(arrays)
