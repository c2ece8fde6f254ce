"""The symplectic position-Verlet kernels are second order (harmonic oscillator) and
conserve the oscillator's energy without drift."""
import numpy as np

from sphdem import integrate as ig
from sphdem.kinds import FLUID


def _oscillate(dt, t_end, omega=2.0):
    kind = np.array([FLUID], np.int8)
    pos = np.array([[1.0, 0.0]])
    vel = np.zeros((1, 2))
    rho = np.array([1000.0])
    drho = np.zeros(1)
    pos_n, vel_n, rho_n = np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1)
    n = int(round(t_end / dt))
    energy = []
    for _ in range(n):
        ig.predictor(kind, pos, vel, rho, -omega ** 2 * pos, drho, dt, pos_n, vel_n, rho_n)
        ig.corrector(kind, pos, vel, rho, -omega ** 2 * pos, drho, dt, 1000.0, pos_n, vel_n, rho_n)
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
