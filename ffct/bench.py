"""Timing infrastructure and the per-step controller benchmark.

Timings are taken inside one process, interleaved: every repetition times a batch of
calls of *each* variant in turn, so slow phases of a shared, noisy machine hit all
variants alike, and ratios are formed within a repetition before taking their
median. Results carry the machine and the versions that produced them.

The *floor* of a controller step is the summed time of exactly the Pinocchio calls
the step makes (:func:`pinocchio_floor`): what a compiled implementation would still
pay, against which the Python overhead of ffct is measured.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffct.controllers import Controller, FullOrderController, SimplifiedController
from ffct.tasks import LWA


def machine_info() -> dict[str, object]:
    """What produced a number: CPU, cores, OS, Python and library versions."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    versions: dict[str, str] = {"python": platform.python_version(), "pin": pin.__version__,
                                "numpy": np.__version__}
    for mod in ("scipy", "numba", "proxsuite", "mujoco"):
        try:
            versions[mod] = __import__(mod).__version__
        except (ImportError, AttributeError):
            continue
    threads = {k: os.environ[k] for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                          "MKL_NUM_THREADS") if k in os.environ}
    return {"cpu": cpu, "cores": os.cpu_count(), "platform": platform.platform(),
            "versions": versions, "threads": threads,
            "date": time.strftime("%Y-%m-%dT%H:%M:%S%z")}


@dataclass(frozen=True)
class Timing:
    """Per-call time of one variant over repetitions [us].

    Attributes:
        median: Median over repetitions.
        q1: First quartile.
        q3: Third quartile.
        best: Fastest repetition.
        repeats: Number of repetitions.
        number: Calls per repetition.
    """

    median: float
    q1: float
    q3: float
    best: float
    repeats: int
    number: int

    @property
    def spread(self) -> float:
        """Interquartile range relative to the median."""
        return (self.q3 - self.q1) / self.median if self.median else 0.0


def _quartiles(samples: Sequence[float]) -> tuple[float, float, float]:
    if len(samples) < 4:
        s = sorted(samples)
        return s[0], statistics.median(s), s[-1]
    q = statistics.quantiles(samples, n=4)
    return q[0], q[1], q[2]


def time_variants(variants: Mapping[str, Callable[[], object]], repeats: int = 15,
                  target_s: float = 0.01, ratios_to: str | None = None
                  ) -> tuple[dict[str, Timing], dict[str, float]]:
    """Time several callables interleaved.

    Args:
        variants: Name to zero-argument callable.
        repeats: Repetitions (each times every variant once).
        target_s: Approximate duration of one batch [s]; sets calls per batch.
        ratios_to: Variant to divide by; ratios are per repetition, then median.

    Returns:
        Per-variant timings and, if ``ratios_to``, median ratios to it.
    """
    samples, numbers = interleaved_samples(variants, repeats, target_s)
    timings = {}
    for name, s in samples.items():
        q1, med, q3 = _quartiles(s)
        timings[name] = Timing(med, q1, q3, min(s), repeats, numbers[name])
    ratios = {}
    if ratios_to is not None:
        base = samples[ratios_to]
        for name, s in samples.items():
            ratios[name] = statistics.median(a / b for a, b in zip(s, base, strict=True))
    return timings, ratios


