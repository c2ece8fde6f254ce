"""validation/debris.findings: the verdicts on the debris surges follow the numbers: the
Froude numbers against the field's range, whether the depth pattern's speed follows the
boulders, which sensitivity run recovers the pure matrix's Fr, and how much of the
boulders' buoyancy the fluid supplies."""
import json
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "validation"))
import debris  # noqa: E402

PARAMS = dict(phi=0.0, h0=2.0, n_depth=20, slope_deg=10.0, g=9.81, rho=2000.0,
              material="limestone", friction=-1.0, boulder_density=-1.0)


def surge(tmp_path, name, phi, fr, u_f, u_mix, v_b=None, budget=None, gap=None, **params):
    folder = tmp_path / name
    folder.mkdir()
    if v_b is not None:
        (folder / "record.json").write_text(json.dumps(
            {"boulders_on_bed": 0.9, "boulder_speed": v_b, "budget": budget,
             "bed_gap_dp": gap}))
    return {"dir": str(folder), "params": dict(PARAMS, phi=phi, **params), "froude": fr,
            "phi_slug": phi,
            "froude_spread": 0.02, "front_velocity": u_f, "front_velocity_spread": 0.05,
            "mean_velocity": u_mix, "flow_height": 1.3, "reynolds_uniform": 17.5,
            "roll_wave_threshold_re": 4.7, "celerity_rel_to_shallow_water": 0.12}


def budget(support):
    arch = 77.8e3
    return dict(gravity_x=18.5e3, fluid_x=2.6e3, contact_x=-21.3e3, weight_n=105e3,
                fluid_n=support * arch, contact_n=105e3 - support * arch,
                archimedes_submerged=arch, submerged_share=1.0)


@pytest.fixture(autouse=True)
def no_matrix_resolution_run(monkeypatch):
    """The findings read the archive's refined matrix run only where a test gives one."""
    monkeypatch.setattr(debris, "_matrix_resolution_runs", lambda: [])


@pytest.fixture
def pure_and_laden(tmp_path):
    """The pure matrix and the phi = 0.2 surge as the archive has them (Fr 1.88, 0.30; the
    fluid supplying 57 % of the boulders' Archimedes force)."""
    return (surge(tmp_path, "p", 0.0, 1.88, 7.0, 3.0),
            surge(tmp_path, "b", 0.2, 0.30, 1.05, 1.45, v_b=1.05, budget=budget(0.57)))


def test_the_froude_verdicts_follow_the_field_range(tmp_path, monkeypatch, pure_and_laden):
    monkeypatch.setattr(debris, "_sensitivity_runs", lambda: {})
    pure, laden = pure_and_laden
    text = debris.findings([pure, laden])
    assert "Fr = 1.88 ± 0.02, above the field's 0.7-1" in text
    assert "Fr = 0.30 ± 0.02 (below the field's 0.7-1)" in text
    # slower than the fluid, at the boulders' speed: a hump celerity, not a front
    assert "At phi = 0.2 the depth pattern moves with the boulders" in text
    within = surge(tmp_path, "b2", 0.2, 0.85, 3.5, 2.0, v_b=1.0, budget=budget(0.57))
    text = debris.findings([pure, within])
    assert "Fr = 0.85 ± 0.02 (within the field's 0.7-1)" in text
    assert "moves with the boulders" not in text
    # the bulk Froude number: 3.0 / sqrt(9.81 x 1.3 x cos 10 deg) = 0.846
    assert "0.85 at phi = 0" in text


