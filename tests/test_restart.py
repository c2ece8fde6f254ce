"""A run restarted from its checkpoint reproduces the uninterrupted run bit for bit."""
import json
import os

import h5py
import numpy as np


def test_restart_reproduces(case, run_case, tmp_path):
    db = case("dambreak_2d")
    base = {"n_width": 12, "frames": 4, "T_end": 1.2}
    full_dir, part_dir = str(tmp_path / "full"), str(tmp_path / "part")
    _, full = run_case(db, base, out=full_dir)
    _, part = run_case(db, dict(base, T_end=0.6, frames=2), out=part_dir)
    assert part.stepper.state.time < full.stepper.state.time
    _, resumed = run_case(db, {"T_end": 1.2, "frames": 4}, out=part_dir, restart=part_dir)
    a, b = full.stepper.state, resumed.stepper.state
    assert a.step == b.step and a.time == b.time
    for name in ("pos", "vel", "rho"):
        assert np.array_equal(a.by_pid(name), b.by_pid(name)), name
    # the probe series and the frame files continue seamlessly
    fa = np.loadtxt(os.path.join(full_dir, "probes", "front.csv"), delimiter=",", skiprows=1)
    fb = np.loadtxt(os.path.join(part_dir, "probes", "front.csv"), delimiter=",", skiprows=1)
    assert np.array_equal(fa, fb)
    assert sorted(os.listdir(os.path.join(full_dir, "frames"))) == \
        sorted(os.listdir(os.path.join(part_dir, "frames")))
    with h5py.File(os.path.join(part_dir, "frames", "frame_00004.h5")) as f:
        assert f.attrs["time"] == a.time
    summary = json.load(open(os.path.join(part_dir, "summary.json")))
    assert summary["n_steps"] == a.step


def test_outputs_readable(case, run_case, tmp_path):
    """The .pvd series lists every frame and each .vtp opens with its fields."""
    import pyvista as pv
    out = str(tmp_path / "o")
    run_case(case("dambreak_2d"), {"n_width": 10, "frames": 3, "T_end": 0.5}, out=out)
    series = pv.get_reader(os.path.join(out, "vtk", "fluid.pvd"))
    assert len(series.time_values) == 4
    mesh = pv.read(os.path.join(out, "vtk", "fluid_00003.vtp"))
    for field in ("velocity", "pressure", "density", "kind", "id"):
        assert field in mesh.point_data
    assert np.all(np.isfinite(mesh.point_data["pressure"]))
    assert mesh.points[:, 1].max() == 0.0     # 2D lives in the x-z plane
    walls = pv.read(os.path.join(out, "vtk", "walls_00000.vtp"))
    assert "normal" in walls.point_data


def test_restart_after_the_case_gained_a_parameter(case, run_case, tmp_path):
    """A checkpoint written before the case gained a parameter restarts with that
    parameter's default (build sees it) and continues as the uninterrupted run."""
    import types
    db = case("dambreak_2d")
    base = {"n_width": 12, "frames": 2, "T_end": 0.6}
    full_dir, part_dir = str(tmp_path / "full"), str(tmp_path / "part")
    _, full = run_case(db, base, out=full_dir)
    run_case(db, dict(base, T_end=0.3, frames=1), out=part_dir)
    seen = []
    gained = types.ModuleType("dambreak_gained")
    gained.__dict__.update({k: v for k, v in vars(db).items() if not k.startswith("__")})
    gained.PARAMS = dict(db.PARAMS, new_option=("former", "a parameter added later"))
    gained.build = lambda p: seen.append(p["new_option"]) or db.build(p)
    _, resumed = run_case(gained, {"T_end": 0.6, "frames": 2}, out=part_dir, restart=part_dir)
    assert seen == ["former"]
    assert np.array_equal(full.stepper.state.by_pid("pos"), resumed.stepper.state.by_pid("pos"))


def test_restart_with_grains_on_two_threads(tmp_path):
    """Free grains in a stirred fluid on two threads: the pair pass's chunks are weighted
    by the previous pass's work and the grains' forces are summed per chunk, so the
    checkpoint carries those weights (`pair_work`): the resumed run's first pass adds the
    grains' forces in the same order as the uninterrupted run's (bit for bit; with
    uniform weights they differed by ~1e-15 relative), and the run ends in its state."""
    from sphdem.bodies import shapes
    from sphdem.run import Simulation
    from test_grains import _stirred_box

    def sim(name, t_end):
        s = _stirred_box()
        # in the middle of the items, so its pairs fall in both chunks
        s.add_grain(shapes.Disk(0.03), density=1200.0, position=(0.15, 0, 0.16), name="mid")
        s.t_end, s.output_interval = t_end, 0.005
        return Simulation(s, out=str(tmp_path / name), progress=False, write_vtk=False,
                          threads=2)

    full, half = sim("full", 0.02), sim("half", 0.01)
    full.run()
    half.run()
    # the pass the uninterrupted run makes next, and the resumed run's first
    resumed = sim("resumed", 0.02)
    os.makedirs(resumed.out)
    resumed._restore(str(tmp_path / "half"))
    resumed.stepper.state_replaced()
    for s in (half.stepper, resumed.stepper):
        s.sort()
        s.rates(s.state.time)
    for k in ("force", "torque"):
        assert np.array_equal(half.stepper.state.bodies[k], resumed.stepper.state.bodies[k]), k
    rest = sim("rest", 0.02)
    rest.run(restart=str(tmp_path / "half"))
    a, b = full.stepper.state, rest.stepper.state
    assert a.step == b.step
    for name in ("pos", "vel", "rho"):
        assert np.array_equal(a.by_pid(name), b.by_pid(name)), name
    for k in ("centre", "vel", "omega", "force", "torque"):
        assert np.array_equal(a.bodies[k], b.bodies[k]), k
