"""Closed-loop Monte Carlo: the simplification against a per-link random 1% model error.

The paper's claim (abstract, conclusions): neglecting body accelerations costs less
than "uncertainties in mass distribution (1%)". A uniform +1% on every mass is a pure
gain change (T = 1.01 I); real uncertainty differs link by link. Each sample draws

- for every link (the body and each arm link), a mass factor and an independent
  rotational-inertia factor ``1 + eps``, ``eps ~ N(0, sigma)`` (normal, sigma = 1%),
  centres of mass kept: the model of the "full order with mass error" controller;
- a sensing-noise seed: the body position and every velocity reach the controllers
  with white noise (:data:`NOISE`: the ``noise`` preset of
  :mod:`ffct.simulation.imperfections`, 1 mm and 0.002 per sample), the same noise
  sequence for the sample's three runs;

and simulates the endpoint experiment (Figs. 5-7, :func:`ffct.analysis.experiments.run_endpoint`)
three times: the full-order controller on the exact model (A), the simplified one on
the exact model (B), and the full-order one on the perturbed model (C). Per sample:
the largest error of each run, and the two effects, ``d_simp = dev(B, A)`` (what the
simplification changes) and ``d_mass = dev(C, A)`` (what the model error changes),
:func:`~ffct.analysis.experiments.trajectory_deviation`.

**A sweep of sigma** (``sigmas=``): the same standard normal draws ``z`` scaled by
each swept sigma (factors ``1 + sigma_k z``: common random numbers), one C run per
sample and sigma, so that each sample's model-error effect is a curve over the
sweep (:mod:`ffct.analysis.equivalence` finds the sigma the simplification is
equivalent to). Without random sensing (``noise`` with nothing random in it), runs A
and B are the same for every sample and are simulated once.

Samples are drawn up front from one seed and run in chunks on any
:class:`ffct.executor.Executor` (processes, Dask); results do not depend on it.
"""

from __future__ import annotations

import csv
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ffct.analysis.experiments import EndpointExperiment, named_controller
from ffct.catalog import load
from ffct.errors import AnalysisError, InvalidMassError
from ffct.executor import Progress, as_executor, chunk_progress
from ffct.robot import Robot
from ffct.robot.inertia import make_inertia
from ffct.simulation.imperfections import PRESETS, Imperfections

__all__ = ["NOISE", "ClosedLoopMonteCarlo", "closed_loop_monte_carlo", "draw_link_factors",
           "draw_link_normals", "perturbed_links", "run_samples"]

#: Sensing noise of every run (the ``noise`` preset; the seed is the sample's).
NOISE: Imperfections = PRESETS["noise"]
#: Columns of :attr:`ClosedLoopMonteCarlo.table`.
COLUMNS = ("error_full", "error_simplified", "error_mass_error", "d_simplification",
           "d_mass_error")


def perturbed_links(robot: Robot, mass_factors: np.ndarray,
                    inertia_factors: np.ndarray) -> Robot:
    """The robot with each link's mass and rotational inertia scaled separately.

    Link ``j`` (the inertia carried by joint ``j``, the body first) gets mass x
    ``mass_factors[j - 1]`` and rotational inertia about its centre of mass x
    ``inertia_factors[j - 1]``; centres of mass are kept.

    Raises:
        InvalidMassError: Wrong number of factors, or a non-positive one.
    """
    model = robot.model.copy()
    n = model.njoints - 1
    mf, jf = np.asarray(mass_factors, float), np.asarray(inertia_factors, float)
    if mf.shape != (n,) or jf.shape != (n,) or not (np.all(mf > 0) and np.all(jf > 0)):
        raise InvalidMassError(f"need {n} positive mass and {n} positive inertia factors "
                               f"(one per link), got {mf!r} and {jf!r}")
    for j in range(1, model.njoints):
        link = model.inertias[j]
        model.inertias[j] = make_inertia(link.mass * mf[j - 1], link.lever,
                                         link.inertia * jf[j - 1])
    return Robot(model, robot.base, name=robot.name, endpoints=robot.endpoints,
                 source=robot.source, gravity=robot.gravity)


