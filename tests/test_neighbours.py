"""Cell-list neighbour search against brute force (scipy cKDTree), periodic images included."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphdem.neighbours import bin_particles, counting_sort, make_grid, pairs_within


def _search(pos, lo, hi, cutoff, periodic):
    grid = make_grid(lo, hi, cutoff * 1.05, periodic)
    cell_of = np.zeros(len(pos), np.int64)
    order = np.zeros(len(pos), np.int64)
    start = np.zeros(grid.ncells + 1, np.int64)
    bin_particles(pos, 0, len(pos), grid.lo, grid.cell_size, grid.ncell, cell_of)
    counting_sort(cell_of, 0, len(pos), order, start, np.zeros(grid.ncells, np.int64))
    spos = np.ascontiguousarray(pos[order])
    pairs, disp = pairs_within(spos, spos, cutoff, grid.stencil, start)
    keep = pairs[:, 0] != pairs[:, 1]
    found = {(int(order[i]), int(order[j])) for i, j in pairs[keep]}
    return found, spos, pairs[keep], disp[keep]


@pytest.mark.parametrize("dim,periodic", [(2, (False, False)), (2, (True, False)),
                                          (2, (True, True)), (3, (False, True, False)),
                                          (3, (True, True, True))])
def test_against_kdtree(dim, periodic):
    rng = np.random.default_rng(3)
    lo = np.zeros(dim)
    hi = np.array([1.0, 0.8, 0.6][:dim])
    pos = rng.uniform(lo, hi, size=(1500 if dim == 2 else 3000, dim))
    cutoff = 0.09
    found, spos, pairs, disp = _search(pos, lo, hi, cutoff, periodic)
    if any(periodic):
        # cKDTree periodic box: non-periodic axes get a box far larger than the domain
        box = np.where(periodic, hi - lo, 1e6)
        tree = cKDTree(pos, boxsize=box)
    else:
        tree = cKDTree(pos)
    ref = {(i, j) for i, j in tree.query_pairs(cutoff)}
    ref |= {(j, i) for i, j in ref}
    assert found == ref
    # the displacement is the minimum image: |disp| < cutoff and consistent with positions
    assert np.all(np.linalg.norm(disp, axis=1) < cutoff)
    period = hi - lo
    raw = spos[pairs[:, 0]] - spos[pairs[:, 1]]
    wrapped = raw - np.round(raw / period) * period * np.array(periodic)
    np.testing.assert_allclose(disp, wrapped, atol=1e-12)


def test_short_periodic_axis_refused():
    with pytest.raises(ValueError, match="periodic length"):
        make_grid([0, 0], [0.1, 1.0], 0.05, [True, False])
