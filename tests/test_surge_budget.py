"""validation/surge.depth_budget: the uniform depth's change of a surge is read off as the
sum of the tip's move, the fluid area's change and the nose's, each over the uniform
zone's length; on a synthetic surge whose area is exactly h_u (x_tip - L) + V_nose the
budget closes to round-off, each term with its sign."""
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "validation"))
import surge  # noqa: E402

H_N, U_B, N_DEPTH = 0.02, 0.1066, 4      # the probe's depth bins: 2 dp = h_N / 2
NOSE_LEN = 15.0                          # h_N: half the block length, 30 bins


def synthetic_run(tmp_path, x_late, area_late, nose_late):
    """A surge whose tip moves from 31 to `x_late` h_N between the windows t U_b / h_N =
    12-18 and 54-60, with the fluid's area 30 -> `area_late` and the nose's 13.8 ->
    `nose_late` h_N^2; the uniform depth is what the area leaves for the uniform zone."""
    probes = tmp_path / "probes"
    probes.mkdir()
    t_adv = np.arange(0.0, 60.0 + 1e-9, 0.5)
    late = t_adv >= 54.0 - 1e-9
    x = np.where(late, x_late, 31.0) * H_N
    t = t_adv * H_N / U_B
    np.savetxt(probes / "front.csv", np.column_stack([t, x]), delimiter=",",
               header="t,value", comments="")
    n_cols = int(NOSE_LEN * N_DEPTH / 2)
    depths = np.repeat((np.where(late, nose_late, 13.8) / NOSE_LEN * H_N)[:, None], n_cols,
                       axis=1)
    cols = ",".join(f"depth_{i}" for i in range(n_cols))
    np.savetxt(probes / "behind_tip.csv", np.column_stack([t, x, depths]), delimiter=",",
               header="t,front," + cols, comments="")

    def state(t_):
        return (x_late, area_late, nose_late) if t_ >= 54.0 - 1e-9 else (31.0, 30.0, 13.8)
    depth = lambda t_: (state(t_)[1] - state(t_)[2]) / (state(t_)[0] - NOSE_LEN)
    windows = [{"t_adv": w, "uniform": {"depth": depth(w)}} for w in np.arange(0, 60, 3.0)]
    volume = [{"t_adv": w, "area": state(w)[1]} for w in np.arange(0, 61, 6.0)]
    run = {"h_N": H_N, "U_b": U_B, "dir": str(tmp_path),
           "params": {"length": 2 * NOSE_LEN, "n_depth": N_DEPTH}}
    return run, {"windows": windows, "volume": volume}


@pytest.mark.parametrize("x_late, area_late, nose_late", [
    (30.5, 30.0, 13.8),     # the tip retreats, area and nose hold
    (31.0, 29.5, 13.3),     # the tip stays, the nose gives up area
    (30.5, 29.8, 13.9),     # all three move, area and nose apart
])
def test_the_depth_budget_closes(tmp_path, x_late, area_late, nose_late):
    run, rec = synthetic_run(tmp_path, x_late, area_late, nose_late)
    b = surge.depth_budget(run, rec)
    assert b["nose_len"] == pytest.approx(NOSE_LEN)
    assert b["residual"] == pytest.approx(0.0, abs=1e-9)
    span = x_late - NOSE_LEN
    assert b["from_tip"] == pytest.approx(-b["h_u"][0] * (x_late - 31.0) / span, abs=1e-9)
    assert b["from_area"] == pytest.approx((area_late - 30.0) / span, abs=1e-9)
    assert b["from_nose"] == pytest.approx(-(nose_late - 13.8) / span, abs=1e-9)
    assert b["tip_speed"] == pytest.approx((x_late - 31.0) / (57.0 - 15.0), rel=1e-6)


def test_a_term_not_kept_leaves_the_budget_open(tmp_path):
    run, rec = synthetic_run(tmp_path, 30.5, 29.8, 13.9)
    os.remove(tmp_path / "probes" / "behind_tip.csv")
    rec["volume"] = []
    b = surge.depth_budget(run, rec)
    assert b["from_nose"] is None and b["from_area"] is None and b["residual"] is None
    assert "not kept" in surge.depth_budget_finding({"n_long": run}, {"n_long": rec})