def draw_link_factors(n_links: int, samples: int, sigma: float, seed: int
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass factors, inertia factors (samples, n_links) and noise seeds (samples,).

    ``1 + N(0, sigma)`` each, independent, from ``numpy.random.default_rng(seed)``:
    first every mass factor, then every inertia factor, then the seeds.
    """
    mass, inertia, seeds = draw_link_normals(n_links, samples, seed)
    return 1.0 + sigma * mass, 1.0 + sigma * inertia, seeds


def draw_link_normals(n_links: int, samples: int, seed: int
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The standard normals behind :func:`draw_link_factors` (same order), and the seeds.

    ``1 + sigma * z`` of these are :func:`draw_link_factors`' factors, bit for bit.
    """
    rng = np.random.default_rng(seed)
    mass = rng.standard_normal((samples, n_links))
    inertia = rng.standard_normal((samples, n_links))
    seeds = rng.integers(0, 2**31 - 1, samples)
    return mass, inertia, seeds


@dataclass(frozen=True)
class _Chunk:
    robot: str
    duration: float
    noise: Imperfections
    indices: tuple[int, ...]
    mass: np.ndarray  # standard normals z, (p, links)
    inertia: np.ndarray
    seeds: tuple[int, ...]
    sigmas: tuple[float, ...] = (0.01,)
    swept: tuple[bool, ...] = ()  # per sample: simulated at every sigma (else the main one)
    main: float = 0.01
    simplified: Mapping[str, object] = field(default_factory=dict)
    runs_ab: tuple[np.ndarray, np.ndarray] | None = None  # error trajectories of A and B


def _max(error: np.ndarray) -> float:
    """Largest entry in magnitude: ``EndpointRun.max_error`` and ``trajectory_deviation``."""
    return float(np.abs(error).max())


#: Each worker thread's experiment and exact-model controllers, by robot (and options of the
#: simplified one): built once, reused by every chunk the thread runs (a controller is not
#: shared between threads).
_WORKER = threading.local()


def _experiment(robot: str | Robot, simplified: Mapping[str, object] | None = None
                ) -> tuple[EndpointExperiment, object, object]:
    """The endpoint experiment on ``robot`` and its exact full and simplified controllers."""
    cache = getattr(_WORKER, "cache", None)
    if cache is None:
        cache = _WORKER.cache = {}
    options = dict(simplified or {})
    key = (robot if isinstance(robot, str) else id(robot), repr(sorted(options.items())))
    if key not in cache or (not isinstance(robot, str) and cache[key][0] is not robot):
        experiment = EndpointExperiment(load(robot) if isinstance(robot, str) else robot)
        cache[key] = (robot, experiment, experiment.controller(named_controller("full")),
                      experiment.controller(named_controller("simplified", options)))
    return cache[key][1:]


def _errors(experiment: EndpointExperiment, controller: object, duration: float,
            imperfections: Imperfections) -> np.ndarray:
    """The circling endpoint's error trajectory of one run after settling [m]."""
    return experiment.run(controller, duration=duration, imperfections=imperfections).error()


def run_samples(robot: str | Robot, mass_factors: np.ndarray, inertia_factors: np.ndarray,
                seeds: np.ndarray, *, duration: float = 5.0,
                noise: Imperfections = NOISE) -> np.ndarray:
    """The :data:`COLUMNS` of given samples [m], (p, 5): what a worker computes.

    Recomputes any rows of a :class:`ClosedLoopMonteCarlo` from its recorded factors and
    seeds (``mc.mass_factors[i]``, ...), wherever they ran. The experiment and the exact
    controllers are built once per thread and reused.
    """
    experiment, full, simplified = _experiment(robot)
    out = np.empty((len(seeds), len(COLUMNS)))
    for k, seed in enumerate(seeds):
        imp = replace(noise, seed=int(seed))
        model = perturbed_links(experiment.truth, mass_factors[k], inertia_factors[k])
        perturbed = experiment.controller(named_controller("full"), model)
        ea = _errors(experiment, full, duration, imp)
        eb = _errors(experiment, simplified, duration, imp)
        ec = _errors(experiment, perturbed, duration, imp)
        out[k] = _max(ea), _max(eb), _max(ec), _max(eb - ea), _max(ec - ea)
    return out


def _run_chunk(item: _Chunk, robot: Robot | None = None) -> np.ndarray:
    """(p, 3 + 2 K): per sample ``e_A, e_B, d(B, A)``, then ``e_C, d(C, A)`` per sigma [m].

    NaN at the sigmas an unswept sample is not simulated at. ``robot`` is the study's
    robot when it is not a catalog name (sent to each worker once); otherwise the worker
    loads ``item.robot`` by name.
    """
    experiment, full, simplified = _experiment(item.robot if robot is None else robot,
                                               item.simplified)
    truth = experiment.truth
    out = np.empty((len(item.indices), 3 + 2 * len(item.sigmas)))
    for k, seed in enumerate(item.seeds):
        imp = replace(item.noise, seed=int(seed))
        if item.runs_ab is None:
            ea = _errors(experiment, full, item.duration, imp)
            eb = _errors(experiment, simplified, item.duration, imp)
        else:
            ea, eb = item.runs_ab
        out[k, :3] = _max(ea), _max(eb), _max(eb - ea)
        for j, sigma in enumerate(item.sigmas):
            if sigma != item.main and not item.swept[k]:
                out[k, 3 + 2 * j: 5 + 2 * j] = np.nan
                continue
            model = perturbed_links(truth, 1.0 + sigma * item.mass[k],
                                    1.0 + sigma * item.inertia[k])
            ec = _errors(experiment, experiment.controller(named_controller("full"), model),
                         item.duration, imp)
            out[k, 3 + 2 * j: 5 + 2 * j] = _max(ec), _max(ec - ea)
    return out


@dataclass(frozen=True, eq=False)
class ClosedLoopMonteCarlo:
    """The closed-loop Monte Carlo's samples and results (see the module docstring).

    Attributes:
        robot: Catalog name of the robot (or the name of the robot given).
        mass_factors: Per-link model mass factors, (n, links).
        inertia_factors: Per-link model inertia factors, (n, links).
        seeds: Sensing-noise seed of each sample, (n,).
        table: Per sample, the :data:`COLUMNS` [m], (n, 5).
        sigma: Relative standard deviation of the factors.
        seed: The seed of the draw.
        duration: Simulated time per run [s].
        noise: The sensing noise (seed aside).
        sweep_sigmas: The swept sigmas (K,) (``sigma`` among them).
        sweep_effect: The model error's effect ``d(C, A)`` per swept sigma and sample,
            (K, n) [m].
        sweep_error: Run C's largest error per swept sigma and sample, (K, n) [m].
    """

    robot: str
    mass_factors: np.ndarray
    inertia_factors: np.ndarray
    seeds: np.ndarray
    table: np.ndarray
    sigma: float
    seed: int
    duration: float
    noise: Imperfections
    sweep_sigmas: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sweep_effect: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    sweep_error: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    def __len__(self) -> int:
        return len(self.seeds)

    def column(self, name: str) -> np.ndarray:
        """One column of :attr:`table` [m].

        Raises:
            AnalysisError: Unknown column (the message lists them).
        """
        if name not in COLUMNS:
            raise AnalysisError(f"unknown column {name!r}; columns are: {', '.join(COLUMNS)}")
        return self.table[:, COLUMNS.index(name)]

    @property
    def simplification_smaller(self) -> int:
        """Samples where the simplification moves the error less than the model error."""
        return int(np.sum(self.column("d_simplification") < self.column("d_mass_error")))

    def to_csv(self, path: str | Path) -> Path:
        """Write one row per sample: seed, factors, results [m]."""
        path = Path(path)
        links = self.mass_factors.shape[1]
        with path.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["sample", "noise_seed", *(f"mass_factor_{j}" for j in range(links)),
                        *(f"inertia_factor_{j}" for j in range(links)),
                        *(f"{c} [m]" for c in COLUMNS)])
            for i in range(len(self)):
                w.writerow([i, int(self.seeds[i]), *self.mass_factors[i], *self.inertia_factors[i],
                            *self.table[i]])
        return path


