"""validation/run_archive.py: what the reports read from a completed run survives the loss
of validation/runs/ (not committed) and comes back where it was; frames, checkpoints and
other large files are not kept."""
import json
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "validation"))
import run_archive  # noqa: E402


@pytest.fixture
def places(tmp_path, monkeypatch):
    runs, archive = tmp_path / "runs", tmp_path / "archive"
    monkeypatch.setattr(run_archive, "RUNS_ROOT", str(runs))
    monkeypatch.setattr(run_archive, "ARCHIVE", str(archive))
    monkeypatch.setattr(run_archive, "ARCHIVE_LIMIT", 1000)
    return runs, archive


def make_run(folder, status="completed"):
    (folder / "probes").mkdir(parents=True)
    (folder / "frames").mkdir()
    (folder / "summary.json").write_text(json.dumps({"status": status, "mu_r": 1.25}))
    (folder / "probes" / "front.csv").write_text("t,value\n0,1\n1,2\n")
    (folder / "frames" / "frame_00000.h5").write_bytes(b"x" * 10)
    (folder / "checkpoint.h5").write_bytes(b"x" * 10)
    (folder / "grains.h5").write_bytes(b"x" * 2000)          # over the limit


def test_archive_then_restore_round_trip(places):
    runs, archive = places
    sweep = runs / "suspension" / "d8"
    make_run(sweep / "phi=0.2_seed=1")
    make_run(sweep / "phi=0.4_seed=1")
    for name in ("phi=0.2_seed=1", "phi=0.4_seed=1"):
        copied = run_archive.archive_run(str(sweep / name))
        assert sorted(os.path.relpath(c, archive / "suspension" / "d8" / name)
                      for c in copied) == ["probes/front.csv", "summary.json"]
    # a second call copies nothing: the archive is up to date
    assert run_archive.archive_run(str(sweep / "phi=0.2_seed=1")) == []
    # the checkout goes; the sweep folder comes back with its summaries and probes only
    import shutil
    shutil.rmtree(runs)
    restored = run_archive.restore_runs(str(sweep))
    assert sorted(os.path.basename(r) for r in restored) == ["phi=0.2_seed=1", "phi=0.4_seed=1"]
    back = sweep / "phi=0.4_seed=1"
    assert json.loads((back / "summary.json").read_text())["mu_r"] == 1.25
    assert (back / "probes" / "front.csv").read_text().splitlines()[-1] == "1,2"
    assert not (back / "frames").exists() and not (back / "checkpoint.h5").exists()
    assert not (back / "grains.h5").exists()
    # nothing is restored over a run that is there
    assert run_archive.restore_runs(str(sweep)) == []
    # a single run folder restores itself
    shutil.rmtree(back)
    assert run_archive.restore_runs(str(back)) == [str(back)]


def test_a_report_keeps_only_the_files_it_names(places):
    runs, archive = places
    run_archive.ARCHIVE_LIMIT = 10_000          # grains.h5 would fit
    make_run(runs / "suspension" / "d8" / "phi=0.2_seed=1")
    import suspension
    kept = suspension.KEPT
    names = lambda copied: sorted(os.path.basename(c) for c in copied)
    assert names(run_archive.archive_run(str(runs / "suspension" / "d8" / "phi=0.2_seed=1"),
                                         kept)) == ["front.csv", "summary.json"]
    make_run(runs / "grains" / "spin")
    assert "grains.h5" in names(run_archive.archive_run(str(runs / "grains" / "spin")))


def test_archive_refuses_a_folder_outside_the_runs(places, tmp_path):
    make_run(tmp_path / "elsewhere")
    with pytest.raises(ValueError, match="not under"):
        run_archive.archive_run(str(tmp_path / "elsewhere"))


def test_an_unfinished_run_is_carried_and_leaves_the_archive_when_complete(places):
    runs, archive = places
    run = runs / "surge" / "n40"
    make_run(run)
    (run / "summary.json").unlink()
    with pytest.raises(ValueError, match="checkpoint"):
        run_archive.carry_run(str(runs / "surge"))          # not the run: no checkpoint
    carried = sorted(os.path.relpath(c, archive / "surge" / "n40")
                     for c in run_archive.carry_run(str(run)))
    # the grains' series too (over the archive's limit, under the carry's): a restart
    # trims it back to the checkpoint and appends to it
    assert carried == ["checkpoint.h5", "frames/frame_00000.h5", "grains.h5",
                       "probes/front.csv"]
    import shutil
    shutil.rmtree(runs)
    assert run_archive.restore_runs(str(run)) == [str(run)]
    assert (run / "checkpoint.h5").exists() and (run / "frames" / "frame_00000.h5").exists()
    assert (run / "grains.h5").stat().st_size == 2000
    # a later checkpoint of the run itself is not overwritten
    (run / "checkpoint.h5").write_bytes(b"later")
    assert run_archive.restore_runs(str(run)) == []
    assert (run / "checkpoint.h5").read_bytes() == b"later"
    # it completes: the archive keeps the summary and probes, no longer the carried state
    (run / "summary.json").write_text(json.dumps({"status": "completed"}))
    run_archive.archive_run(str(run))
    kept = sorted(os.path.relpath(os.path.join(d, f), archive / "surge" / "n40")
                  for d, _, fs in os.walk(archive / "surge" / "n40") for f in fs)
    assert kept == ["probes/front.csv", "summary.json"]
    with pytest.raises(ValueError, match="completed"):
        run_archive.carry_run(str(run))


