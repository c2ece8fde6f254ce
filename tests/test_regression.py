"""The optimised passes (fluid/solid cell tables, active solids, weighted chunks, compiled
variants) reproduce the state computed by the code before them (tests/data, commit
9a0001b) to round-off: the same physics, summed in another order. Measured differences
after 30-60 steps: <= 6e-14 of the largest value (velocities of the dam break)."""
import os
import sys

import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "data"))

import make_regression  # noqa: E402

REFERENCE = np.load(os.path.join(HERE, "data", "regression.npz"))


@pytest.mark.parametrize("name", list(make_regression.SCENES))
def test_matches_stored_state(name):
    case, sets, steps = make_regression.SCENES[name]
    got = make_regression.run_scene(case, sets, steps)
    assert got["time"] == pytest.approx(float(REFERENCE[f"{name}/time"]), rel=1e-12)
    for field in ("pos", "vel", "rho"):
        ref = REFERENCE[f"{name}/{field}"]
        scale = np.abs(ref).max()
        # 1e-11 relative to the field's scale: 100x the measured round-off drift
        np.testing.assert_allclose(got[field], ref, rtol=0, atol=1e-11 * scale, err_msg=field)
