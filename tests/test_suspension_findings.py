"""validation/suspension.findings: the report's verdicts on the suspension runs follow the
numbers (target met or not, a refinement within or beyond the seeds' spread and in which
direction, the strain's effect against the refinement's), none is written in."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "validation"))
import suspension  # noqa: E402


def row(phi, mu_r, kd_err, **extra):
    base = dict(phi_placed=phi, seeds=3, n_grains=int(130 * phi), mu_r=mu_r,
                mu_r_seed_std=0.05 * mu_r, mu_r_time_spread=0.01 * mu_r, kd_rel_error=kd_err,
                kd=mu_r / (1 + kd_err), kd_confined=0.9 * mu_r / (1 + kd_err),
                kd_confined_rel_error=kd_err + 0.1, unresolved_gap_fraction=0.4, strain=1.0,
                window_drift_rel=0.01)
    return dict(base, **extra)


def run(phi, seed, mu_r, gaps=0.4, kd_err=0.0, t_visc=1.0):
    return {"params": {"phi": phi, "seed": seed, "t_visc": t_visc}, "mu_r": mu_r,
            "phi_placed": phi, "kd_rel_error": kd_err, "unresolved_gap_fraction": gaps}


def scene(long_err_at_04=-0.06, mu16_at_04=2.4, long_phis=(0.1, 0.2, 0.3, 0.4), gaps8=0.4):
    """d8 short runs (seed 1 off its level's mean), d8_long with the given KD error at
    phi = 0.4, and d16_short seed 1."""
    empty = ({"runs": [], "pure": None}, {})
    stats = {lv: empty for lv in suspension.LEVELS}
    phis = (0.1, 0.2, 0.3, 0.4)
    # seed 1 of d8 at 0.95 of the level's mean: a mean taken for seed 1 would show
    mean8 = {0.1: 1.15, 0.2: 1.4, 0.3: 1.8, 0.4: 2.4}
    stats["d8"] = ({"runs": [run(q, s, mean8[q] * (0.95 if s == 1 else 1.025), gaps=gaps8)
                             for q in phis for s in (1, 2, 3)], "pure": None},
                   {"by_phi": {q: row(q, mean8[q], -0.1, unresolved_gap_fraction=gaps8)
                               for q in phis}})
    long_mu = {0.1: 1.2, 0.2: 1.56, 0.3: 2.06, 0.4: 3.0 * (1 + long_err_at_04)}
    long_err = {0.1: -0.04, 0.2: -0.005, 0.3: -0.02, 0.4: long_err_at_04}
    stats["d8_long"] = (
        {"runs": [run(q, s, long_mu[q] * (1 + 0.03 * (s - 2)), kd_err=long_err[q], t_visc=4.0)
                  for q in long_phis for s in (1, 2, 3)], "pure": None},
        {"by_phi": {q: row(q, long_mu[q], long_err[q], strain=3.0) for q in long_phis},
         "eta_phi_m_fit": (1.95, 0.89)})
    stats["d16_short"] = ({"runs": [run(0.2, 1, 1.34, gaps=0.2), run(0.4, 1, mu16_at_04, gaps=0.2)],
                           "pure": None}, {})
    return stats


def test_the_target_verdict_follows_the_long_runs():
    met = suspension.findings(scene(-0.06))
    assert "every fraction up to 0.4: the issue's target is met by the means" in met
    assert "The closest call is phi = 0.40, 4.0 points inside the bound" in met
    missed = suspension.findings(scene(-0.15))
    assert "Beyond 10 % of Krieger-Dougherty (phi_m = 0.82) at phi = 0.40" in missed
    # seeds 2.55 x (0.97, 1, 1.03): standard error 0.044, 1.5 % of KD = 2.55 / 0.85
    assert "(5.0 points past the bound, against a standard error of the mean of 1.5 %)" \
        in missed
    near = suspension.findings(scene(-0.105))
    assert "0.5 points past the bound" in near and "within one standard error of it" in near
    assert "target is met" not in missed
    partial = suspension.findings(scene(-0.06, long_phis=(0.1,)))
    assert "The target cannot be judged yet: phi = 0.2, 0.3, 0.4 not run" in partial
    assert "target is met" not in partial


def test_the_short_runs_rise_is_seed_by_seed_and_sorted_by_phi():
    text = suspension.findings(scene(-0.06))
    # seed-matched: at phi = 0.2, 1.56 x (0.97, 1, 1.03) against 1.4 x (0.95, 1.025, 1.025)
    gains = [1.56 * 0.97 / (1.4 * 0.95), 1.56 / (1.4 * 1.025), 1.56 * 1.03 / (1.4 * 1.025)]
    assert f"+{100 * (sum(gains) / 3 - 1):.0f} %" in text.split("phi = 0.1, 0.2")[0]
    assert "The same packings run 4 times longer" in text


def test_a_refinement_is_called_by_its_size_and_direction():
    # d8 seed 1 at phi = 0.4 is 0.95 x 2.4 = 2.28; the seeds' spread is 5 %
    within = suspension.findings(scene(mu16_at_04=2.33))          # +2.2 %
    assert "+2.2 % from 8 to 16 dp" in within
    assert "the 8 to 16 dp change is within the d8 seeds' spread (± 5.0 %)" in within
    up = suspension.findings(scene(mu16_at_04=2.80))              # +22.8 %
    assert "mu_r moves beyond the seeds' spread: up at phi = 0.4" in up
    # phi = 0.2: seed 1 at 1.33, 16 dp at 1.34: within; now make 0.4 drop by 13 %
    down = suspension.findings(scene(mu16_at_04=1.98))
    assert "down at phi = 0.4" in down and "up at" not in down
    assert "stays within" not in down
    # the share of gaps under 2h: 0.4 at 8 dp, 0.2 at 16 dp
    assert "falls to 50 % of its value" in up


def test_the_strain_and_the_refinement_are_compared_by_size():
    # phi = 0.4: refining +22.8 % against the long run's seed 1 (2.82 x 0.97) / 2.28 = +20 %
    text = suspension.findings(scene(mu16_at_04=2.80))
    assert "the strain changes mu_r less than the refinement does" in \
        text.split("phi = 0.4: mu_r")[1]
    # phi = 0.2: refining +0.8 %, the strain +13.7 %
    assert "the strain changes mu_r more than the refinement does" in text.split("phi = 0.4: mu_r")[0]


def test_degenerate_levels_do_not_break_the_findings():
    no_gaps = suspension.findings(scene(gaps8=0.0))       # no share to divide by
    assert "Resolution" in no_gaps and "share of near gaps under 2h falls" not in no_gaps
    stats = scene()
    stats["d8_long"] = ({"runs": [], "pure": None}, {})
    text = suspension.findings(stats)
    assert "Long runs" not in text and "(start-up figures, above)" not in text


def test_the_gap_pressure_change_is_called_against_the_seed_spread():
    # d8_long at phi = 0.2: seeds 1.56 x (0.97, 1, 1.03), spread 2.45 %; seed 1 = 1.513
    stats = scene()
    assert "Pressure across the gaps" not in suspension.findings(stats)
    for mu, verdict in ((1.53, "within"), (1.70, "beyond")):
        stats["d8_solid_pairs"] = ({"runs": [run(0.2, 1, mu, gaps=0.3)], "pure": None},
                                   {"by_phi": {0.2: row(0.2, mu, mu / 1.56 - 1.0)}})
        text = suspension.findings(stats)
        assert f"phi = 0.2: mu_r {mu:.3f} against 1.513 ({100 * (mu / 1.5132 - 1):+.1f} %" \
            in text
        assert f"the change is {verdict} d8_long's seed spread (2.4 %)" in text
        assert "gaps under 2h 0.30 against 0.40" in text
    stats["d8_long"] = ({"runs": [run(0.2, 1, 1.52)], "pure": None},
                        {"by_phi": {0.2: row(0.2, 1.52, -0.03, seeds=1)}})
    text = suspension.findings(stats)
    assert "d8_long has one seed: no spread to judge by" in text and "nan" not in text


def test_the_long_refinement_is_called_against_the_seed_spread_and_the_target():
    # d8_long at phi = 0.4 (error -6 %): seeds 2.82 x (0.97, 1, 1.03), spread 2.45 %,
    # seed 1 = 2.7354, KD = 3.0
    stats = scene(-0.06)
    assert "Resolution at the long protocol" not in suspension.findings(stats)
    for change, verdict in ((0.20, "beyond"), (0.01, "within")):
        mu16 = 2.7354 * (1 + change)
        r16 = dict(run(0.4, 1, mu16, gaps=0.2, kd_err=mu16 / 3.0 - 1, t_visc=4.0),
                   window_drift_rel=0.012)
        stats["d16"] = ({"runs": [r16], "pure": None}, {"by_phi": {0.4: row(0.4, mu16, 0.0)}})
        text = suspension.findings(stats).split("Resolution at the long protocol")[1]
        assert (f"phi = 0.4: mu_r {mu16:.3f} at 16 dp ({100 * (mu16 / 3 - 1):+.1f} % from KD) "
                f"against 2.735 at 8 dp (-6.0 %), {100 * change:+.1f} % from 8 to 16 dp, "
                f"{verdict} d8_long's seed spread (± 2.4 %)") in text
        assert "near gaps under 2h 0.20 against 0.40" in text
        assert "drifts by 1.2 % between the halves" in text
        scaled = 2.82 * (1 + change)
        assert (f"mean 2.820 would become {scaled:.3f}, {100 * (scaled / 3 - 1):+.1f} % from KD, "
                + ("beyond" if change > 0.1 else "within") + " the target's 10 %") in text
        assert "phi = 0.2 at 16 dp has not completed yet" in text
        assert ("are not resolved there" in text) == (verdict == "beyond")
        assert ("does not explain" in text) == (verdict == "within")


def test_a_second_refined_packing_is_paired_by_seed_and_measures_the_target():
    # d8_long at phi = 0.4: seeds 1, 2 = 2.7354, 2.82 (KD = 3.0); 16 dp runs of seeds 2
    # and 1 (listed out of order) move by +8 % and +12 %
    stats = scene(-0.06)
    mu16 = {1: 2.7354 * 1.12, 2: 2.82 * 1.08}
    runs16 = [dict(run(0.4, s, mu16[s], gaps=0.2, kd_err=mu16[s] / 3.0 - 1, t_visc=4.0),
                   window_drift_rel=0.01 * s) for s in (2, 1)]
    stats["d16"] = ({"runs": runs16, "pure": None},
                    {"by_phi": {0.4: row(0.4, sum(mu16.values()) / 2, 0.0, seeds=2)}})
    text = suspension.findings(stats).split("Resolution at the long protocol")[1]
    assert "seeds 1, 2, d8_long's packings of those seeds scaled" in text
    assert (f"phi = 0.4 (seeds 1 / 2): mu_r {mu16[1]:.3f} / {mu16[2]:.3f} at 16 dp "
            f"(+2.1 % / +1.5 % from KD) against 2.735 / 2.820 at 8 dp") in text
    assert "+12.0 % / +8.0 % from 8 to 16 dp (mean +10.0 %), beyond d8_long's seed" in text
    assert "drift by 1.0 / 2.0 % between the halves of their windows" in text
    mean = sum(mu16.values()) / 2
    assert (f"Over its 2 packings the 16 dp mean is {mean:.3f} ± {abs(mu16[1] - mu16[2]) / 2:.3f}"
            f" (standard error), {100 * (mean / 3 - 1):+.1f} % from KD: within the target's "
            "10 %, measured on 2 packings") in text
    assert ("would become 3.102, +3.4 % from KD, within the target's 10 % (an estimate from "
            "2 packings") in text


def test_a_single_refined_packing_is_named_by_its_own_seed():
    stats = scene(-0.06)
    mu16 = 2.82 * 1.08         # d8_long's seed 2 (2.82) refined
    r16 = dict(run(0.4, 2, mu16, gaps=0.2, kd_err=mu16 / 3.0 - 1, t_visc=4.0),
               window_drift_rel=0.01)
    stats["d16"] = ({"runs": [r16], "pure": None}, {"by_phi": {0.4: row(0.4, mu16, 0.0, seeds=1)}})
    text = suspension.findings(stats).split("Resolution at the long protocol")[1]
    assert "seed 2, d8_long's seed-2 packing scaled" in text
    assert "against 2.820 at 8 dp (-6.0 %), +8.0 % from 8 to 16 dp" in text
    assert "Were every packing to move as seed 2 does" in text and "from one packing" in text
    assert "16 dp mean is" not in text
