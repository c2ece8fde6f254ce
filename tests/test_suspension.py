"""Short version of the suspension viscosity (cases/suspension_poiseuille_2d.py): disks
6 dp across (the validation uses 8 and 16), a channel 5 diameters wide (the validation:
10), to t nu / W^2 = 0.8, averaged over its second half.

Measured here: the pure fluid flows at 1/0.993 of plane Poiseuille's flux; at phi = 0.31
(10 disks) mu_r = 1.47 (1.62 with lattice-filled disks, whose hole in the fluid was too
large), below Krieger-Dougherty's 2.21 and 0.90 of Einstein's 1.63: the channel is narrow
(the disks cannot reach the walls, where the shear is highest: the same law with this
channel's wall-depleted profile gives 1.58, analytic.confined_krieger_dougherty) and 46 %
of the near gaps are under 2h, where lubrication is not resolved. The run is short (strain
< 1): the validation's phi = 0.3 at D = 8 dp rose from mu_r = 1.87 to 2.20 when run four
times longer, so this is a start-up figure, which is why the bounds stay loose."""
import pytest

COARSE = {"n_diameter": 6, "W_over_D": 5.0, "t_visc": 0.8, "average": 0.5}


@pytest.mark.slow
def test_pure_channel_flux_is_poiseuille(case, run_case):
    summary, _ = run_case(case("suspension_poiseuille_2d"), dict(COARSE, phi=0.0, L_over_W=0.5))
    # mu_r = U0 / U: the SPH pure fluid's flux against f W^2 / (12 nu), 2 %
    assert abs(summary["mu_r"] - 1.0) < 0.02
    assert summary["window_drift_rel"] < 0.01


@pytest.mark.slow
def test_disks_raise_the_viscosity_between_einstein_and_krieger_dougherty(case, run_case):
    summary, _ = run_case(case("suspension_poiseuille_2d"), dict(COARSE, phi=0.3, seed=1))
    assert summary["n_grains"] == 10
    # looser than the validation's 10 %: above 0.85 x Einstein's dilute value (no grain
    # coupling would give 1) and not above Krieger-Dougherty by more than 10 %
    assert 0.85 * summary["mu_r_einstein"] < summary["mu_r"] < 1.1 * summary["mu_r_kd"]
    assert summary["window_drift_rel"] < 0.05
    # the failure the report maps: gaps under 2h exist at this fraction
    assert 0.0 < summary["unresolved_gap_fraction"] < 1.0


def test_confined_krieger_dougherty_limits():
    """The channel reference (sphdem.analytic.confined_krieger_dougherty): no disks, no
    change (1 to the quadrature's 1e-6); the wall-depleted layers are a fixed number of radii thick, so
    the flux-based mu_r approaches the bulk Krieger-Dougherty law as the channel widens,
    its deficit falling as D / W (x10 wider, ~x10 smaller); in a 10 D channel it lies well
    below the bulk law (at phi = 0.4: 2.19 against 3.00)."""
    from sphdem.analytic import confined_krieger_dougherty, krieger_dougherty
    assert confined_krieger_dougherty(0.0, 10.0) == pytest.approx((1.0, 1.0), abs=1e-6)
    bulk = float(krieger_dougherty(0.3))
    gaps = [bulk - confined_krieger_dougherty(0.3, w)[0] for w in (100.0, 1000.0)]
    assert 0 < gaps[1] < gaps[0] and gaps[0] / gaps[1] == pytest.approx(10.0, rel=0.1)
    assert gaps[1] / bulk < 0.01
    flux, centre = confined_krieger_dougherty(0.4, 10.0)
    assert flux == pytest.approx(2.19, abs=0.01) and flux < 0.75 * float(krieger_dougherty(0.4))
    assert flux < centre < float(krieger_dougherty(0.4))
