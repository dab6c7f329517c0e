"""Quasi-static loading: equilibria of the discrete rod at end distance D and twist Tw, loading paths.

The ends are held as in the experiments, (Hinged("start", twist_angle=0), Hinged("end",
twist_angle=Tw)): end vertices fixed at (0, 0, 0) and (D, 0, 0), the neighbour vertices' z fixed
(end tangents pivot in the x-y plane about z), rotary-stage twist springs on the end edges. An
equilibrium is a zero of exactly the force and torque of kernels.internal_forces (stretch with the
real EA, bend, twist with reference twist, stages), so a dynamics run started from it stays at rest.

Solver: Newton's method with the analytic Hessian of hessian.py (the Jacobian of that force), the
constrained DOFs eliminated, banded LU solves. Full Newton steps run under a watchdog (the energy
may rise for up to WATCHDOG steps, since a long linearised step stretches the stiff edges, but must
then fall below the start); where that fails, monotone Levenberg-Marquardt steps
(H + shift diag|H|) p = -g with an Armijo test on the energy. Frames are time-parallel transported
after every update, before the new state is evaluated. A converged state whose symmetric Hessian is
not positive definite (a saddle, e.g. the straight compressed rod) is left along its softest mode
and solved again. Start: the closed-form elastica at D with a uniform twist density Tw / L, or a
given shape scaled in x to D (a straight one is replaced by the elastica bulge, the imperfection
that leaves the straight state). Twisted shapes leave the plane; nothing assumes planarity.

Residuals are reported dimensionless: max(|force| L^2 / EI, |torque| L / EI) over the free DOFs.

Convergence at the float64 floor. The vertices are absolute coordinates, known to eps |x| ~ eps L
only, and the forces difference them over an edge h = L / N: through the stiff stretch term (the
real EA) that is a force noise of eps N EA L^2 / EI (roundoff_residual, 5e-9 for spaghetti at 50
elements, 2e-7 at 2000), through the fourth-difference bending stencil one of about eps N^3,
which overtakes it at N ~ 700 (4e-6 at 2000: the old solver, which only knew the first, bounced
at that floor for max_iter iterations). A solve therefore converges where the residual is below
tol (raised to ROUNDOFF_MARGIN roundoff_residual), or, failing that, where it is below the floor
of the force sum at the state itself, sum_c |H_rc| eps |q_c| (_roundoff_floor: the force change
when every DOF moves by its rounding) and the Newton correction there is at most STEP_TOL (1e-10
L, 1e-10 rad): the residual left is then the rounding of the coordinates, not a lack of
convergence. For spaghetti at D = 12 to 18 cm and Tw = 0 to 300 deg this takes 2 to 9 Newton
iterations from the elastica start at 400 to 2000 elements (3 to 17 at 50) and 2 to 5 per step
from a loading path's predictor at 50 to 2000 elements (loading_path); about 5 ms per iteration
at 2000 elements.

Loss of stability. Along a loading path a twisted rod can lose its branch (the softest eigenvalue
of the Hessian goes through zero; spaghetti at 355 deg and 50 elements near D = 16.9 cm). The
path then follows the rod as a slow experiment would: from the unstable continuation of the
branch (or where Newton got to), kicked along the unstable mode, damped dynamics until the
kinetic energy has decayed, then Newton (_snap; dynamics.simulate up to SNAP_EXPLICIT_ELEMENTS
elements, the same equations integrated implicitly beyond, where the explicit step ~ h^2 would
make a snap take hours). The path goes on along the branch it snapped to.

Modules: problem (the energy at fixed D and Tw, DOFs, checks), newton (the solver), equilibrium
(equilibria and the Equilibrium result), paths (loading paths, the fracture end distance),
snap (following a loss of stability).
"""

from .equilibrium import (Equilibrium, end_distance_derivative, equilibrium, lowest_eigenvalue, relaxed,
                          straight_equilibrium)
from .newton import MAX_ESCAPES, STEP_TOL
from .paths import (CONTINUATION_MAX_ITER, LADDER_STEP, LoadingLadders, LoadingPath, critical_curvature_at,
                    default_end_distances, fracture_end_distance, ladder_end_distance, loaded_equilibrium,
                    loading_path)
from .problem import (DEFAULT_ELEMENTS, DEFAULT_MAX_ITER, DEFAULT_TOL, ROUNDOFF_MARGIN, StaticsError,
                      boundary_conditions, check_end_distance, check_twist, check_twist_below_yield,
                      fixed_dofs, max_twist, roundoff_residual, statics_boundary)
from . import newton, snap  # noqa: F401 (the modules, for tests that patch their constants)
from .snap import SNAP_EXPLICIT_ELEMENTS

__all__ = ["Equilibrium", "end_distance_derivative", "equilibrium", "lowest_eigenvalue", "relaxed",
           "straight_equilibrium", "MAX_ESCAPES",
           "STEP_TOL", "CONTINUATION_MAX_ITER", "LADDER_STEP", "LoadingLadders", "LoadingPath", "critical_curvature_at",
           "default_end_distances", "fracture_end_distance", "ladder_end_distance", "loaded_equilibrium", "loading_path",
           "DEFAULT_ELEMENTS", "DEFAULT_MAX_ITER", "DEFAULT_TOL", "ROUNDOFF_MARGIN", "StaticsError",
           "boundary_conditions", "check_end_distance", "check_twist", "check_twist_below_yield",
           "fixed_dofs", "max_twist", "roundoff_residual", "statics_boundary", "SNAP_EXPLICIT_ELEMENTS"]
