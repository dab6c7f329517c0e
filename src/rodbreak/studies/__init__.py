"""Studies over many runs: parameter sweeps (sweep), bench calibration (calibrate), fits and
scaling laws (analysis) and the paper's figures (reproduce)."""
