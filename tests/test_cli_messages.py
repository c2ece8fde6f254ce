"""What `sphdem run` tells the user: the short summary (or --json), restart errors as
`sphdem: error:` with exit code 2, a failing evaluate() that still leaves summary.json
(exit code 4), grammatical --set type errors, and walls outside a given scene.domain."""
import contextlib
import io
import json
import math
import os
import shutil

import h5py
import pytest

from sphdem import Box, Fluid, Scene, SceneError, Tank
from sphdem.build import build
from sphdem.case import apply_overrides, load_case
from sphdem.cli import format_summary, main

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DAMBREAK = os.path.join(ROOT, "cases", "dambreak_2d.py")
TINY = ["--set", "n_width=8", "--quiet"]


def sphdem(*args):
    """Run the CLI in-process: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["run", *args])
    return rc, out.getvalue(), err.getvalue()


def checkpoint_time(directory):
    with h5py.File(os.path.join(directory, "checkpoint.h5"), "r") as f:
        return float(f.attrs["time"]), int(f.attrs["step"])


@pytest.fixture(scope="module")
def first(tmp_path_factory):
    """A finished tiny dam break: T_end = 0.3, 2 frames (interval 0.15 in T)."""
    out = str(tmp_path_factory.mktemp("first"))
    result = sphdem(DAMBREAK, *TINY, "--set", "T_end=0.3", "--set", "frames=2", "--out", out)
    return out, result


@pytest.fixture(scope="module")
def continued(first, tmp_path_factory):
    """`first` continued to T_end = 0.6 into another folder, summary printed as JSON."""
    out = str(tmp_path_factory.mktemp("continued"))
    result = sphdem(DAMBREAK, "--quiet", "--restart", first[0], "--out", out,
                    "--set", "T_end=0.6", "--set", "frames=4", "--json")
    return out, result


# -- 4. the summary ---------------------------------------------------------------------
def test_run_prints_short_human_summary(first):
    out, (rc, stdout, stderr) = first
    assert rc == 0, stderr
    summary = json.load(open(os.path.join(out, "summary.json")))
    lines = stdout.splitlines()
    assert not stdout.lstrip().startswith("{")          # not the JSON dump
    assert len(lines) < 20
    assert lines[0] == f"sphdem: dambreak_2d completed at t = {summary['t_end']:.6g} s"
    assert f"  steps      {summary['n_steps']}" in lines
    assert any(line.startswith(f"  particles  {summary['n_particles']} "
                               f"({summary['n_fluid']} fluid, {summary['n_wall']} wall)")
               for line in lines)
    assert any(line.startswith(f"  output     {out} ") for line in lines)
    # every figure evaluate() added, and nothing of the build or timing tables
    figures = ["reference", "front_errors", "front_max_rel_error", "front_mean_rel_error",
               "front_speed", "front_T", "front_Z"]
    for key in figures:
        assert any(line.split() and line.split()[0] == key for line in lines), key
    front_T = [line for line in lines if line.split()[:1] == ["front_T"]][0]
    assert front_T.endswith(f"{len(summary['front_T'])} values (see summary.json)")
    for key in ("dt_limiters", "timings", "c0_criteria"):
        assert key not in stdout


def test_format_summary_values():
    summary = {"case": "c", "status": "completed", "t_end": 0.125, "n_particles": 10,
               "n_fluid": 6, "n_wall": 4, "n_steps": 7, "wall_seconds": 1.5, "threads": 1,
               "particle_steps_per_second": 2.5e6, "build": {"c0": 12.345, "c0_reason": "mach"},
               "err": 0.0123456, "curve": list(range(100)), "pair": {"a": 1, "b": None},
               "warnings": ["a warning"]}
    text = format_summary(summary, ["err", "curve", "pair"], "runs/x")
    assert text.splitlines() == [
        "sphdem: c completed at t = 0.125 s",
        "  particles  10 (6 fluid, 4 wall), c0 = 12.35 m/s (mach)",
        "  steps      7",
        "  wall time  1.5 s (2.5 M particle-steps/s, 1 thread)",
        "  figures of merit:",
        "    err    0.01235",
        "    curve  100 values (see summary.json)",
        "    pair   {a: 1, b: None}",
        "  warning: a warning",
        "  output     runs/x (summary.json: every figure; vtk/*.pvd for ParaView)"]


def test_json_flag_prints_the_whole_summary(continued):
    out, (rc, stdout, stderr) = continued
    assert rc == 0, stderr
    printed = json.loads(stdout)
    assert printed == json.load(open(os.path.join(out, "summary.json")))
    assert "build" in printed and "dt_limiters" in printed


# -- 2. restarts ------------------------------------------------------------------------
def test_restart_into_other_folder_writes_openable_pvd(first, continued):
    import pyvista as pv
    out, (rc, _, stderr) = continued
    assert rc == 0, stderr
    vtk = os.path.join(out, "vtk")
    for part in ("fluid", "walls"):
        entries = open(os.path.join(vtk, f"{part}.pvd")).read().split('file="')[1:]
        files = [e.split('"')[0] for e in entries]
        # frames 0-2 (T = 0, 0.15, 0.3) stay in the first folder, 3-4 are new
        assert len(files) == 5
        for name in files:
            assert os.path.isfile(os.path.join(vtk, name)), name
        assert os.path.samefile(os.path.join(vtk, files[0]),
                                os.path.join(first[0], "vtk", f"{part}_00000.vtp"))
    reader = pv.get_reader(os.path.join(vtk, "fluid.pvd"))
    assert len(reader.time_values) == 5
    t_last = checkpoint_time(out)[0]
    assert reader.time_values[-1] == pytest.approx(t_last, rel=1e-8)
    for t in reader.time_values:
        reader.set_active_time_value(t)
        (frame,) = reader.read()                 # one dataset per time step
        assert frame.n_points == 128              # 8 x 16 fluid particles in every frame


def test_restart_at_end_time_is_an_error(first):
    out, (rc0, _, _) = first
    assert rc0 == 0
    before = open(os.path.join(out, "summary.json")).read()
    t, _ = checkpoint_time(out)
    t_end = 0.3 * math.sqrt(0.05715 / (2 * 9.81))
    rc, stdout, stderr = sphdem(DAMBREAK, "--quiet", "--restart", out)
    assert rc == 2
    assert stderr.startswith(f"sphdem: error: --restart {out}: the checkpoint is at "
                             f"t = {t:.6g} s >= T_end = {t_end:.6g} s")
    at = 0.3 * t / t_end       # the checkpoint's time in T_end's units (t overshoots by < dt)
    assert at == pytest.approx(0.3, rel=0.01)
    assert f"--set T_end={2 * at:.3g} (the checkpoint is at T_end = {at:.6g})" in stderr
    assert "Traceback" not in stderr and stdout == ""
    assert open(os.path.join(out, "summary.json")).read() == before   # nothing rewritten


def test_restart_without_checkpoint(tmp_path):
    rc, _, stderr = sphdem(DAMBREAK, *TINY, "--restart", str(tmp_path))
    assert rc == 2
    assert stderr.startswith(f"sphdem: error: --restart {tmp_path}: there is no checkpoint.h5")
    assert "Traceback" not in stderr


def test_restart_from_unreadable_checkpoint(tmp_path):
    (tmp_path / "checkpoint.h5").write_text("not hdf5")
    rc, _, stderr = sphdem(DAMBREAK, *TINY, "--restart", str(tmp_path))
    assert rc == 2
    assert "is not a readable sphdem checkpoint" in stderr and "Traceback" not in stderr


def test_restart_from_another_case(first, tmp_path):
    shutil.copy(os.path.join(first[0], "checkpoint.h5"), tmp_path / "checkpoint.h5")
    with h5py.File(tmp_path / "checkpoint.h5", "r+") as f:
        book = json.loads(f.attrs["bookkeeping"])
        book["case"] = "poiseuille_2d"
        f.attrs["bookkeeping"] = json.dumps(book)
    rc, _, stderr = sphdem(DAMBREAK, *TINY, "--set", "T_end=0.6", "--restart", str(tmp_path))
    assert rc == 2
    assert ("its checkpoint was written by case 'poiseuille_2d', not 'dambreak_2d'"
            in stderr)
    assert "Traceback" not in stderr


def test_restart_with_other_particle_count(first, tmp_path):
    rc, _, stderr = sphdem(DAMBREAK, "--quiet", "--restart", first[0], "--out", str(tmp_path),
                           "--set", "n_width=10", "--set", "T_end=0.6")
    assert rc == 2
    assert stderr.startswith(f"sphdem: error: --restart {first[0]}: its checkpoint has ")
    assert "changed parameters: n_width (8 -> 10)" in stderr
    assert "Traceback" not in stderr


# -- 3. evaluate() failing --------------------------------------------------------------
BROKEN_CASE = f'''
from sphdem.case import load_case
_dambreak = load_case({DAMBREAK!r})
PARAMS, build = _dambreak.PARAMS, _dambreak.build


def evaluate(run):
    raise RuntimeError("reference table is missing")
'''


def test_evaluate_failure_keeps_summary(tmp_path):
    case = tmp_path / "broken_eval.py"
    case.write_text(BROKEN_CASE)
    out = str(tmp_path / "out")
    rc, stdout, stderr = sphdem(str(case), *TINY, "--set", "T_end=0.15", "--set", "frames=1",
                                "--out", out)
    assert rc == 4
    last = stderr.strip().splitlines()[-1]
    assert last.startswith("sphdem: error: the case's evaluate() raised RuntimeError: "
                           "reference table is missing after the run completed")
    assert "in evaluate" in stderr          # the case's traceback shows where to fix it
    summary = json.load(open(os.path.join(out, "summary.json")))
    assert summary["status"] == "evaluate_failed"
    assert summary["evaluate_error"] == "RuntimeError: reference table is missing"
    t, step = checkpoint_time(out)
    assert summary["n_steps"] == step > 0 and summary["t_end"] == t
    assert summary["n_particles"] == summary["n_fluid"] + summary["n_wall"] > 0
    assert stdout == ""


# -- 4. --set types ---------------------------------------------------------------------
@pytest.mark.parametrize("setting,message", [
    ("n_width=abc", "--set n_width=abc: expected an integer (default 40)"),
    ("L=wide", "--set L=wide: expected a float (default 0.05715)"),
])
def test_set_type_errors_are_grammatical(setting, message):
    spec = load_case(DAMBREAK).PARAMS
    with pytest.raises(SceneError) as err:
        apply_overrides(spec, [setting])
    assert str(err.value) == message


def test_set_boolean_error():
    with pytest.raises(SceneError) as err:
        apply_overrides({"flag": (True, "a switch")}, ["flag=maybe"])
    assert str(err.value) == "--set flag=maybe: expected a boolean (true or false; default True)"


# -- 5. walls and scene.domain ----------------------------------------------------------
def tank_scene(domain):
    s = Scene(dim=2, dp=0.05, fluid=Fluid())
    s.add_fluid(Box((0, 0, 0), (0.5, 0, 0.5)))
    s.add_wall(Tank((0, 0, 0), (1, 0, 1)), name="tank")
    s.domain = domain
    return s


def test_wall_outside_given_domain_is_an_error():
    # the tank's 3 layers reach 0.15 m behind its surface; a domain ending at the
    # surface leaves them outside (before: clamped into the edge cells)
    with pytest.raises(SceneError) as err:
        build(tank_scene(((0, 0, 0), (1, 0, 2))))
    msg = str(err.value)
    assert msg.startswith("wall 'tank' (Tank(lo=[0.0, 0.0, 0.0], hi=[1.0, 0.0, 1.0], "
                          "closed=False)): ")
    assert "3 layers (0.15 m) behind the surface" in msg
    assert "extend scene.domain" in msg and "scene.domain = None" in msg


def test_wall_inside_given_domain_builds():
    params, state, info = build(tank_scene(((-0.15, 0, -0.15), (1.15, 0, 2))))
    assert info["domain_lo"] == [-0.15, -0.15] and info["domain_hi"] == [1.15, 2.0]
    wall = state.arrays["pos"][state.arrays["kind"] != 0]
    assert wall.min() >= -0.15 and wall[:, 0].max() <= 1.15


def test_periodic_axis_takes_periodic_range():
    # the film case gives a domain and is periodic in x: its bed spans the periodic range
    film = load_case(os.path.join(ROOT, "cases", "film_2d.py"))
    p = apply_overrides(film.PARAMS, {})
    params, _, info = build(film.build(p))
    lx = p["n_length"] * p["depth"] / p["n_depth"]
    assert info["domain_lo"][0] == 0.0 and info["domain_hi"][0] == pytest.approx(lx, rel=1e-12)
