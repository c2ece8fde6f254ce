"""validation/surge.depth_budget: the uniform depth's change of a surge is read off as the
sum of the tip's move, the fluid area's change and the nose's, each over the uniform
zone's length; on a synthetic surge with a known volume the budget closes."""
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "validation"))
import surge  # noqa: E402


def synthetic_run(tmp_path, x_late, area_late, nose_late):
    """A surge of h_N = 1, U_b = 1 whose tip moves from 31 to `x_late` between the windows
    t = 12-18 and t >= 51, with the fluid's area 30 -> `area_late` and the nose's area
    (15 h_N behind the tip, 30 depth columns) 13.8 -> `nose_late`."""
    nose_len, probes = 15.0, tmp_path / "probes"
    probes.mkdir()
    t = np.arange(0.0, 60.0, 0.5)
    late = t >= 51.0
    x = np.where(late, x_late, 31.0)
    np.savetxt(probes / "front.csv", np.column_stack([t, x]), delimiter=",",
               header="t,value", comments="")
    nose = np.where(late, nose_late, 13.8)
    depths = np.repeat((nose / nose_len)[:, None], 30, axis=1)
    cols = ",".join(f"depth_{i}" for i in range(30))
    np.savetxt(probes / "behind_tip.csv", np.column_stack([t, x, depths]), delimiter=",",
               header="t,front," + cols, comments="")

    def depth(t_):
        xt, a, v = (x_late, area_late, nose_late) if t_ >= 51.0 else (31.0, 30.0, 13.8)
        return (a - v) / (xt - nose_len)
    windows = [{"t_adv": w, "uniform": {"depth": depth(w)}} for w in np.arange(0, 60, 3.0)]
    volume = [{"t_adv": w, "area": area_late if w >= 51 else 30.0} for w in (12, 18, 54, 60)]
    run = {"h_N": 1.0, "U_b": 1.0, "dir": str(tmp_path), "params": {"length": 2 * nose_len}}
    return run, {"windows": windows, "volume": volume}


@pytest.mark.parametrize("x_late, area_late, nose_late", [
    (30.5, 30.0, 13.8),     # the tip retreats, area and nose hold (the finer runs)
    (31.0, 29.5, 13.3),     # the tip stays, the nose gives up area (h_N/dp = 10)
    (30.7, 30.1, 13.9),
])
def test_the_depth_budget_closes(tmp_path, x_late, area_late, nose_late):
    run, rec = synthetic_run(tmp_path, x_late, area_late, nose_late)
    b = surge.depth_budget(run, rec)
    change = b["h_u"][1] - b["h_u"][0]
    total = b["from_tip"] + b["from_area"] + b["from_nose"]
    # the budget is linear in the tip's move: its error is of order (dx / span)^2
    assert total == pytest.approx(change, abs=2e-4 + 0.05 * abs(change))
    if x_late == 31.0:
        assert b["from_tip"] == 0.0 and b["from_area"] + b["from_nose"] == pytest.approx(change)
