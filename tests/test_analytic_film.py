"""The film start-up reference (sphdem.analytic.nusselt_film with t): it must start from
rest, hold no-slip at the bed and zero shear at the free surface at every time, satisfy
u_t = nu u_zz + g sin(theta), and tend to the Nusselt film. Checked by finite differences
of the series itself (tolerances a few times the differencing error)."""
import numpy as np

from sphdem.analytic import nusselt_film

G, NU, H = 1.7, 0.3, 0.8          # g sin(theta), nu, depth: arbitrary units


def test_starts_from_rest_and_reaches_nusselt():
    z = np.linspace(0.0, H, 41)
    steady = nusselt_film(z, G, NU, H)
    assert np.abs(nusselt_film(z, G, NU, H, t=1e-9)).max() < 1e-3 * steady.max()
    late = nusselt_film(z, G, NU, H, t=20.0 * H * H / NU)
    assert np.abs(late - steady).max() < 1e-12 * steady.max() + 1e-15
    # the slowest mode: exp(-pi^2 nu t / (4 h^2)); at t = 1.5 h^2/nu the surface is 2.55 %
    # short (the former film comparison time)
    short = 1.0 - nusselt_film(H, G, NU, H, t=1.5 * H * H / NU) / nusselt_film(H, G, NU, H)
    assert abs(short - 0.0255) < 5e-4, short


def test_bed_no_slip_free_surface_shear_free_and_pde():
    t, dt, dz = 0.4 * H * H / NU, 1e-6, 1e-4
    z = np.linspace(0.1 * H, 0.9 * H, 9)
    u = lambda zz, tt: nusselt_film(zz, G, NU, H, t=tt)
    assert abs(u(0.0, t)) < 1e-12
    shear_top = (u(H + dz, t) - u(H - dz, t)) / (2 * dz)
    shear_bed = (u(dz, t) - u(-dz, t)) / (2 * dz)
    assert abs(shear_top) < 1e-6 * abs(shear_bed), (shear_top, shear_bed)
    u_t = (u(z, t + dt) - u(z, t - dt)) / (2 * dt)
    u_zz = (u(z + dz, t) - 2 * u(z, t) + u(z - dz, t)) / dz ** 2
    assert np.abs(u_t - (NU * u_zz + G)).max() < 1e-4 * G