def closed_loop_monte_carlo(robot: str | Robot = "planar-two-arm", samples: int = 1000, *,
                            sigma: float = 0.01, seed: int = 0, duration: float = 5.0,
                            noise: Imperfections = NOISE, executor: object = None,
                            progress: Progress | None = None,
                            chunk_size: int = 4, sigmas: Sequence[float] | None = None,
                            swept: int | None = None,
                            simplified: Mapping[str, object] | None = None
                            ) -> ClosedLoopMonteCarlo:
    """Run the closed-loop Monte Carlo (runs A, B and one C per swept sigma per sample).

    Args:
        robot: A catalog robot name (workers load it by name), or a
            :class:`~ffct.robot.Robot` (sent to each worker once: ``client.scatter`` on
            a Dask cluster, a process pool's initializer).
        samples: Number of samples.
        sigma: Relative standard deviation of each link's mass and inertia factor (the
            :attr:`~ClosedLoopMonteCarlo.table`'s run C).
        seed: Seed of the draw (factors and noise seeds).
        duration: Simulated time per run [s] (errors count after 2 s).
        noise: Sensing imperfections (their seed is replaced by the sample's).
        executor: Anything :func:`ffct.executor.as_executor` accepts.
        progress: ``progress(done_samples, samples)``, as samples complete.
        chunk_size: Samples per work item.
        sigmas: Sigmas to sweep with the same draws (module docstring); ``sigma`` is
            added if missing. Default: ``sigma`` alone.
        swept: How many samples (the first ones) are simulated at every swept sigma;
            the others at ``sigma`` only (NaN in the sweep's arrays elsewhere).
            Default: all.
        simplified: Options of run B's simplified controller (``redundancy``, ...).

    Raises:
        AnalysisError: Non-positive samples or chunk size, or a sigma outside [0, 0.2].
    """
    swept_sigmas = sorted({float(sigma), *(float(x) for x in (sigmas or ()))})
    if samples < 1 or chunk_size < 1 or not all(0 <= x <= 0.2 for x in swept_sigmas):
        raise AnalysisError(f"need samples >= 1, chunk_size >= 1 and 0 <= sigma <= 0.2, got "
                            f"{samples}, {chunk_size}, {swept_sigmas}")
    n_swept = samples if swept is None else int(swept)
    if not 0 <= n_swept <= samples:
        raise AnalysisError(f"swept must be between 0 and the {samples} samples, got {swept}")
    full_sweep = tuple(i < n_swept for i in range(samples))
    named = isinstance(robot, str)
    truth = load(robot) if named else robot
    n_links = truth.model.njoints - 1
    z_mass, z_inertia, seeds = draw_link_normals(n_links, samples, seed)
    options = dict(simplified or {})
    runs_ab = None
    if not _random(noise):  # A and B are the same run for every sample
        experiment = EndpointExperiment(truth)
        runs_ab = tuple(_errors(experiment, experiment.controller(factory), duration, noise)
                        for factory in (named_controller("full"),
                                        named_controller("simplified", options)))
    name = robot if named else robot.name
    items = [_Chunk(name, float(duration), noise, tuple(range(i, min(i + chunk_size, samples))),
                    z_mass[i:i + chunk_size], z_inertia[i:i + chunk_size],
                    tuple(int(s) for s in seeds[i:i + chunk_size]), tuple(swept_sigmas),
                    full_sweep[i:i + chunk_size], float(sigma), options, runs_ab)
             for i in range(0, samples, chunk_size)]
    out = np.concatenate(as_executor(executor).map(
        _run_chunk, items, chunk_progress(progress, [c.indices for c in items]),
        shared=None if named else robot))
    main = swept_sigmas.index(float(sigma))
    table = np.column_stack([out[:, 0], out[:, 1], out[:, 3 + 2 * main], out[:, 2],
                             out[:, 4 + 2 * main]])
    return ClosedLoopMonteCarlo(name, 1.0 + sigma * z_mass, 1.0 + sigma * z_inertia, seeds,
                                table, float(sigma), int(seed), float(duration), noise,
                                np.array(swept_sigmas), out[:, 4::2].T.copy(),
                                out[:, 3::2].T.copy())


def _random(noise: Imperfections) -> bool:
    """Whether the sensing draws anything from its seed (noise, a grid's origin)."""
    return bool(noise.position_noise or noise.angle_noise or noise.rate_noise
                or noise.quantization)
