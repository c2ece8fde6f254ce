"""The integration kernels on a harmonic oscillator: symplectic position Verlet is second
order and conserves the energy without drift; Verlet is second order without its Euler
steps, and the Euler step every 40 steps keeps it within a bounded error."""
import numpy as np
import pytest

from sphdem import integrate as ig


def _oscillate(dt, t_end, omega=2.0, scheme="symplectic", euler_every=40):
    pos = np.array([[1.0, 0.0]])
    vel = np.zeros((1, 2))
    rho = np.array([1000.0])
    drho = np.zeros(1)
    pos_n, vel_n, rho_n = np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1)
    vel_prev, rho_prev = vel.copy(), rho.copy()
    bounds = np.array([0, 1])
    vmax = np.zeros(1)
    n = int(round(t_end / dt))
    energy = []
    for step in range(n):
        if scheme == "symplectic":
            ig.predictor(pos, vel, rho, -omega ** 2 * pos, drho, dt, pos_n, vel_n, rho_n,
                         bounds, vmax)
            ig.corrector(pos, vel, rho, -omega ** 2 * pos, drho, dt, pos_n, vel_n, rho_n,
                         bounds)
        else:
            ig.verlet_update(pos, vel, rho, -omega ** 2 * pos, drho, dt,
                             step % euler_every == 0, vel_prev, rho_prev, bounds, vmax)
        energy.append(0.5 * vel[0, 0] ** 2 + 0.5 * omega ** 2 * pos[0, 0] ** 2)
    exact = np.cos(omega * n * dt)
    return abs(pos[0, 0] - exact), np.array(energy)


def test_second_order():
    errors = [_oscillate(dt, 5.0)[0] for dt in (0.02, 0.01, 0.005)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(orders, 2.0, atol=0.1)


def test_no_energy_drift():
    _, e = _oscillate(0.02, 200.0)
    assert np.abs(e - 2.0).max() < 1e-3 * 2.0   # bounded oscillation, 0.1 %
    # no secular drift over 10^4 steps (explicit Euler would grow by a factor e^8 here)
    assert abs(e[-1000:].mean() - e[:1000].mean()) < 5e-5


def test_verlet_second_order_without_euler_steps():
    errors = [_oscillate(dt, 5.0, scheme="verlet", euler_every=10 ** 9)[0]
              for dt in (0.02, 0.01, 0.005)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(orders, 2.0, atol=0.15)


def test_verlet_with_euler_steps_converges():
    """An Euler step every 40 steps adds local O(dt^2) errors 1/40 as often: measured
    orders 1.70 and 1.86 (dt 0.01 -> 0.0025), energy within 0.43 % over 50 periods/pi."""
    errors = [_oscillate(dt, 5.0, scheme="verlet")[0] for dt in (0.01, 0.005, 0.0025)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.5)
    _, e = _oscillate(0.01, 50.0, scheme="verlet")
    assert np.abs(e - 2.0).max() < 0.01 * 2.0


def test_verlet_fails_on_a_viscous_channel(case, run_case):
    """Where the method fails: Verlet's leapfrog on the viscous term of a Poiseuille
    channel at Re = 1 (step limited by viscosity) grows until the run stops, and the build
    warned about it; the symplectic scheme runs the same channel to 2.4 % (L/dp 10)."""
    from sphdem.stepper import SimulationUnstable
    with pytest.raises(SimulationUnstable):
        run_case(case("poiseuille_2d"), {"Re": 1.0, "n_gap": 10, "integrator": "verlet"})
    s, sim = run_case(case("poiseuille_2d"), {"Re": 1.0, "n_gap": 10})
    assert s["linf_error_rel"] < 0.05
    from sphdem.build import build
    from sphdem.case import apply_overrides
    mod = case("poiseuille_2d")
    _, _, info = build(mod.build(apply_overrides(mod.PARAMS, {"n_gap": 10, "integrator": "verlet"})))
    assert any("integrator='verlet'" in w for w in info["warnings"])
