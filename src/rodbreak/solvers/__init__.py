"""The solvers: the one time-integration driver (driver), the compiled loop written once
(loop_template, built per rod model and criteria table by compiled), plain dynamics, statics
(Newton on the discrete energy, loading paths, snaps) and the fracture cascade."""
