"""2D dam break with the settings of DualSPHysics's own 2D dam-break example, for speed
comparisons on the same case (benchmarks/throughput.py, case `dsph_dambreak_2d`): tank
4 m x 3 m, water column 1 m x 2 m, dp = 0.01 m, coefh = 1 (h = sqrt(2) dp), one DBC wall
layer, artificial viscosity alpha = 0.02 (no laminar term), c0 = 88.37 m/s, Fourtakas
density diffusion delta = 0.1, CFL 0.2; 20,000 fluid + 1,002 wall particles (DualSPHysics
lays 1,001: it shares the corner points).

Reference: the same front against Martin & Moyce (1952) as cases/dambreak_2d.py, in units
of the column width L = 1 m (aspect 2): `front_errors`, `front_speed`.
"""
from sphdem import Box, Fluid, Scene, Tank

PARAMS = {
    "dp": (0.01, "particle spacing (m)"),
    "c0": (88.37, "sound speed (m/s), DualSPHysics's coefsound = 20"),
    "alpha": (0.02, "artificial viscosity coefficient"),
    "integrator": ("symplectic", "time integration scheme: symplectic or verlet"),
    "t_end": (1.0, "end time (s)"),
    "frames": (10, "number of output frames"),
}
CASE_L = 1.0     # column width (m)


def build(p):
    s = Scene(dim=2, dp=p["dp"], coefh=1.0, gravity=(0, 0, -9.81),
              fluid=Fluid(rho0=1000.0, nu=0.0, c0=p["c0"]))
    s.add_fluid(Box((0, 0, 0), (CASE_L, 0, 2 * CASE_L)))
    s.add_wall(Tank((0, 0, 0), (4.0, 0, 3.0)), name="tank", model="dbc", layers=1)
    s.viscosity = "artificial"
    s.artificial_alpha = p["alpha"]
    s.diffusion = "fourtakas"
    s.delta_phi = 0.1
    s.shifting = "none"
    s.cfl = 0.2
    s.integrator = p["integrator"]
    s.t_end = p["t_end"]
    s.output_interval = s.t_end / p["frames"]
    s.probe_interval = 0.01
    s.add_front_tracker("front", axis="x")
    return s


def evaluate(run):
    import importlib.util
    import os
    here = os.path.dirname(os.path.abspath(__file__))
    spec = importlib.util.spec_from_file_location("dambreak_2d", os.path.join(here, "dambreak_2d.py"))
    dam = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(dam)

    class View:   # the dam-break evaluation in this case's units
        probes = run.probes
        case_params = {"L": CASE_L, "g": 9.81, "Z_compare": 3.0}
    out = dam.evaluate(View)
    return {k: out[k] for k in ("reference", "front_errors", "front_max_rel_error",
                                "front_mean_rel_error", "front_speed")}
