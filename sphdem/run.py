"""Running a scene: build it, step it to t_end, write frames, checkpoints and probes on
schedule, and summarise. A run that goes unstable writes its diagnosis into
summary.json and raises SimulationUnstable; no frame after the last good one is written.

The summary of every run holds n_particles, n_steps, t_end, wall_seconds and
particle_steps_per_second (particles x steps / seconds of stepping, the first step, which
includes JIT compilation or cache loading, excluded), so any run is also a measurement.
If the case's evaluate() raises, the summary is still written (status 'evaluate_failed',
evaluate_error) and EvaluateFailed is raised from the case's exception. The summary's
`warnings` (human-readable strings: the build's, e.g. too coarse a fluid, and fluid faster
than 0.25 c0) and `mach` (stepper.mach) say what a completed run's figures can be trusted
for; an unstable run still writes its probe samples up to the failure.

Every frame also refreshes frames.xdmf, the index through which ParaView opens the HDF5
frames as one time series. With grains, every probe sample appends their state to
grains.h5 and every frame writes grains.csv and their surfaces (vtk/grains.pvd);
summary.json lists their final state (output/grains.py).
"""
import math
import os
import shutil
import time
import traceback
from collections import Counter

import numpy as np

from .build import build
from .fluid.eos import tait_pressure
from .geometry import SceneError
from .kinds import FLUID
from .output import write_json
from .output.hdf5 import read_checkpoint, write_checkpoint, write_frame
from .output.grains import GrainRecorder, GrainSurfaces
from .output.probes import ProbeSet
from .output.vtk import to_xyz, write_pvd, write_vtp
from .output.xdmf import entries_from_frames, write_xdmf
from .stepper import MACH_WARN, SimulationUnstable, Stepper

# scheme settings a checkpoint records, so a run resumed under another one says so: the
# value of checkpoints written before the setting existed, and what the change does
RESTART_SCHEMES = {
    "mdbc_refit": ("stage", "the two agree to ~1e-5, tests/test_mdbc_refit.py"),
    "grain_pressure": ("fluid_pairs", "the pressure across gaps under 2h between solids "
                                      "changes, tests/test_grain_gaps.py"),
    "grain_lubrication": ("none", "the squeeze force across gaps under the cutoff changes, "
                                  "tests/test_lubrication.py"),
}


class EvaluateFailed(RuntimeError):
    """The case's evaluate() raised after a completed run; summary.json was written."""


def read_restart(directory):
    """read_checkpoint(directory/checkpoint.h5), its failures as SceneError naming the fix."""
    path = os.path.join(directory, "checkpoint.h5")
    try:
        return read_checkpoint(path)
    except FileNotFoundError:
        raise SceneError(f"--restart {directory}: there is no checkpoint.h5 in it; point "
                         f"--restart at the output folder (--out) of an earlier run that "
                         f"wrote at least one frame") from None
    except (OSError, ValueError, KeyError) as exc:
        raise SceneError(f"--restart {directory}: {path} is not a readable sphdem checkpoint "
                         f"({exc}); point --restart at the output folder of an earlier "
                         f"sphdem run, or run the case afresh without --restart") from None


def check_restart_case(directory, book, case_name):
    if book.get("case") != case_name:
        raise SceneError(f"--restart {directory}: its checkpoint was written by case "
                         f"'{book.get('case')}', not '{case_name}'; restart it with that "
                         f"case's file, or run this case without --restart")


def end_time_key(params_spec):
    """The case parameter that sets the end time: the first whose doc starts 'end time'."""
    for key, spec in params_spec.items():
        if isinstance(spec, tuple) and len(spec) > 1 and str(spec[1]).startswith("end time"):
            return key
    return None


