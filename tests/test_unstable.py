"""A run that goes unstable stops with a diagnosis and never writes a bad frame; the
remedy removes the failure."""
import glob
import json
import os

import h5py
import numpy as np
import pytest

from sphdem.stepper import SimulationUnstable

# Poiseuille at Re = 0.01, L/dp = 20: the acoustic step is 7 x the viscous limit
UNSTABLE = {"Re": 0.01, "n_gap": 20, "t_visc": 0.2, "dt_viscous": False}


def test_viscous_blow_up_diagnosed(case, run_case, tmp_path):
    out = str(tmp_path / "run")
    with pytest.raises(SimulationUnstable) as info:
        run_case(case("poiseuille_2d"), UNSTABLE, out=out)
    msg = str(info.value)
    assert "simulation unstable at t =" in msg and "dt_viscous=True" in msg
    d = info.value.diagnosis
    assert d["reason"] in ("mach", "nonfinite", "density_band")
    assert d["n_particles"] > 0 and d["dt_over_viscous_limit"] > 3
    assert d["limiter"] in ("force", "acoustic")
    summary = json.load(open(os.path.join(out, "summary.json")))
    assert summary["status"] == "unstable" and summary["diagnosis"]["reason"] == d["reason"]
    frames = sorted(glob.glob(os.path.join(out, "frames", "*.h5")))
    assert len(frames) == d["last_good_frame"] + 1
    for f in frames:
        with h5py.File(f) as h:
            assert np.all(np.isfinite(h["vel"][:])) and np.all(np.isfinite(h["rho"][:]))


def test_viscous_criterion_is_the_remedy(case, run_case):
    s, _ = run_case(case("poiseuille_2d"), dict(UNSTABLE, dt_viscous=True))
    assert s["status"] == "completed"
    assert s["dt_limiters"].get("viscous", 0) > 0.9 * s["n_steps"]
    assert s["linf_error_rel"] < 0.05


def test_fluid_leaving_domain(case, run_case):
    """A jet thrown over the tank wall leaves the domain: stopped and located."""
    from sphdem import Box, Fluid, Scene, Tank
    from sphdem.run import Simulation
    s = Scene(dim=2, dp=0.02, fluid=Fluid(c0=60.0))
    s.add_fluid(Box((0.1, 0, 0.0), (0.3, 0, 0.2)), velocity=(5.0, 0, 3.0))
    s.add_wall(Tank((0, 0, 0), (0.6, 0, 0.3)), name="tank")
    s.domain = ((-0.1, 0, -0.1), (0.8, 0, 1.0))
    s.t_end = 1.0
    with pytest.raises(SimulationUnstable, match="left the domain") as info:
        Simulation(s, progress=False).run()
    assert info.value.diagnosis["reason"] == "left_domain"
    assert info.value.diagnosis["bbox_hi"][0] > 0.8
