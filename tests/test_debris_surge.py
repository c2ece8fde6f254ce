"""Short versions of the debris-flow surge (cases/debris_surge_2d.py): coarse (h0/dp = 8,
so boulders of at least 4 dp are 1 m across), 8 s and 4 s instead of 40 s.

Measured here: the pure matrix settles within 5 s into one roll wave per period; its mean
velocity is 2.97 m/s against the Nusselt film of the mean depth 3.10 m/s (-4 %), its
celerity 6.59 m/s against u + sqrt(g h cos theta) = 6.20 m/s of the uniform film (+6 %).
With four 1-1.2 m boulders in the 1 m flow the mixture moves at 2/3 of the pure speed."""
import numpy as np
import pytest

COARSE = {"n_depth": 8, "d_min": 1.0, "d_max": 1.2}


@pytest.mark.slow
def test_pure_matrix_becomes_a_roll_wave_at_the_film_flux(case, run_case):
    summary, _ = run_case(case("debris_surge_2d"), dict(COARSE, phi=0.0, t_end=8.0, t_avg=5.0))
    # the flux of the periodic channel is the Nusselt film's of its mean depth (the wave
    # changes it a little), 10 %
    assert abs(summary["mean_velocity"] / summary["mean_velocity_uniform"] - 1) < 0.10
    # above Benjamin-Yih's threshold the surge survives as a travelling roll wave: a
    # stationary celerity near u + sqrt(g h cos theta) (Dressler's critical point), 15 %
    assert summary["reynolds_uniform"] > summary["roll_wave_threshold_re"]
    assert abs(summary["celerity_rel_to_shallow_water"]) < 0.15
    assert summary["front_velocity_spread"] < 0.1 * summary["front_velocity"]
    assert summary["flow_height"] > 1.2 * summary["mean_depth"]


@pytest.mark.slow
def test_boulders_ride_in_the_flow_and_slow_it(case, run_case):
    summary, sim = run_case(case("debris_surge_2d"), dict(COARSE, phi=0.2, t_end=4.0, t_avg=2.0))
    from sphdem.run import Run
    run = Run(sim)
    assert summary["n_boulders"] == len(run.grains) > 0
    dp = 2.0 / COARSE["n_depth"]
    radii = case("debris_surge_2d").boulder_radii(run, sim.case_params)
    for r, g in zip(radii, run.grains.values()):
        # contacts keep every boulder on or above the bed (the overlap of limestone under
        # its own weight is micrometres), and it moves downslope with the flow
        assert (g["centre"][:, 2] - r).min() > -0.01 * dp
        assert g["vel"][len(g["vel"]) // 2:, 0].mean() > 0.1
    # the boulder-laden flow is slower than the pure film of the same mean depth
    assert summary["mean_velocity"] < 0.9 * summary["mean_velocity_uniform"]
    assert np.isfinite(summary["froude"]) and summary["front_enrichment"] is not None
