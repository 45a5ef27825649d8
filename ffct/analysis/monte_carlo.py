"""Monte-Carlo study: the simplification's error against the error of uncertain masses.

The paper's abstract claims that neglecting body accelerations introduces an error
"less than that typically due to uncertainties in mass distribution (1%)". This
module tests that claim at random states. Each sample draws

- a configuration: the setup's, plus independent normal joint offsets (``spread``);
- a controller model error: every link's mass and rotational inertia multiplied by
  ``1 + eps``, ``eps ~ N(0, mass_sigma)`` independently per link (the body too);

and computes three open-loop ``T`` matrices (Eq. 14) on the nominal plant:

- ``simplification``: the setup's controller (the simplified one) on an exact model;
- ``mass_error``: the full-order controller on the perturbed model;
- ``both``: the setup's controller on the perturbed model.

Samples are drawn up front from one seed, so results do not depend on the executor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffct.analysis.open_loop import open_loop_error
from ffct.analysis.sweeps import OpenLoopSetup
from ffct.controllers import make_controller
from ffct.errors import AnalysisError, InvalidMassError, SingularConfigurationError
from ffct.executor import Progress, as_executor, chunk, chunk_progress
from ffct.robot import Robot
from ffct.robot.inertia import scaled_inertia

__all__ = ["MonteCarloResult", "monte_carlo", "perturbed_robot"]


def perturbed_robot(robot: Robot, factors: np.ndarray) -> Robot:
    """The robot with the inertia carried by joint ``j`` scaled by ``factors[j - 1]``.

    Mass and rotational inertia scale together, centres of mass are kept. Payload
    inertias (already merged into their joints' inertias) scale with their joints.

    Raises:
        InvalidMassError: Wrong number of factors, or a non-positive one.
    """
    factors = np.asarray(factors, dtype=float)
    model = robot.model.copy()
    if factors.shape != (model.njoints - 1,) or not np.all(factors > 0):
        raise InvalidMassError(f"need {model.njoints - 1} positive factors (one per joint), "
                               f"got {factors!r}")
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        k = float(factors[j - 1])
        model.inertias[j] = scaled_inertia(inertia, k)
    return Robot(model, robot.base, name=robot.name, endpoints=robot.endpoints,
                 source=robot.source, gravity=robot.gravity)


@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """T matrices at random configurations and model mass errors.

    Attributes:
        labels: Row labels of T.
        q: Sampled configurations, (n, nq).
        mass_factors: Controller-model factor per joint's inertia, (n, njoints - 1).
        simplification: T of the setup's controller on the exact model, (n, m, m).
        mass_error: T of the full-order controller on the perturbed model, (n, m, m).
        both: T of the setup's controller on the perturbed model, (n, m, m).
        spread: Joint-angle standard deviation [rad].
        mass_sigma: Relative standard deviation of the model masses.
        seed: The seed.
    """

    labels: tuple[str, ...]
    q: np.ndarray
    mass_factors: np.ndarray
    simplification: np.ndarray
    mass_error: np.ndarray
    both: np.ndarray
    spread: float
    mass_sigma: float
    seed: int

    def __len__(self) -> int:
        return len(self.q)

    def select(self, frame: str) -> MonteCarloResult:
        """The block of one task frame's rows and columns."""
        idx = [i for i, s in enumerate(self.labels) if s.split(".")[0] == frame]
        if not idx:
            raise AnalysisError(f"no task rows of '{frame}'; rows are: {', '.join(self.labels)}")
        sub = np.ix_(range(len(self)), idx, idx)
        return MonteCarloResult(tuple(self.labels[i] for i in idx), self.q, self.mass_factors,
                                self.simplification[sub], self.mass_error[sub], self.both[sub],
                                self.spread, self.mass_sigma, self.seed)

    @staticmethod
    def _max_dev(t: np.ndarray) -> np.ndarray:
        dev = np.abs(t - np.eye(t.shape[1])[None]).reshape(len(t), -1)
        return dev.max(axis=1)

    @property
    def valid(self) -> np.ndarray:
        """Samples where every T is finite (not at a singular configuration), (n,) bool."""
        return np.all(np.isfinite(self.simplification.reshape(len(self), -1))
                      & np.isfinite(self.mass_error.reshape(len(self), -1)), axis=1)

    @property
    def simplification_error(self) -> np.ndarray:
        """``max|T - I|`` of the simplification alone, per sample."""
        return self._max_dev(self.simplification)

    @property
    def mass_error_error(self) -> np.ndarray:
        """``max|T - I|`` of the mass error alone (full-order controller), per sample."""
        return self._max_dev(self.mass_error)

    @property
    def both_error(self) -> np.ndarray:
        """``max|T - I|`` of the simplified controller on the perturbed model, per sample."""
        return self._max_dev(self.both)

    @property
    def fraction_simplification_smaller(self) -> float:
        """Share of valid samples where the simplification's error is the smaller one."""
        ok = self.valid
        return float(np.mean(self.simplification_error[ok] < self.mass_error_error[ok]))


def _run(item: tuple[OpenLoopSetup, np.ndarray, np.ndarray]) -> np.ndarray:
    """``(3, p, m, m)``: the three T of each sample of a chunk (NaN where singular)."""
    setup, qs, factors = item
    m = len(setup.labels)
    out = np.full((3, len(qs), m, m), np.nan)
    robot, tasks = setup.robot, list(setup.tasks)
    # the plant and the controller on the exact model serve every sample of the chunk
    plant = setup.plant(robot)
    simp = make_controller(setup.controller, robot, tasks, **setup.options)
    for k, (q, fac) in enumerate(zip(qs, factors, strict=True)):
        model = perturbed_robot(robot, fac)
        try:
            full = make_controller("full", model, tasks)
            both = make_controller(setup.controller, model, tasks, **setup.options)
            for i, ctrl in enumerate((simp, full, both)):
                out[i, k] = open_loop_error(ctrl, plant, q, setup.v).T
        except SingularConfigurationError:
            continue
    return out


def monte_carlo(setup: OpenLoopSetup, samples: int = 200, *, spread: float = np.deg2rad(20.0),
                mass_sigma: float = 0.01, seed: int = 0, executor: object = None,
                progress: Progress | None = None) -> MonteCarloResult:
    """Random configurations times random model mass errors (see the module docstring).

    Args:
        setup: Robot, tasks, controller (the simplified one, usually) and the centre
            configuration ``setup.q``; ``setup.v`` is the velocity at every sample.
        samples: Number of samples.
        spread: Standard deviation of the joint-angle offsets [rad].
        mass_sigma: Relative standard deviation of each link's model mass.
        seed: Seed of the sample draw.
        executor: As for :func:`ffct.analysis.sweeps.mass_sweep`.
        progress: ``progress(done_samples, samples)``, as samples complete.

    Raises:
        AnalysisError: Non-positive samples or negative spreads.
    """
    if samples < 1 or spread < 0 or not 0 <= mass_sigma < 0.5:
        raise AnalysisError(f"need samples >= 1, spread >= 0 and 0 <= mass_sigma < 0.5, got "
                            f"{samples}, {spread}, {mass_sigma}")
    robot = setup.robot
    rng = np.random.default_rng(seed)
    offsets = np.zeros((samples, robot.nv))
    offsets[:, robot.joint_v] = spread * rng.standard_normal((samples, robot.n_joints))
    qs = np.array([pin.integrate(robot.model, setup.q, d) for d in offsets])
    factors = np.clip(1.0 + mass_sigma * rng.standard_normal((samples, robot.model.njoints - 1)),
                      1e-3, None)
    ex = as_executor(executor)
    index = chunk(list(range(samples)), ex)
    parts = ex.map(_run, [(setup, qs[i], factors[i]) for i in index],
                   chunk_progress(progress, index))
    t_all = np.concatenate(parts, axis=1)
    return MonteCarloResult(setup.labels, qs, factors, t_all[0], t_all[1], t_all[2],
                            float(spread), float(mass_sigma), int(seed))
