"""sphdem: weakly compressible SPH for viscous debris flows (fluid core).

Public API: Scene and Fluid to declare a case, the shapes of sphdem.geometry, and
Simulation to run it (or the `sphdem run` command)."""
from .geometry import Box, Cylinder, Mesh, Plane, SceneError, Sphere, Tank
from .scene import Fluid, Scene

__all__ = ["Scene", "Fluid", "Box", "Tank", "Plane", "Sphere", "Cylinder", "Mesh", "SceneError"]
__version__ = "0.1.0"
