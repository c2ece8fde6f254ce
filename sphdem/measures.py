"""Measures of a particle state used by the tests and the validation scripts alike."""
import numpy as np
from scipy.spatial import cKDTree

from .kinds import FLUID


def bulk_spacing(state, h, dp):
    """Nearest-neighbour spacing of the bulk fluid, the half of the fluid particles with
    the most neighbours within 2h (free surface, splashes and jets left out): (median / dp,
    coefficient of variation). A lattice at rho0 gives (1, 0); pairs closing in (the
    tensile instability) lower the median and raise the scatter."""
    a = state.arrays
    pos = a["pos"][a["kind"] == FLUID]
    tree = cKDTree(pos)
    d = tree.query(pos, k=2)[0][:, 1]
    count = tree.query_ball_point(pos, 2.0 * h, return_length=True)
    d = d[count >= np.median(count)]
    return float(np.median(d)) / dp, float(d.std() / d.mean())