def test_a_rewrite_that_drops_stored_entries_is_refused(tmp_path, monkeypatch):
    """A section whose runs were lost before the archive existed keeps its figures: the
    rewrite stops, naming the entries it would drop, unless told to go on."""
    monkeypatch.setattr(run_archive, "REPORT", str(tmp_path))
    (tmp_path / "suspension.json").write_text(json.dumps(
        {"d8": {"by_phi": {"0.2": {"mu_r": 1.5}}}, "d16": {}}))
    run_archive.refuse_to_drop("suspension", {"d8": {"by_phi": {"0.2": {"mu_r": 1.49}}}})
    for new in ({"d8": {}}, {"d16": {"by_phi": {"0.4": {"mu_r": 2.9}}}}):
        with pytest.raises(SystemExit) as lost:
            run_archive.refuse_to_drop("suspension", new, rerun="--levels d8")
        assert "holds d8," in str(lost.value) and "(--levels d8)" in str(lost.value)
    with pytest.raises(SystemExit, match="holds d8:0.4"):    # a fraction not re-run
        (tmp_path / "suspension.json").write_text(json.dumps(
            {"d8": {"by_phi": {"0.2": {"mu_r": 1.5}, "0.4": {"mu_r": 2.3}}}}))
        run_archive.refuse_to_drop("suspension", {"d8": {"by_phi": {0.2: {"mu_r": 1.49}}}})
    run_archive.refuse_to_drop("suspension", {}, allow=True)
    run_archive.refuse_to_drop("debris", {})          # no stored section: nothing to lose


def test_levels_re_run_are_compared_with_the_stored_figures(tmp_path, monkeypatch):
    """While a lost level keeps the section from being rewritten, the levels re-run are set
    against the stored figures, with the change per phi and the levels still missing."""
    import common
    import suspension
    for module in (run_archive, common, suspension):
        monkeypatch.setattr(module, "REPORT", str(tmp_path))
    row = dict(phi_placed=0.2, seeds=3, mu_r=1.5, mu_r_seed_std=0.05, n_particles=6800,
               unresolved_gap_fraction=0.3, wall_seconds=300.0)
    (tmp_path / "suspension.json").write_text(json.dumps(
        {"d8": {"by_phi": {"0.2": row, "0.4": dict(row, phi_placed=0.4)}},
         "d6": {"by_phi": {"0.2": row}}, "d8_long": {"by_phi": {"0.2": row}}}))
    (tmp_path / "suspension.md").write_text("# Suspension\n\n(code abc1234); ...\n")
    empty = ({"runs": [], "pure": None}, {})
    stats = {lv: empty for lv in suspension.LEVELS}
    stats["d8"] = ({"runs": [], "pure": None},
                   {"by_phi": {0.2: dict(row, mu_r=1.65, wall_seconds=200.0)}})
    stats["d6"] = ({"runs": [], "pure": None}, {"by_phi": {0.2: dict(row, seeds=1)}})
    suspension.rerun_check(stats)
    text = (tmp_path / "suspension_rerun.md").read_text()
    assert "code abc1234" in text and "d8_long not yet" in text
    assert "| d8 | 0.200 | 3 / 3 | 1.500 ± 0.050 | 1.650 ± 0.050 | +10.0 % |" in text
    assert "| d6 | 0.200 | 3 / 1 | 1.500 ± 0.050 | 1.500 ± 0.050 | 1 of 3 seeds so far |" in text
    assert "not re-run: d8 phi = 0.4" in text
    assert "|\n\nParticles that differ" in text          # the table ends before the prose
    # nothing re-run any more that the stored section holds: the comparison goes
    stats["d8"] = stats["d6"] = empty
    suspension.rerun_check(stats)
    assert not (tmp_path / "suspension_rerun.md").exists()
