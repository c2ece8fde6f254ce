"""Weakly compressible SPH fluid: equation of state, the fused pair-interaction pass
(continuity, momentum, viscosity, density diffusion, shifting gradients) and shifting."""
