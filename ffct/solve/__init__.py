"""Solving a control step's Equation: square, least-norm, KKT, structured, QP.

The reference implementation (numpy and LAPACK) of the Equation a controller builds
(:mod:`ffct.solve.equation`): hard rows, task rows, free and fixed columns, one solve.
:mod:`ffct.solve.dense` holds the linear algebra and the one function that computes
condition numbers; :mod:`ffct.solve.qp` the same Equation with limits (proxsuite).
A compiled backend implements :func:`solve_equation` for the same inputs.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from ffct.solve.dense import (
    COND_LIMIT,
    Scaling,
    check_condition,
    condition_number,
    kkt_scale,
    kkt_solve,
    least_norm,
    lu_inverse,
    lu_solve,
    saddle_solve,
    solve_least_norm,
    solve_square,
    weighted_least_norm,
)
from ffct.solve.equation import Block, Equation, Solution, Structure, solve_equation, solve_rows

if TYPE_CHECKING:
    from ffct.solve.qp import EquationQP, QPSolve

# The QP (controllers with limits) on first use (PEP 562).
_LAZY = {"EquationQP": "ffct.solve.qp", "QPSolve": "ffct.solve.qp"}


def __getattr__(name: str) -> object:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'ffct.solve' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})

__all__ = [
    "COND_LIMIT",
    "Block",
    "Equation",
    "EquationQP",
    "QPSolve",
    "Scaling",
    "Solution",
    "Structure",
    "check_condition",
    "condition_number",
    "kkt_scale",
    "kkt_solve",
    "least_norm",
    "lu_inverse",
    "lu_solve",
    "saddle_solve",
    "solve_equation",
    "solve_least_norm",
    "solve_rows",
    "solve_square",
    "weighted_least_norm",
]
