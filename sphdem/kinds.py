"""Particle kinds stored in the `kind` array (what a particle is, not which model runs)."""
FLUID = 0
WALL_DBC = 1     # wall particle whose density follows the continuity equation (Crespo et al. 2007)
WALL_MDBC = 2    # wall particle whose density and velocity come from its ghost node (English et al. 2022)

NAMES = {FLUID: "fluid", WALL_DBC: "wall_dbc", WALL_MDBC: "wall_mdbc"}