def test_the_buoyancy_shortfall_is_reported_only_when_there_is_one(tmp_path, monkeypatch,
                                                                    pure_and_laden):
    monkeypatch.setattr(debris, "_sensitivity_runs", lambda: {})
    pure, short = pure_and_laden
    text = debris.findings([pure, short])
    assert "the fluid supplies 57% of the Archimedes force" in text
    assert "The fluid holds up only 57% of the boulders' Archimedes force" in text
    full = surge(tmp_path, "c", 0.2, 0.30, 1.05, 1.45, v_b=1.05, budget=budget(0.98))
    assert "holds up only" not in debris.findings([pure, full])
    assert "More than Archimedes" not in debris.findings([pure, full])
    lifted = surge(tmp_path, "e", 0.2, 0.48, 1.64, 1.83, v_b=1.62, budget=budget(1.35))
    text = debris.findings([pure, lifted])
    assert "More than Archimedes: phi = 0.2: the fluid carries 135% of the Archimedes" in text
    assert "the pure matrix's 3.00 over 1.64" in text         # 3.0 / 1.83
    assert "cushion" not in text            # fluid pairs, no gaps recorded: no explanation
    on_cushion = surge(tmp_path, "g", 0.2, 0.48, 1.64, 1.83, v_b=1.62, budget=budget(1.35),
                       gap=[0.21, 0.39, 1.26], grain_pressure="solid_pairs")
    text = debris.findings([pure, on_cushion])
    assert "the boulders ride 0.39 dp above the bed" in text
    assert "With phi = 0.2 the boulders float on a pressure cushion" in text
    high = surge(tmp_path, "h", 0.2, 0.48, 1.64, 1.83, v_b=1.62, budget=budget(1.35),
                 gap=[1.5, 3.0, 6.0], grain_pressure="solid_pairs")
    assert "cushion" not in debris.findings([pure, high])     # lifted by more than dp
    none = surge(tmp_path, "d", 0.4, 0.22, 0.74, 0.85, v_b=0.65, budget=None)
    assert "No force budget for phi = 0.4" in debris.findings([pure, short, none])


def test_the_sensitivity_verdict_names_what_recovers_the_flow(tmp_path, monkeypatch,
                                                             pure_and_laden):
    pure, base = pure_and_laden
    weak = {"friction_0": surge(tmp_path, "f0", 0.2, 0.52, 1.78, 2.03, v_b=1.74,
                                budget=budget(0.64), friction=0.0)}
    monkeypatch.setattr(debris, "_sensitivity_runs", lambda: weak)
    text = debris.findings([pure, base])
    assert "friction 0 recovers 14 %" in text        # (0.52 - 0.30) / (1.88 - 0.30)
    assert "None of these accounts for most of it" in text
    strong = {"friction_0": surge(tmp_path, "f1", 0.2, 1.50, 5.0, 2.8, v_b=2.5,
                                  budget=budget(0.64), friction=0.0)}
    monkeypatch.setattr(debris, "_sensitivity_runs", lambda: strong)
    text = debris.findings([pure, base])
    assert "friction 0 accounts for most of it" in text


def test_submerged_area_of_a_disk():
    """The Archimedes reference of the force budget: the disk's area under the level,
    against the circular segment's closed form, and its limits."""
    import math
    import numpy as np
    r = 0.4
    area = debris.submerged_area(np.full(5, r), np.zeros(5), np.array([-1, -r, 0, r / 2, 1.0]))
    half_angle = 2 * math.acos(0.5)            # the dry cap above y = r/2 subtends 2 pi / 3
    dry = 0.5 * r * r * (half_angle - math.sin(half_angle))
    assert np.allclose(area, [0, 0, math.pi * r * r / 2, math.pi * r * r - dry, math.pi * r * r],
                       rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("fine_speed, verdict", [
    (2.95, "the matrix is resolved at h0/dp = 20 and what changes with dp is the boulders'"),
    (2.50, "the matrix's own flow changes with dp as well")])
def test_the_matrix_refined_is_compared_with_the_mixture_refined(tmp_path, monkeypatch,
                                                                 pure_and_laden, fine_speed,
                                                                 verdict):
    pure, base = pure_and_laden
    mixtures = {name: surge(tmp_path, name, 0.2, fr, u_f, u, v_b=u_f, budget=budget(1.35),
                            grain_pressure="solid_pairs", n_depth=n)
                for name, fr, u_f, u, n in (("sp20", 0.48, 1.64, 1.83, 20),
                                            ("sp30", 0.37, 1.29, 1.52, 30))}
    monkeypatch.setattr(debris, "_sensitivity_runs", lambda: mixtures)
    fine = surge(tmp_path, "p30", 0.0, 1.85, 6.9, fine_speed, n_depth=30)
    monkeypatch.setattr(debris, "_matrix_resolution_runs", lambda: [fine])
    text = debris.findings([pure, base])
    change = 100 * (fine_speed / 3.0 - 1)
    assert (f"Refined from h0/dp = 20 to 30, the matrix alone moves at {fine_speed:.2f} m/s "
            f"mean against 3.00 ({change:+.1f} %)") in text
    assert "changes the mixture's speed (phi = 0.2, solid_pairs) by -16.9 %" in text  # 1.52/1.83
    assert verdict in text
