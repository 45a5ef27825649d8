"""Exact arithmetic-operation counts for the paper's "Computational Savings" section.

The paper (section "Computational Savings") claims that solving the full-order
augmented Jacobian equation, Eq. (8), costs 1794 operations for a 3D robot with one
7-DoF arm (n = 6 + 7 = 13) and 6132 for two arms (n = 20), against 322 and 644 for
the simplified equation, Eq. (12), solved per arm (n = 7). It also claims that the
robot-body angular-velocity terms add 47 operations to a planar recursive forward
kinematics and inverse dynamics that costs 265 in total.

This module counts instead of quoting:

- :class:`CountingScalar` is a float wrapper that tallies every ``+``, ``-``, ``*``,
  ``/`` (and ``sin``, ``cos``, ``sqrt``) it executes into an :class:`OpTally`.
  Compile-time constants fold for free, and a structural zero or one (a value known
  exactly when the algorithm is derived) makes an operation free, which is how a
  hand-derived algorithm drops terms that multiply a known zero. Negation is free (it
  folds into the neighbouring add or subtract); comparisons and row swaps are free.
- Instrumented dense solvers run on counting scalars and really solve the system:
  Gaussian elimination with back substitution (optionally partial pivoting and
  pivot reciprocals), Doolittle LU, Gauss-Jordan, explicit inverse then multiply,
  and Cholesky. Each has an exact closed-form count, tested equal to the instrument.
- The solves the ffct controllers use: the structured full-order solve (Schur
  complement through the invertible body block of the momentum rows) and the
  block-diagonal simplified solve, composed from the same instrumented kernels.
- :func:`paper_comparison` puts our counts beside the paper's. The convention that
  reproduces 322, 1794 and 644 is twice the multiplications plus divisions of
  Gaussian elimination with back substitution, ``2 (n^3/3 + n^2 - n/3)``; it gives
  6120, not 6132, for n = 20, and no convention tabulated by
  :func:`convention_table` gives 6132 at any n (see :func:`conventions_matching`).
  The same convention gives the planar robot's numbers: 322 (n = 3 + 2 + 2) and 130
  (n = 3 + 2) full order, against 24 (2 x 2) and 12 (2) simplified.
- :func:`planar_dynamics` is a scalar planar recursive forward kinematics plus
  Newton-Euler inverse dynamics for a 3-DoF body carrying revolute arms (the
  paper's laboratory robot, Table 1, by default); :func:`velocity_term_cost`
  counts it with and without the body angular velocity, the paper's 47/265 claim.

Modules: :mod:`~.counter` (the counts and the counting scalar), :mod:`~.solvers`
(instrumented dense solvers), :mod:`~.formulas` (their closed forms),
:mod:`~.structured` (the solves ffct's controllers use), :mod:`~.conventions`
(counting conventions and the paper comparison), :mod:`~.planar` (the planar
kinematics and dynamics) and :mod:`~.velocity` (the 47/265 count).

Bad arguments raise :class:`ValueError` (nothing here uses the rest of ffct but the
paper's numbers, :mod:`ffct.analysis.paper`); a singular matrix raises
:class:`numpy.linalg.LinAlgError`, a ValueError.
"""

from ffct.analysis.opcount.conventions import (
    ConventionRow,
    OpCountRow,
    convention_table,
    conventions_matching,
    format_paper_comparison,
    paper_comparison,
)
from ffct.analysis.opcount.counter import (
    STRUCTURAL_ONE,
    STRUCTURAL_ZERO,
    CountingScalar,
    OpCount,
    OpTally,
    paper_convention,
)
from ffct.analysis.opcount.formulas import (
    cholesky_solve_count,
    gauss_jordan_count,
    gaussian_elimination_count,
    inverse_multiply_count,
    lu_solve_count,
    paper_solve_count,
)
from ffct.analysis.opcount.planar import (
    FORMULATIONS,
    PlanarArmParams,
    PlanarDynamics,
    PlanarLinkParams,
    PlanarRobotParams,
    PlanarState,
    paper_planar_robot,
    planar_dynamics,
    random_planar_state,
)
from ffct.analysis.opcount.solvers import (
    CountedSolve,
    cholesky_solve,
    gauss_jordan_solve,
    gaussian_elimination_solve,
    inverse_multiply_solve,
    lu_solve,
)
from ffct.analysis.opcount.structured import (
    StructuredSolve,
    block_diagonal_count,
    block_diagonal_solve,
    least_norm_count,
    least_norm_solve,
    structured_full_order_count,
    structured_full_order_solve,
)
from ffct.analysis.opcount.velocity import (
    PlanarDynamicsCount,
    VelocityTermCost,
    count_planar_dynamics,
    velocity_term_cost,
)

__all__ = [
    "FORMULATIONS",
    "STRUCTURAL_ONE",
    "STRUCTURAL_ZERO",
    "ConventionRow",
    "CountedSolve",
    "CountingScalar",
    "OpCount",
    "OpCountRow",
    "OpTally",
    "PlanarArmParams",
    "PlanarDynamics",
    "PlanarDynamicsCount",
    "PlanarLinkParams",
    "PlanarRobotParams",
    "PlanarState",
    "StructuredSolve",
    "VelocityTermCost",
    "block_diagonal_count",
    "block_diagonal_solve",
    "cholesky_solve",
    "cholesky_solve_count",
    "convention_table",
    "conventions_matching",
    "count_planar_dynamics",
    "format_paper_comparison",
    "gauss_jordan_count",
    "gauss_jordan_solve",
    "gaussian_elimination_count",
    "gaussian_elimination_solve",
    "inverse_multiply_count",
    "inverse_multiply_solve",
    "least_norm_count",
    "least_norm_solve",
    "lu_solve",
    "lu_solve_count",
    "paper_comparison",
    "paper_convention",
    "paper_planar_robot",
    "paper_solve_count",
    "planar_dynamics",
    "random_planar_state",
    "structured_full_order_count",
    "structured_full_order_solve",
    "velocity_term_cost",
]