def pinocchio_floor(controller: Controller, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
    """A callable making exactly the Pinocchio calls of ``controller.compute`` (no QP).

    The controller's kinematics pass (forward kinematics at zero acceleration, then
    the centroidal map and momentum rate with momentum rows, else the joint
    Jacobians), each endpoint task's Jacobian and classical acceleration, and RNEA.

    Raises:
        TypeError: Not a controller, or a task that is not a frame task.
    """
    if not isinstance(controller, Controller):
        raise TypeError(f"no floor for {type(controller).__name__}")
    model, data = controller.model, controller.model.createData()
    frames = []
    for t in controller.tasks:
        if not hasattr(t, "frame_id"):
            raise TypeError(f"no floor for task {t.label}")
        frames.append(t.frame_id)
    qdd, zero = np.zeros(controller.nv), np.zeros(controller.nv)
    momentum = bool(controller.momentum_rows)
    jac, acc = pin.getFrameJacobian, pin.getFrameClassicalAcceleration

    def floor() -> None:
        pin.forwardKinematics(model, data, q, v, zero)
        if momentum:
            pin.computeCentroidalMap(model, data, q)
            pin.computeCentroidalMomentumTimeVariation(model, data)
        else:
            pin.computeJointJacobians(model, data)
        for f in frames:
            jac(model, data, f, LWA)
            acc(model, data, f, LWA)
        pin.rnea(model, data, q, v, qdd)

    return floor


def write_json(path: str | os.PathLike[str], payload: dict[str, object]) -> Path:
    """Write a benchmark result with the machine information; returns the path."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)

    def default(o: object) -> object:
        if hasattr(o, "__dataclass_fields__"):
            return asdict(o)  # type: ignore[arg-type]
        if isinstance(o, np.generic):
            return o.item()
        if isinstance(o, np.ndarray):
            return o.tolist()
        raise TypeError(type(o).__name__)

    out.write_text(json.dumps({"machine": machine_info(), **payload}, indent=2,
                              default=default) + "\n")
    return out


def _progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


# ---------------------------------------------------------------- the benchmark suite

#: The controllers the suite times, ffct's first, then the baselines.
SUITE_VARIANTS = ("simplified", "full-augmented", "full-structured", "generalized-jacobian",
                  "mujoco")

#: What each variant computes (written into the results).
VARIANT_NOTES = {
    "simplified": "ffct SimplifiedController, Eqs. (9)-(12): body acceleration taken as "
                  "zero, body velocity kept; one solve per arm block (square LU, or least "
                  "norm around the posture for a redundant task)",
    "full-augmented": "ffct FullOrderController(method='augmented'), Eq. (8): momentum-rate "
                      "rows on the task rows, one LU of the whole system (KKT when redundant)",
    "full-structured": "ffct FullOrderController(method='structured'): the body columns "
                       "eliminated through the momentum rows' 6 x 6 body block, then the "
                       "generalized-Jacobian system in the joint columns; same answer",
    "generalized-jacobian": "baseline, SpaceDyn/SPART style in numpy: H = crba, c = "
                            "nonLinearEffects, explicit inv(H_b), J* = J_m - J_b H_b^-1 "
                            "H_bm, numpy task solve, tau = H_m qdd + c_m; same torques as "
                            "full-order",
    "mujoco": "baseline on MuJoCo's kernels: mj_crb/mj_fullM, mj_rne, mj_jacSite/mj_jacDot, "
              "the augmented system [M_b; J] solved in numpy (KKT when redundant), "
              "mj_inverse; same torques as full-order",
}

#: Stages timed per variant: the whole step, the Jacobian-solve stage alone (from the
#: library's rows to accelerations) and the floor (the library calls of the step).
STAGES = ("step", "stage", "floor")


def mujoco_available() -> bool:
    """Whether the optional MuJoCo baseline can run."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True


@dataclass(frozen=True)
class SuiteCase:
    """One robot and task kind of the suite.

    Attributes:
        robot: Catalog name (or a ``spacecraft-<k>x7dof`` family name).
        kind: Task kind of every arm endpoint ("xy", "position", "pose").
        family: Whether the case belongs to the scaling family.
    """

    robot: str
    kind: str
    family: bool = False


@dataclass(frozen=True)
class SuiteRow:
    """Timings of every variant on one robot, task set and state, measured in one run.

    Attributes:
        robot: Robot name.
        nv: Generalized speeds n.
        arms: Number of arms k.
        kind: Task kind.
        task_rows: Task rows in all.
        family: Whether the robot belongs to the scaling family.
        timings: ``"<stage>:<variant>"`` to timing [us per call] (stages: "step",
            "stage" = Jacobian-solve stage alone, "floor" = library calls of the step).
        ratios: Same keys, median per-repetition ratio to the same stage of the
            simplified controller (step to step, stage to stage, floor to floor).
        floor_ratios: Variant to its step over its own floor (median per repetition).
        torque_error: Variant to max |tau - tau_full-augmented| [N m] (simplified
            omitted: it computes an approximation).
    """

    robot: str
    nv: int
    arms: int
    kind: str
    task_rows: int
    family: bool
    timings: dict[str, Timing] = field(repr=False)
    ratios: dict[str, float] = field(repr=False)
    floor_ratios: dict[str, float]
    torque_error: dict[str, float]


def interleaved_samples(variants: Mapping[str, Callable[[], object]], repeats: int = 15,
                        target_s: float = 0.01) -> tuple[dict[str, list[float]], dict[str, int]]:
    """Per-call times [us] of each variant, one sample per repetition, interleaved.

    Each repetition times a batch of calls of every variant in turn (batch sizes set
    once so that a batch lasts about ``target_s``), so noise hits all variants alike.

    Returns:
        Samples per variant and the calls per batch of each.
    """
    numbers = {}
    for name, fn in variants.items():
        fn()  # warm up (compiles kernels, fills caches)
        t0 = time.perf_counter()
        n = 0
        while time.perf_counter() - t0 < target_s / 10 or n == 0:
            fn()
            n += 1
        numbers[name] = max(1, int(n * target_s / max(time.perf_counter() - t0, 1e-9)))
    samples: dict[str, list[float]] = {k: [] for k in variants}
    for _ in range(repeats):
        for name, fn in variants.items():
            n = numbers[name]
            t0 = time.perf_counter_ns()
            for _ in range(n):
                fn()
            samples[name].append((time.perf_counter_ns() - t0) / n / 1e3)
    return samples, numbers


def _timing(samples: Sequence[float], number: int) -> Timing:
    q1, med, q3 = _quartiles(samples)
    return Timing(med, q1, q3, min(samples), len(samples), number)


def _median_ratio(a: Sequence[float], b: Sequence[float]) -> float:
    return statistics.median(x / y for x, y in zip(a, b, strict=True))


def _simplified_stage(c: SimplifiedController, q: np.ndarray, v: np.ndarray,
                      a: np.ndarray) -> Callable[[], np.ndarray]:
    """The simplified step's solve of its Equation, built beforehand (rows from Pinocchio)."""
    eq = c.equation(q, v, a)
    return lambda: c.solve(eq).qdd


def _full_stage(c: FullOrderController, q: np.ndarray, v: np.ndarray,
                a: np.ndarray) -> Callable[[], np.ndarray]:
    """The full-order step's solve of its Equation, built beforehand (rows from Pinocchio)."""
    eq = c.equation(q, v, a)
    return lambda: c.solve(eq).qdd


def _baseline_floor_gj(b: object, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
    model, data = b.model, b.model.createData()  # type: ignore[attr-defined]
    frames = [t.frame_id for t in b.tasks]  # type: ignore[attr-defined]
    jac, jac_dot = pin.getFrameJacobian, pin.getFrameJacobianTimeVariation

    def floor() -> None:
        pin.crba(model, data, q)
        pin.nonLinearEffects(model, data, q, v)
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        for f in frames:
            jac(model, data, f, LWA)
            jac_dot(model, data, f, LWA)

    return floor


def _baseline_floor_mujoco(b: object) -> Callable[[], None]:
    import mujoco as mj

    m, d = b.model, b.data  # type: ignore[attr-defined]
    mass, bias = np.zeros((m.nv, m.nv)), np.zeros(m.nv)
    jac, djac = np.zeros((6, m.nv)), np.zeros((6, m.nv))
    sites = [(s, int(m.site_bodyid[s])) for s, _ in b._sites]  # type: ignore[attr-defined]

    def floor() -> None:
        mj.mj_kinematics(m, d)
        mj.mj_comPos(m, d)
        mj.mj_crb(m, d)
        mj.mj_fullM(m, d, mass)
        mj.mj_comVel(m, d)
        mj.mj_rne(m, d, 0, bias)
        for site, body in sites:
            mj.mj_jacSite(m, d, jac[:3], jac[3:], site)
            mj.mj_jacDot(m, d, djac[:3], djac[3:], d.site_xpos[site], body)
        mj.mj_inverse(m, d)

    return floor


def suite_callables(robot_name: str, kind: str, seed: int = 0, mujoco: bool = True
                    ) -> tuple[dict[str, Callable[[], object]], dict[str, float], tuple[int, ...]]:
    """Every timed callable of one suite case, on one random state.

    Returns:
        ``"<stage>:<variant>"`` to callable; the torque error of each variant against
        the augmented full-order controller [N m]; and (nv, arms, task rows).
    """
    from ffct import catalog
    from ffct.baselines import GeneralizedJacobianBaseline, MujocoFullOrderBaseline
    from ffct.tasks import endpoint_tasks

    robot = catalog.load(robot_name)
    rng = np.random.default_rng(seed)
    q = catalog.ready_configuration(robot)
    v = 0.3 * rng.standard_normal(robot.nv)
    tasks = endpoint_tasks(robot, kind)
    simplified = SimplifiedController(robot, tasks)
    full = FullOrderController(robot, tasks)
    structured = FullOrderController(robot, tasks, method="structured")
    gen_jac = GeneralizedJacobianBaseline(robot, tasks)
    a = rng.standard_normal(simplified.task_dim)
    out: dict[str, Callable[[], object]] = {
        "step:simplified": lambda: simplified.compute(q, v, a),
        "step:full-augmented": lambda: full.compute(q, v, a),
        "step:full-structured": lambda: structured.compute(q, v, a),
        "step:generalized-jacobian": lambda: gen_jac.compute(q, v, a),
        "stage:simplified": _simplified_stage(simplified, q, v, a),
        "stage:full-augmented": _full_stage(full, q, v, a),
        "stage:full-structured": _full_stage(structured, q, v, a),
        "floor:simplified": pinocchio_floor(simplified, q, v),
        "floor:full-augmented": pinocchio_floor(full, q, v),
        "floor:full-structured": pinocchio_floor(structured, q, v),
        "floor:generalized-jacobian": _baseline_floor_gj(gen_jac, q, v),
    }
    gj_rows = gen_jac.rows(q, v)
    out["stage:generalized-jacobian"] = lambda: gen_jac.solve(*gj_rows, v, a)
    tau = full.compute(q, v, a).tau
    errors = {"full-structured": float(np.abs(structured.compute(q, v, a).tau - tau).max()),
              "generalized-jacobian": float(np.abs(gen_jac.compute(q, v, a).tau - tau).max())}
    if mujoco:
        mj = MujocoFullOrderBaseline(robot, tasks)
        errors["mujoco"] = float(np.abs(mj.compute(q, v, a).tau - tau).max())
        mj_rows = mj.rows(q, v, a)
        out["step:mujoco"] = lambda: mj.compute(q, v, a)
        out["stage:mujoco"] = lambda: mj.solve(*mj_rows)
        out["floor:mujoco"] = _baseline_floor_mujoco(mj)
    return out, errors, (robot.nv, len(robot.arms), simplified.task_dim)


def suite_row(case: SuiteCase, repeats: int = 15, target_s: float = 0.01, seed: int = 0,
              mujoco: bool = True) -> SuiteRow:
    """Time every variant of one case, interleaved, and form the same-run ratios."""
    fns, errors, (nv, arms, task_rows) = suite_callables(case.robot, case.kind, seed, mujoco)
    order = [f"{s}:{v}" for s in STAGES for v in SUITE_VARIANTS if f"{s}:{v}" in fns]
    samples, numbers = interleaved_samples({k: fns[k] for k in order}, repeats, target_s)
    timings = {k: _timing(s, numbers[k]) for k, s in samples.items()}
    ratios = {}
    for key, s in samples.items():
        stage = key.split(":")[0]
        ratios[key] = _median_ratio(s, samples[f"{stage}:simplified"])
    floor_ratios = {v: _median_ratio(samples[f"step:{v}"], samples[f"floor:{v}"])
                    for v in SUITE_VARIANTS if f"step:{v}" in samples}
    return SuiteRow(case.robot, nv, arms, case.kind, task_rows, case.family, timings, ratios,
                    floor_ratios, errors)


#: Named robots of the suite (full mode), then the scaling family with pose tasks.
NAMED_CASES = (SuiteCase("planar-two-arm", "xy"), SuiteCase("spacecraft-7dof", "position"),
               SuiteCase("spacecraft-7dof", "pose"), SuiteCase("spacecraft-dual-7dof", "position"),
               SuiteCase("spacecraft-dual-7dof", "pose"))
QUICK_CASES = (SuiteCase("planar-two-arm", "xy"), SuiteCase("spacecraft-dual-7dof", "pose"))


def family_cases(arms: Sequence[int], kind: str = "pose") -> tuple[SuiteCase, ...]:
    """Scaling-family cases ``spacecraft-<k>x7dof`` for each k in ``arms``."""
    from ffct.spacecraft import family_name

    return tuple(SuiteCase(family_name(k), kind, family=True) for k in arms)


@dataclass(frozen=True)
class ScalingFit:
    """A power law ``t = c n^p`` fitted (least squares in log-log) to family timings.

    Attributes:
        key: ``"<stage>:<variant>"``.
        exponent: Fitted p.
        n_range: Smallest and largest n used.
    """

    key: str
    exponent: float
    n_range: tuple[int, int]


def fit_exponents(rows: Sequence[SuiteRow], min_n: int = 0) -> list[ScalingFit]:
    """Fit ``t = c n^p`` to the family rows with ``nv >= min_n``, per stage and variant."""
    fam = [r for r in rows if r.family and r.nv >= min_n]
    if len(fam) < 2:
        return []
    fits = []
    for key in fam[0].timings:
        pts = [(r.nv, r.timings[key].median) for r in fam if key in r.timings]
        x = np.log([p[0] for p in pts])
        y = np.log([p[1] for p in pts])
        slope = float(np.polyfit(x, y, 1)[0])
        fits.append(ScalingFit(key, slope, (int(min(p[0] for p in pts)),
                                             int(max(p[0] for p in pts)))))
    return fits


def solve_takeover(rows: Sequence[SuiteRow], variant: str) -> int | None:
    """Smallest family n where ``variant``'s solve stage costs more than its floor.

    That is where the solve (the cubic term) takes over the step from the library
    calls that build the rows and run inverse dynamics; None if it never does.
    """
    for r in sorted((r for r in rows if r.family), key=lambda r: r.nv):
        stage, floor = r.timings.get(f"stage:{variant}"), r.timings.get(f"floor:{variant}")
        if stage is not None and floor is not None and stage.median > floor.median:
            return r.nv
    return None


def run_suite(cases: Sequence[SuiteCase], repeats: int = 15, target_s: float = 0.01,
              mujoco: bool | None = None, progress: Callable[[str], None] | None = _progress
              ) -> list[SuiteRow]:
    """Time every case (each case's variants interleaved in one run).

    Args:
        cases: The robots and task kinds.
        repeats: Repetitions per case.
        target_s: Duration of one batch of calls [s].
        mujoco: Include the MuJoCo baseline (default: if installed).
        progress: Called with one line per case (default: stderr).
    """
    mujoco = mujoco_available() if mujoco is None else mujoco
    rows = []
    t0 = time.perf_counter()
    for i, case in enumerate(cases, 1):
        if progress is not None:
            progress(f"[{i}/{len(cases)}] {case.robot} ({case.kind}) "
                     f"t={time.perf_counter() - t0:.0f}s")
        rows.append(suite_row(case, repeats, target_s, mujoco=mujoco))
    return rows


_SHORT = {"simplified": "simplified", "full-augmented": "full-aug", "full-structured": "full-str",
          "generalized-jacobian": "gen-jac", "mujoco": "mujoco"}


def format_suite_table(rows: Sequence[SuiteRow], stage: str = "step",
                       markdown: bool = False) -> str:
    """Median time [us] per variant, its spread and its same-run ratio to simplified.

    The spread is half the interquartile range over repetitions, relative to the
    median. ``stage="step"`` also shows the simplified step over its floor.
    """
    variants = [v for v in SUITE_VARIANTS if any(f"{stage}:{v}" in r.timings for r in rows)]
    head = ["robot", "n", "tasks", *[_SHORT[v] for v in variants]]
    if stage == "step":
        head += ["floor simp", "simp/floor"]
    body = []
    for r in rows:
        cells = [r.robot, str(r.nv), f"{r.kind} x{r.arms}"]
        for v in variants:
            t = r.timings.get(f"{stage}:{v}")
            cells.append("-" if t is None else f"{t.median:.1f} \u00b1{100 * t.spread / 2:.0f}% "
                         f"({r.ratios[f'{stage}:{v}']:.2f}x)")
        if stage == "step":
            cells += [f"{r.timings['floor:simplified'].median:.1f}",
                      f"{r.floor_ratios['simplified']:.2f}"]
        body.append(cells)
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        return "\n".join(lines + ["| " + " | ".join(c) + " |" for c in body])
    widths = [max(len(x[i]) for x in [head, *body]) for i in range(len(head))]
    fmt = "  ".join(f"{{:{'<' if i < 3 else '>'}{w}}}" for i, w in enumerate(widths))
    lines = [fmt.format(*head), "-" * (sum(widths) + 2 * (len(widths) - 1))]
    return "\n".join(lines + [fmt.format(*c) for c in body])


def format_floor_table(rows: Sequence[SuiteRow]) -> str:
    """Each variant's step over its own library-call floor (median per repetition)."""
    variants = [v for v in SUITE_VARIANTS if any(v in r.floor_ratios for r in rows)]
    head = f"{'robot':24s} {'n':>4s} " + " ".join(f"{_SHORT[v]:>10s}" for v in variants)
    lines = [head, "-" * len(head)]
    for r in rows:
        cells = " ".join(f"{r.floor_ratios[v]:10.2f}" if v in r.floor_ratios else f"{'-':>10s}"
                         for v in variants)
        lines.append(f"{r.robot:24s} {r.nv:4d} {cells}")
    return "\n".join(lines)


def plot_scaling(rows: Sequence[SuiteRow], path: str | os.PathLike[str]) -> Path:
    """Log-log plot of step and Jacobian-solve-stage time against n (the family).

    Raises:
        ImportError: matplotlib is missing (extra ``plot``).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fam = sorted((r for r in rows if r.family), key=lambda r: r.nv)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    ns = np.array([r.nv for r in fam], dtype=float)
    for ax, stage, title in ((axes[0], "step", "whole control step"),
                             (axes[1], "stage", "Jacobian-solve stage alone")):
        for v in SUITE_VARIANTS:
            key = f"{stage}:{v}"
            if fam and all(key in r.timings for r in fam):
                ax.loglog(ns, [r.timings[key].median for r in fam], "o-", label=v, ms=4)
        if stage == "step" and fam:
            ax.loglog(ns, [r.timings["floor:simplified"].median for r in fam], "k--",
                      label="floor (Pinocchio calls), simplified", lw=1)
        if fam:
            for p, style in ((1, ":"), (3, "-.")):
                ref = fam[0].timings[f"{stage}:simplified"].median * (ns / ns[0]) ** p
                ax.loglog(ns, ref, "k" + style, lw=0.8, alpha=0.6, label=f"~ n^{p}")
        ax.set_title(title)
        ax.set_xlabel("n = 6 + 7 k (k arms, pose tasks)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("median time per call [us]")
    axes[0].legend(fontsize=7, loc="upper left")
    axes[1].legend(fontsize=7, loc="upper left")
    fig.suptitle("ffct controllers vs baselines, spacecraft-<k>x7dof")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def results_dir() -> Path:
    """Where ``ffct bench`` writes its results: ``benchmarks/results/`` of the checkout."""
    return Path(__file__).resolve().parent.parent / "benchmarks" / "results"


def report_section(ctx: object) -> object:
    """The benchmark section of ``ffct reproduce``: the last full ``ffct bench`` run.

    Timing is not repeated here (a report must be quick and a timing is a property of
    the machine): the section renders ``benchmarks/results/bench.json`` and its plot,
    and checks the paper's savings claim against the operation counts and the times.
    """
    import shutil

    from ffct.analysis import opcount
    from ffct.report import SectionOutput, fmt, table

    path = results_dir() / "bench.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        rows = data["rows"]
    except (OSError, ValueError, KeyError):
        return SectionOutput(f"No benchmark results at `{path}`: run `make bench` (or `ffct "
                             "bench`) to measure them, then rebuild the report.")
    machine = data.get("machine", {})
    versions = ", ".join(f"{k} {v}" for k, v in machine.get("versions", {}).items())
    variants = ["simplified", "full-augmented", "full-structured", "generalized-jacobian",
                "mujoco"]
    body = []
    for r in rows:
        cells = [r["robot"], str(r["nv"]), f"{r['kind']} x{r['arms']}"]
        for v in variants:
            t = r["timings"].get(f"step:{v}")
            cells.append("-" if t is None else
                         f"{fmt(t['median'], 3)} ({fmt(r['ratios'][f'step:{v}'], 2)}x)")
        cells.append(fmt(r["floor_ratios"]["simplified"], 2))
        body.append(cells)
    files = []
    plot = results_dir() / "bench_scaling.png"
    if plot.is_file():
        target = ctx.path("bench_scaling.png")  # type: ignore[attr-defined]
        shutil.copyfile(plot, target)
        files.append(target)
    dual = next((r for r in rows if r["nv"] == 20 and r["kind"] == "pose"), None)
    counts = {row.case: row.paper_convention for row in opcount.paper_comparison()}
    full20 = counts["3D, two 7-DoF arms, full order"]
    simp20 = counts["3D, two 7-DoF arms, simplified, decoupled"]
    text = [f"From `benchmarks/results/bench.json` (`{data.get('mode', 'full')}` run of `ffct "
            f"bench` on {machine.get('date', '?')}, {machine.get('cpu', '?')}, "
            f"{machine.get('cores', '?')} cores, {versions}): median microseconds per control "
            "step and, in parentheses, the ratio to the simplified step measured in the same "
            "run; the last column is the simplified step over the summed time of the "
            "Pinocchio calls it makes.", "",
            table(["robot", "n", "tasks", "simplified", "full (augmented)",
                   "full (structured)", "generalized Jacobian", "MuJoCo",
                   "simplified / floor"], body)]
    if dual is not None:
        stage = {v: dual["timings"][f"stage:{v}"]["median"] for v in variants
                 if f"stage:{v}" in dual["timings"]}
        op_ratio = full20 / simp20
        time_ratio = stage["full-augmented"] / stage["simplified"]
        text += ["", f"The paper's savings at n = 20: {full20} against {simp20} operations for "
                 f"the Jacobian solve ({fmt(op_ratio, 2)}x, our count). Measured, the solve "
                 f"stage takes {fmt(stage['full-augmented'], 3)} us (augmented, a KKT system "
                 f"since 12 pose rows leave 14 joint columns redundant) against "
                 f"{fmt(stage['simplified'], 3)} us ({fmt(time_ratio, 2)}x), and the whole "
                 f"step {fmt(dual['ratios']['step:full-augmented'], 2)}x: Pinocchio's "
                 "kinematics and inverse dynamics, common to both, dilute the saving."]
        ctx.claim("an order of magnitude saving in the Jacobian solve (n = 20)",  # type: ignore
                  "6132 vs 644 operations", f"{full20} vs {simp20} operations; solve "
                  f"{fmt(time_ratio, 2)}x, step {fmt(dual['ratios']['step:full-augmented'], 2)}x"
                  " in time", "holds for operations, in part in time")
    if files:
        text += ["", "Step time against n for the scaling family (log-log): "
                 "`bench_scaling.png`."]
    return SectionOutput("\n".join(text), tuple(files))
