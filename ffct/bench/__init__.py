"""The benchmark suite (``ffct bench``): ffct's controllers against baselines, timed.

- :mod:`~ffct.bench.timing`: interleaved timing in one process, machine information,
  JSON results.
- :mod:`~ffct.bench.variants`: the timed variants, ffct's controllers then the
  baselines (:data:`~ffct.bench.variants.BASELINES`: add one there).
- :mod:`~ffct.bench.baselines`: the baseline controllers (generalized Jacobian in
  numpy, MuJoCo).
- :mod:`~ffct.bench.stages`: the solve stage and library floor of ffct's controllers.
- :mod:`~ffct.bench.cases`, :mod:`~ffct.bench.suite`: the cases and the suite.
- :mod:`~ffct.bench.tables`: text tables, the scaling plot, the results directory.

Benchmark code stays out of the control path: nothing below imports it.
"""

from ffct.bench.cases import NAMED_CASES, QUICK_CASES, SuiteCase, family_cases
from ffct.bench.stages import pinocchio_floor
from ffct.bench.suite import (
    STAGES,
    ScalingFit,
    SuiteRow,
    fit_exponents,
    run_suite,
    solve_takeover,
    suite_callables,
    suite_row,
)
from ffct.bench.tables import format_floor_table, format_suite_table, plot_scaling, results_dir
from ffct.bench.timing import (
    Timing,
    interleaved_samples,
    machine_info,
    time_variants,
    write_json,
)
from ffct.bench.variants import (
    BASELINES,
    SUITE_VARIANTS,
    VARIANT_NOTES,
    VARIANTS,
    BaselineVariant,
    Variant,
    mujoco_available,
)

__all__ = [
    "BASELINES",
    "NAMED_CASES",
    "QUICK_CASES",
    "STAGES",
    "SUITE_VARIANTS",
    "VARIANTS",
    "VARIANT_NOTES",
    "BaselineVariant",
    "ScalingFit",
    "SuiteCase",
    "SuiteRow",
    "Timing",
    "Variant",
    "family_cases",
    "fit_exponents",
    "format_floor_table",
    "format_suite_table",
    "interleaved_samples",
    "machine_info",
    "mujoco_available",
    "pinocchio_floor",
    "plot_scaling",
    "results_dir",
    "run_suite",
    "solve_takeover",
    "suite_callables",
    "suite_row",
    "time_variants",
    "write_json",
]
