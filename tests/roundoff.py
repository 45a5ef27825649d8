"""Tolerances between code paths, scaled by conditioning (docs/architecture.md, test rules).

Two code paths that solve the same system (the compiled step and the Python reference,
the augmented and the structured solve, the hub and the dense elimination) differ by
round-off amplified by the conditioning of what they factor, never by a fixed 1e-12.
A difference is measured against the size of the terms it is the round-off of
(:func:`inertial_scale`) and bounded by ``PATH_C * eps * kappa`` (:func:`kappa`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

#: Machine epsilon of float64.
EPS = float(np.finfo(float).eps)
#: ``|x_1 - x_2| <= PATH_C * EPS * kappa * scale`` between two code paths. Measured on
#: 27,600 random states (400 for each of the 69 robot, task kind and controller cases
#: of tests/test_native_equality.py, two fixed-base models included; joint angles
#: uniform in [-pi, pi], rates up to 1 rad/s; ``pytest -m slow``):
#: ``max |tau_native - tau_python| / (EPS kappa scale)`` = 1.9 (0.2 without a
#: least-norm solve), with kappa from 1 to 1.5e12 (median 90, 99th percentile 4e5).
#: 100 leaves a margin of 50 for other hosts' BLAS kernels and compilers, and still
#: fails a wrong step by orders of magnitude (a bug shows as a difference of 1e-3 or
#: more; 100 EPS kappa is 2e-12 at kappa = 100).
PATH_C = 100.0


def least_norm_solve(controller) -> bool:
    """Whether a block of ``controller`` is solved by least norm (the solution rule).

    Mirrors :func:`ffct.solve.equation.solve_rows`: square and undamped is LU; unit
    weights, undamped or without hard rows, is least norm (the normal equations
    ``A A^T``); otherwise the KKT form. The structured solve applies the rule to the
    reduced system of a block whose body columns it eliminates.
    """
    damped = getattr(controller, "damping", 0.0) > 0.0
    structured = getattr(controller, "method", None) == "structured"
    for b in controller.structure.blocks:
        rows, cols, hard, unit = b.shape[0], b.shape[1], b.n_hard, b.unit_weights
        if structured and b.eliminate:
            rows, cols = rows - b.eliminate, cols - b.eliminate
            hard, unit = hard - b.eliminate, b.reduced_unit_weights
        if (damped or rows != cols) and unit and (hard == 0 or not damped):
            return True
    return False


def kappa(controller, cond: float) -> float:
    """The condition number that bounds the solve's round-off, from its estimate ``cond``.

    ``cond`` is the estimate the solve reports (``Solution.cond``): that of the matrix
    it factors for LU and KKT, ``sqrt(cond(A A^T))`` for a least-norm solve, whose
    round-off grows with the square (``cond(A A^T)``).
    """
    cond = max(1.0, float(cond))
    return cond * cond if least_norm_solve(controller) else cond


def solve_kappa(controller, q: np.ndarray, v: np.ndarray, a: np.ndarray, **inputs) -> float:
    """:func:`kappa` of ``controller``'s solve at a state (its reference Equation)."""
    return kappa(controller, controller.solve(controller.equation(q, v, a, **inputs)).cond)


def acceleration_scale(*accelerations: np.ndarray, v: np.ndarray | None = None) -> float:
    """``max(1, |a|..., |v|^2)``: the size of the accelerations a plant's round-off is of.

    A plant realizing a plan (``pin.aba`` on the controller's torques) misses the task
    accelerations by at most ``PATH_C EPS kappa`` of it: measured at most 0.46 EPS
    kappa on 5,400 states of the catalog robots (the full-order controller, augmented
    and structured), near the ready pose and anywhere.
    """
    size = max([1.0, *(float(np.abs(x).max()) for x in accelerations if np.size(x))])
    return size if v is None else max(size, float(np.abs(v).max()) ** 2)


def inertial_scale(model: pin.Model, q: np.ndarray, v: np.ndarray, qdd: np.ndarray,
                   force: np.ndarray | None = None) -> float:
    """The size of the inertia forces whose round-off a torque difference is [N, N m].

    ``max |M| * max(1, |qdd|, |v|^2)`` (and at least ``max |force|``): a torque that is
    a small difference of large inertial terms (a body's zero force, a nearly
    cancelled joint torque) is compared with those terms, not with itself.
    """
    mass = pin.crba(model, model.createData(), np.asarray(q, dtype=float))
    size = np.abs(np.triu(mass)).max() * max(1.0, np.abs(qdd).max(), np.abs(v).max() ** 2)
    return max(float(size), 0.0 if force is None else float(np.abs(force).max()))


def path_tolerance(kappa_: float, scale: float = 1.0, c: float = PATH_C) -> float:
    """``c * EPS * kappa * scale``: the largest difference two code paths may show."""
    return c * EPS * max(1.0, kappa_) * scale


def assert_paths_agree(got: np.ndarray, ref: np.ndarray, kappa_: float, scale: float,
                       what: str = "", c: float = PATH_C) -> float:
    """Assert ``max |got - ref| <= c EPS kappa scale``; return the difference / scale.

    Raises:
        AssertionError: The difference, the bound and kappa in the message.
    """
    diff = float(np.abs(np.asarray(got, dtype=float) - np.asarray(ref, dtype=float)).max())
    bound = path_tolerance(kappa_, scale, c)
    assert diff <= bound, (f"{what}: |difference| {diff:.3g} > {c:g} eps kappa scale = "
                           f"{bound:.3g} (kappa {kappa_:.3g}, scale {scale:.3g})")
    return diff / scale


#: Two condition estimates of one matrix (LAPACK's and the compiled step's, each a lower
#: bound of the 1-norm condition number, usually within a factor 3 of it) agree to 12
#: digits where their iterations take the same path, and differ by up to 2.9x where
#: they do not (measured on 6,900 random states anywhere; a rounding-level change can
#: switch the path). A verdict is asserted only beyond this factor from the limit.
ESTIMATE_FACTOR = 4.0
