"""Wall boundary models: DBC (Crespo et al. 2007) and mDBC (English et al. 2022)."""
