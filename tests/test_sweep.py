"""`sphdem sweep`: a grid of runs on a dask LocalCluster, gathered into sweep.csv; failed
runs are rows, completed runs are reused on a second call."""
import csv
import os

from sphdem.cli import main
from sphdem.sweep import grid, sweep

CASE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "cases",
                    "hydrostatic_2d.py")


def test_grid_is_the_product_of_the_axes():
    runs = grid(["a=1,2", "b=x", "c=3,4,5"])
    assert len(runs) == 6
    assert runs[0] == ("a=1_c=3", ["a=1", "b=x", "c=3"])     # fixed keys stay out of names
    assert len({name for name, _ in runs}) == 6
    # runs added to a grid later (two more seeds at one phi) take the grid's names
    assert [name for name, _ in grid(["phi=0.4", "seed=4,5"], name_keys=("phi",))] == \
        ["phi=0.4_seed=4", "phi=0.4_seed=5"]


def test_sweep_runs_gathers_reports_failures_and_resumes(tmp_path):
    out = str(tmp_path / "sw")
    sets = ["n_depth=8,10", "t_end=0.05", "wall=mdbc,nonsense"]
    rows = sweep(CASE, sets, out, workers=2, progress=False)
    by = {r["run"]: r for r in rows}
    assert by["n_depth=8_wall=mdbc"]["status"] == "completed"
    assert by["n_depth=10_wall=mdbc"]["status"] == "completed"
    assert by["n_depth=8_wall=nonsense"]["status"] == "bad_input"
    assert "not a known wall model" in by["n_depth=8_wall=nonsense"]["message"]
    # the figures of merit are columns; each run kept its own summary
    assert 0 < by["n_depth=10_wall=mdbc"]["pressure_bottom_rel_error"] < 0.2
    assert os.path.exists(os.path.join(out, "n_depth=10_wall=mdbc", "summary.json"))
    table = list(csv.DictReader(open(os.path.join(out, "sweep.csv"))))
    assert len(table) == 4 and {"run", "n_depth", "wall", "status"} <= set(table[0])
    # again: the completed runs are reused, the failed ones retried (and fail again)
    again = {r["run"]: r for r in sweep(CASE, sets, out, workers=1, progress=False)}
    assert again["n_depth=8_wall=mdbc"]["message"] == "reused"
    assert again["n_depth=8_wall=mdbc"]["pressure_bottom_rel_error"] == \
        by["n_depth=8_wall=mdbc"]["pressure_bottom_rel_error"]
    assert again["n_depth=10_wall=nonsense"]["status"] == "bad_input"
    # the CLI exits 3 when a run failed, and names it
    assert main(["sweep", CASE, "--set", "n_depth=8", "--set", "t_end=0.05", "--set",
                 "wall=nonsense", "--out", out, "--quiet"]) == 3
    # a later sweep into the folder keeps the earlier runs' rows in the table
    table = {r["run"]: r for r in csv.DictReader(open(os.path.join(out, "sweep.csv")))}
    assert set(table) == set(by) | {"run"}
    assert table["n_depth=10_wall=mdbc"]["status"] == "completed"


def test_sweep_continues_an_interrupted_run_from_its_checkpoint(tmp_path):
    """A run cut off mid-way (checkpoint, no summary) is continued, not restarted: the
    resumed run reaches t_end and agrees with an uninterrupted one."""
    out = str(tmp_path / "sw")
    whole = sweep(CASE, ["n_depth=8", "t_end=0.05"], str(tmp_path / "whole"), workers=1,
                  progress=False)[0]
    # the same run stopped at half time: its folder keeps the checkpoint, loses the summary
    sweep(CASE, ["n_depth=8", "t_end=0.025"], out, workers=1, progress=False)
    os.remove(os.path.join(out, "run", "summary.json"))
    row = sweep(CASE, ["n_depth=8", "t_end=0.05"], out, workers=1, progress=False)[0]
    assert row["status"] == "completed" and row["message"] == "resumed from its checkpoint"
    # the step count went on from the checkpoint's to the whole run's
    assert abs(row["n_steps"] - whole["n_steps"]) <= 2
    # the hydrostatic pressure figure of the continued run matches the uninterrupted one
    assert abs(row["pressure_bottom_rel_error"] - whole["pressure_bottom_rel_error"]) < 1e-3
