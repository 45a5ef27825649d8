"""The benchmark suite (``ffct bench``): ffct's controllers against baselines, timed.

- :mod:`~ffct.bench.timing`: interleaved timing in one process, machine information,
  JSON results.
- :mod:`~ffct.bench.variants`: the timed variants, ffct's controllers then the
  baselines (:data:`~ffct.bench.variants.BASELINES`: add one there).
- :mod:`~ffct.bench.baselines`: the baseline controllers (generalized Jacobian in
  numpy, MuJoCo) and the peer toolkits (SPART, Drake; :mod:`ffct.peers`) as baselines.
- :mod:`~ffct.bench.stages`: the solve stage and library floors of ffct's controllers.
- :mod:`~ffct.bench.cases`, :mod:`~ffct.bench.suite`: the cases and the suite.
- :mod:`~ffct.bench.tables`: text tables, the scaling plot, the results directory.
- :mod:`~ffct.bench.cold_start`: a fresh process with empty caches, against
  ``python -c "import pinocchio"``.

Benchmark code stays out of the control path: nothing below imports it.
"""

from ffct.bench.cases import (
    NAMED_CASES,
    QUICK_CASES,
    SPART_ROBOT,
    SuiteCase,
    available_cases,
    case_robot,
    family_cases,
)
from ffct.bench.cold_start import format_cold_start, run_cold_start
from ffct.bench.stages import cpp_floor, pinocchio_floor
from ffct.bench.suite import (
    STAGES,
    CaseCallables,
    ScalingFit,
    SuiteRow,
    case_callables,
    fit_exponents,
    run_suite,
    solve_takeover,
    suite_callables,
    suite_row,
)
from ffct.bench.tables import (
    format_floor_table,
    format_notes,
    format_suite_table,
    plot_scaling,
    results_dir,
)
from ffct.bench.timing import (
    SelfTimed,
    Timing,
    interleaved_samples,
    machine_info,
    replace_marked_block,
    time_variants,
    write_json,
)
from ffct.bench.variants import (
    BASELINES,
    PEERS,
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
    "PEERS",
    "QUICK_CASES",
    "SPART_ROBOT",
    "STAGES",
    "SUITE_VARIANTS",
    "VARIANTS",
    "VARIANT_NOTES",
    "BaselineVariant",
    "CaseCallables",
    "ScalingFit",
    "SelfTimed",
    "SuiteCase",
    "SuiteRow",
    "Timing",
    "Variant",
    "available_cases",
    "case_callables",
    "case_robot",
    "cpp_floor",
    "family_cases",
    "fit_exponents",
    "format_cold_start",
    "format_floor_table",
    "format_notes",
    "format_suite_table",
    "interleaved_samples",
    "machine_info",
    "mujoco_available",
    "pinocchio_floor",
    "plot_scaling",
    "results_dir",
    "run_cold_start",
    "run_suite",
    "solve_takeover",
    "suite_callables",
    "suite_row",
    "time_variants",
    "replace_marked_block",
    "write_json",
]