class Run:
    """What evaluate(run) sees: the scene, its build info, the final state and probes."""

    def __init__(self, sim):
        self.scene = sim.scene
        self.info = sim.info
        self.params = sim.params
        self.state = sim.stepper.state
        self.stepper = sim.stepper
        self.probes = sim.probes.arrays()
        self.case_params = sim.case_params
        # {grain name: {'time': (n,), 'centre', 'quat', 'vel', 'omega', 'force',
        # 'torque': (n, 3 or 4)}}, sampled with the probes
        self.grains = sim.grains.by_name() if sim.grains is not None else {}

    def fluid(self, name):
        a = self.state.arrays
        return a[name][a["kind"] == FLUID]


# Below this many particles a second thread costs more in start-up per pass than it
# saves (measured on the 2-core CI machines: 0.42 vs 0.30 M particle-steps/s at 4.4k).
SERIAL_BELOW = 20000


def choose_threads(n_particles, requested=None):
    import numba
    if requested:
        return int(requested)
    return 1 if n_particles < SERIAL_BELOW else numba.config.NUMBA_NUM_THREADS


class Simulation:
    def __init__(self, scene, out=None, case_name="scene", case_params=None, evaluate=None,
                 progress=True, write_vtk=True, checkpoint=True, threads=None, end_time_key=None):
        self.scene = scene
        self.end_time_key = end_time_key  # named in the message of a restart with nothing to run
        self.out = out
        self.case_name = case_name
        self.case_params = dict(case_params or {})
        self.evaluate = evaluate
        self.progress = progress
        self.write_vtk = write_vtk and out is not None
        self.checkpoint = checkpoint and out is not None
        self.params, state, self.info = build(scene)
        self.stepper = Stepper(self.params, state)
        self.probes = ProbeSet(scene, self.stepper)
        self.grains = self.grain_surfaces = None
        if scene.grains:
            self._init_grains()
        self.frame = 0
        self.pvd = {"fluid": [], "walls": []}
        if scene.grains:
            self.pvd["grains"] = []
        self.xdmf = []   # (time, frame file relative to out) for frames.xdmf
        self.limiters = Counter()
        self.summary = {}
        self.figures_of_merit = []   # the keys evaluate() added to the summary
        self.threads = choose_threads(self.stepper.state.n, threads)

    def _init_grains(self):
        sc = self.scene
        rows = len(sc.walls) + np.arange(len(sc.grains))
        names = [g.name for g in sc.grains]
        path = os.path.join(self.out, "grains.h5") if self.out else None
        self.grains = GrainRecorder(self.stepper, rows, names, path, sc.dim)
        shapes, coms = [], []
        for g in sc.grains:
            shape = g.shape.bind(sc.dim)
            shapes.append(shape)
            coms.append(shape.mass_properties(g.density or sc.fluid.rho0)[1])
        self.grain_surfaces = GrainSurfaces(shapes, coms, rows, sc.dim) if self.out else None
        self.grain_described = {g.name: (s.describe(), g.motion) for g, s in zip(sc.grains, shapes)}

    def _sample(self):
        self.probes.sample()
        if self.grains is not None:
            self.grains.sample()

    # -- output -------------------------------------------------------------------
    def _fields(self, mask, press):
        a = self.stepper.state.arrays
        p = self.params
        return {"velocity": to_xyz(a["vel"][mask], p.dim), "pressure": press[mask],
                "density": a["rho"][mask], "kind": a["kind"][mask].astype(np.int32),
                "id": a["pid"][mask]}

    def write_frame(self):
        if self.out is None:
            return
        st = self.stepper.state
        a = st.arrays
        frames = os.path.join(self.out, "frames")
        os.makedirs(frames, exist_ok=True)
        fluid = a["kind"] == FLUID
        press = tait_pressure(a["rho"], self.params.rho0, self.params.tait_b, self.params.gamma)
        if self.write_vtk:
            vtk_dir = os.path.join(self.out, "vtk")
            os.makedirs(vtk_dir, exist_ok=True)
            for part, mask in (("fluid", fluid), ("walls", ~fluid)):
                if not mask.any():
                    continue
                name = f"{part}_{self.frame:05d}.vtp"
                fields = self._fields(mask, press)
                if part == "walls":
                    fields["wall_id"] = a["wall_id"][mask]
                    fields["normal"] = to_xyz(a["normal"][mask], self.params.dim)
                write_vtp(os.path.join(vtk_dir, name), to_xyz(a["pos"][mask], self.params.dim),
                          fields)
                self.pvd[part].append((st.time, name))
                write_pvd(os.path.join(vtk_dir, f"{part}.pvd"), self.pvd[part])
            if self.grain_surfaces is not None:
                name = f"grains_{self.frame:05d}.vtp"
                self.grain_surfaces.write(os.path.join(vtk_dir, name), st.bodies)
                self.pvd["grains"].append((st.time, name))
                write_pvd(os.path.join(vtk_dir, "grains.pvd"), self.pvd["grains"])
        p = self.params
        name = os.path.join("frames", f"frame_{self.frame:05d}.h5")
        layout = write_frame(os.path.join(self.out, name), st.time, st.step,
                             {"pos": a["pos"], "vel": a["vel"], "rho": a["rho"],
                              "pressure": press, "kind": a["kind"], "id": a["pid"],
                              "wall_id": a["wall_id"]},
                             {"dim": p.dim, "dp": p.dp, "h": p.h, "c0": p.c0, "rho0": p.rho0})
        self.xdmf.append((st.time, name))
        write_xdmf(os.path.join(self.out, "frames.xdmf"), self.xdmf, layout)
        self.probes.write(os.path.join(self.out, "probes"))
        if self.grains is not None:
            self.grains.write_csv(os.path.join(self.out, "grains.csv"), self.grain_described)
        self.frame += 1
        if self.checkpoint:
            write_checkpoint(os.path.join(self.out, "checkpoint.h5"), st, self._bookkeeping(),
                             self.stepper.carried())

    def _bookkeeping(self):
        return {"case": self.case_name, "case_params": self.case_params, "frame": self.frame,
                "pvd": self.pvd, "xdmf": self.xdmf, "mach": dict(self.stepper.mach),
                "limiters": dict(self.limiters),
                "probes": {k: v["rows"] for k, v in self.probes.series.items()},
                "next_probe": self.next_probe, "next_frame": self.next_frame,
                "n_particles": self.stepper.state.n,
                "lubrication_cutoffs": self._lubrication_cutoffs(),
                **{key: getattr(self.params, key) for key in RESTART_SCHEMES}}

    def _lubrication_cutoffs(self):
        """[pair, wall] cutoff (m) of the squeeze correction, None without it."""
        lub = self.info.get("contact", {}).get("lubrication")
        return None if lub is None else [lub["cutoff"], lub["wall_cutoff"]]

    def _restore(self, directory):
        arrays, t, step, book, bodies, carried = read_restart(directory)
        check_restart_case(directory, book, self.case_name)
        for key, (before, what) in RESTART_SCHEMES.items():
            written = book.get(key, before)
            now = getattr(self.params, key)
            if written != now:
                self.info.setdefault("warnings", []).append(
                    f"resumed with {key}={now!r} from a checkpoint written with "
                    f"{written!r}: the run changes scheme at t = {t:.6g} s ({what}); set "
                    f"scene.{key} = {written!r} to continue as it started")
        # checkpoints written before the cutoffs were recorded (2026-12-25) say nothing
        written, now = book.get("lubrication_cutoffs"), self._lubrication_cutoffs()
        if written is not None and now is not None and not np.allclose(written, now,
                                                                       rtol=1e-12, atol=0):
            self.info.setdefault("warnings", []).append(
                f"resumed with the squeeze cutoffs (grain, wall) = {now[0]:.4g}, {now[1]:.4g} m "
                f"from a checkpoint written with {written[0]:.4g}, {written[1]:.4g} m: the "
                f"films act over other gaps from t = {t:.6g} s; set scene.lubrication_cutoff "
                f"= {{'grain': {written[0]!r}, 'wall': {written[1]!r}}} to continue as it "
                f"started")
        st = self.stepper.state
        if arrays["pos"].shape != st.arrays["pos"].shape:
            old = book.get("case_params", {})
            changed = [f"{k} ({old[k]!r} -> {v!r})" for k, v in self.case_params.items()
                       if k in old and old[k] != v]
            raise SceneError(f"--restart {directory}: its checkpoint has {arrays['pos'].shape[0]} "
                             f"particles in {arrays['pos'].shape[1]}D; this scene builds {st.n} "
                             f"in {st.dim}D (changed parameters: {', '.join(changed) or 'none'}); "
                             f"restart with the checkpoint's geometry and resolution: --set "
                             f"only the end time or output parameters (a checkpoint written "
                             f"before disks and spheres had layered boundary particles, "
                             f"2026-12-15, needs scene.grain_layout = 'lattice')")
        t_end = self.scene.t_end
        if t >= t_end * (1 - 1e-12):  # the loop's own end test: nothing would be stepped
            key = self.end_time_key
            value = self.case_params.get(key) if key else None
            if isinstance(value, (int, float)) and not isinstance(value, bool) and t_end > 0:
                # the cases' t_end is proportional to their end-time parameter
                at = value * t / t_end
                how = f"e.g. --set {key}={2 * at:.3g} (the checkpoint is at {key} = {at:.6g})"
            elif key:
                how = f"--set {key}=<a later end time>"
            else:
                how = "scene.t_end"
            raise SceneError(f"--restart {directory}: the checkpoint is at t = {t:.6g} s >= "
                             f"T_end = {t_end:.6g} s, the end time of this run, so nothing is "
                             f"left to run; to continue, raise the end time past the "
                             f"checkpoint: {how}")
        # arrays this scene does not make (e.g. mdbc_fit with DBC walls) are kept as read
        st.arrays = {k: np.ascontiguousarray(v.astype(st.arrays[k].dtype if k in st.arrays
                                                      else v.dtype))
                     for k, v in arrays.items()}
        st.bodies = {k: np.ascontiguousarray(v.astype(st.bodies[k].dtype)) for k, v in bodies.items()}
        st.time, st.step = t, step
        self.stepper.restore_carried(carried)
        self.frame = book["frame"]
        self.pvd = {k: [tuple(e) for e in v] for k, v in book["pvd"].items()}
        # a checkpoint older than frames.xdmf: index the frames its folder holds
        xdmf = book.get("xdmf")
        self.xdmf = ([tuple(e) for e in xdmf] if xdmf is not None
                     else entries_from_frames(directory, book["frame"]))
        if self.out is not None:
            # entries are relative to the .pvd's folder: re-point the earlier frames, which
            # stay in the restart folder, from the folder this run writes its .pvd to
            src, dst = os.path.join(directory, "vtk"), os.path.join(self.out, "vtk")
            if os.path.abspath(src) != os.path.abspath(dst):
                self.pvd = {part: [(frame_time, os.path.relpath(os.path.join(src, name), dst))
                                   for frame_time, name in entries]
                            for part, entries in self.pvd.items()}
            if os.path.abspath(directory) != os.path.abspath(self.out):
                self.xdmf = [(frame_time, os.path.relpath(os.path.join(directory, name),
                                                          self.out))
                             for frame_time, name in self.xdmf]
        # the Mach record (and its run of consecutive steps, which can stop the run)
        # continues as in the uninterrupted run
        self.stepper.mach.update(book.get("mach", {}))
        self.limiters = Counter(book["limiters"])
        for k, rows in book["probes"].items():
            if k in self.probes.series:
                self.probes.series[k]["rows"] = rows
        self.next_probe, self.next_frame = book["next_probe"], book["next_frame"]
        if self.grains is not None and self.grains.path is not None:
            earlier = os.path.join(directory, "grains.h5")
            if (os.path.abspath(earlier) != os.path.abspath(self.grains.path)
                    and os.path.exists(earlier)):
                shutil.copyfile(earlier, self.grains.path)   # the series continues here
            self.grains.truncate(t)

    # -- the loop -------------------------------------------------------------------
    def run(self, restart=None):
        import numba
        numba.set_num_threads(self.threads)
        sc = self.scene
        st = self.stepper.state
        probe_dt = sc.probe_interval or sc.output_interval / 10.0
        self.next_probe, self.next_frame = 0.0, 0.0
        if self.out:
            os.makedirs(self.out, exist_ok=True)
        if restart:
            self._restore(restart)
            self.stepper.state_replaced()
        elif self.grains is not None and self.grains.path and os.path.exists(self.grains.path):
            os.remove(self.grains.path)   # an earlier run's series in this folder
        # rates at the start for frame 0 and the probes; the first step reuses them
        self.stepper.sort()
        self.stepper.rates(st.time)
        if not restart:
            self._sample()
            self.next_probe = probe_dt
            self.next_frame = sc.output_interval
            self.write_frame()
        bar = self._bar(st.time)
        start = time.perf_counter()
        first_step = None
        steps0 = st.step
        status, diagnosis, error = "completed", None, None
        try:
            while st.time < sc.t_end * (1 - 1e-12):
                s0 = time.perf_counter()
                self.stepper.step()
                if first_step is None:
                    first_step = time.perf_counter() - s0
                    rate_from = (time.perf_counter(), st.step)
                    if bar is not None:
                        # the first step is JIT compilation (or cache loading): keep it
                        # out of the bar's clock, or its ETA would read hours
                        bar.unpause()
                        bar.set_postfix_str(self._postfix(rate_from), refresh=False)
                self.limiters[self.stepper.limiter] += 1
                if st.time >= self.next_probe:
                    self._sample()
                    self.next_probe = probe_dt * (math.floor(st.time / probe_dt + 1e-9) + 1)
                if st.time >= self.next_frame or st.time >= sc.t_end * (1 - 1e-12):
                    # schedule first: the checkpoint written with the frame must hold it
                    self.next_frame = sc.output_interval * (
                        math.floor(st.time / sc.output_interval + 1e-9) + 1)
                    self.write_frame()
                if bar is not None:
                    if st.step % 20 == 0:
                        bar.set_postfix_str(self._postfix(rate_from), refresh=False)
                    _advance(bar, st.time)
        except SimulationUnstable as exc:
            status, diagnosis, error = "unstable", exc.diagnosis, exc
            diagnosis["message"] = str(exc)
            diagnosis["last_good_frame"] = self.frame - 1
            if self.out:
                # the samples since the last frame show the run up to the failure
                self.probes.write(os.path.join(self.out, "probes"))
        finally:
            if bar is not None:
                if first_step is not None:
                    bar.set_postfix_str(self._postfix(rate_from), refresh=False)
                bar.close()
        wall = time.perf_counter() - start
        nsteps = st.step - steps0
        timed = wall - (first_step or 0.0)
        self.summary = {
            "case": self.case_name, "status": status, "params": self.case_params,
            "n_particles": st.n, "n_fluid": self.info["n_fluid"], "n_wall": self.info["n_wall"],
            "n_steps": st.step, "t_end": st.time, "wall_seconds": wall, "threads": self.threads,
            "first_step_seconds": first_step,
            "particle_steps_per_second": st.n * (nsteps - 1) / timed if nsteps > 1 and timed > 0 else None,
            "timings": dict(self.stepper.timings), "dt_limiters": dict(self.limiters),
            "integrator": self.params.integrator, "mdbc_refit": self.params.mdbc_refit,
            "force_evaluations": self.stepper.force_evaluations,
            "build": self.info, "frames": self.frame,
            "mach": {k: v for k, v in self.stepper.mach.items() if k != "consecutive"},
            "warnings": list(self.info.get("warnings", [])) + self._mach_warnings(),
        }
        self.summary["dt_criteria_last"] = {k: float(v) for k, v in
                                            self.stepper.dt_criteria.items()}
        contacts = self.stepper.bodies.contacts
        if contacts is not None:
            self.summary["contacts"] = dict(self.info["contact"], substeps=contacts.substeps,
                                            list_rebuilds=contacts.n_builds)
        if self.grains is not None:
            self.summary["grains"] = self.grains.final_state()
        evaluate_error = None
        if diagnosis is not None:
            self.summary["diagnosis"] = diagnosis
        elif self.evaluate is not None:
            try:
                figures = dict(self.evaluate(Run(self)))
            except Exception as exc:  # keep the run's own results: write them, then raise
                evaluate_error = exc
                self.summary["status"] = "evaluate_failed"
                self.summary["evaluate_error"] = f"{type(exc).__name__}: {exc}"
                self.summary["evaluate_traceback"] = traceback.format_exc()
            else:
                self.summary.update(figures)
                self.figures_of_merit = list(figures)
        path = os.path.join(self.out, "summary.json") if self.out else None
        if path:
            write_json(path, self.summary)
        if error is not None:
            raise error
        if evaluate_error is not None:
            where = f"; its summary (status evaluate_failed) is in {path}" if path else ""
            raise EvaluateFailed(
                f"the case's evaluate() raised {type(evaluate_error).__name__}: {evaluate_error} "
                f"after the run completed (t = {st.time:.6g} s, {st.step} steps){where}; fix "
                f"evaluate() in the case file") from evaluate_error
        return self.summary

    def _mach_warnings(self):
        m = self.stepper.mach
        if not m["steps_over"]:
            return []
        return [f"{m['steps_over']} steps had fluid faster than {MACH_WARN:g} c0 "
                f"({MACH_WARN * self.params.c0:.4g} m/s), at most {m['max_particles_over']} "
                f"particles, max Mach {m['max_mach']:.2f}, first at t = {m['first_time']:.6g} s: "
                f"a splash or jet; results there are weakly compressible only approximately "
                f"(raise fluid.c0 where that flow matters)"]

    def _postfix(self, rate_from):
        """Steps/s since rate_from = (perf_counter, step) after the first (JIT) step, dt
        and its limiter, and fluid faster than MACH_WARN c0 if any step had some."""
        st = self.stepper.state
        el = time.perf_counter() - rate_from[0]
        text = f"steps/s {(st.step - rate_from[1]) / el:.0f} " if st.step > rate_from[1] else ""
        text += f"dt {self.stepper.last_dt:.2e} ({self.stepper.limiter})"
        m = self.stepper.mach
        if m["steps_over"] > 0:
            text += f" Mach>{MACH_WARN:g}: {m['max_particles_over']} particles"
        return text

    def _bar(self, t0):
        if not self.progress:
            return None
        from tqdm import tqdm
        bar = tqdm(total=self.scene.t_end, initial=min(t0, self.scene.t_end), unit="s(sim)",
                   desc=self.case_name,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| t={n:.4g}/{total:.4g} s "
                              "[{elapsed}<{remaining}] {postfix}")
        bar.set_postfix_str("first step: compiling or loading the JIT cache")
        return bar


def _advance(bar, t):
    """Move the bar to simulated time t, never past its total (tqdm warns when n > total,
    which a sum of time steps overshooting t_end by rounding would give)."""
    done = min(t, bar.total)
    if done >= bar.total:
        bar.n = bar.total
        bar.refresh()
    else:
        bar.update(done - bar.n)


def run_case(module, sets=None, out=None, restart=None, progress=True, base_params=None,
             threads=None):
    """Load-and-run helper shared by the CLI, tests and validation scripts."""
    from .case import apply_overrides
    case_name = getattr(module, "CASE_NAME", "case")
    if restart and base_params is None:
        book = read_restart(restart)[3]
        check_restart_case(restart, book, case_name)  # before its params meet build()
        base_params = book["case_params"]
    params = apply_overrides(module.PARAMS, sets or [], base=base_params)
    scene = module.build(params)
    sim = Simulation(scene, out=out, case_name=case_name,
                     case_params=params, evaluate=getattr(module, "evaluate", None),
                     progress=progress, threads=threads, end_time_key=end_time_key(module.PARAMS))
    return sim.run(restart=restart), sim
