"""Checks of a closed-loop run: gains, the sampled loop, divergence, saturation.

The rule for what is refused, what is warned about and what stops a run:

- **Refused** when the object is built (:class:`~ffct.errors.ConfigurationError`):
  values that are invalid whatever the robot — non-finite numbers, ``Kp <= 0`` or
  ``Kv <= 0`` (the PD loop is then unstable or undamped even on an exact model),
  non-positive rates, durations, torque limits or sensing steps.
- **Warned about** before the run (:class:`~ffct.errors.SampledLoopWarning`): valid
  gains that the zero-order hold at the control rate makes unstable even on an exact
  model (see :func:`sampled_pd_spectral_radius`). The run goes on, since a short run
  may end before the error grows; the divergence check stops it if it diverges.
- **Stopped** during the run (:class:`~ffct.errors.SimulationDivergedError`): the
  tracking error grows without bound, or energy appears that the actuators did not
  supply (:class:`DivergenceCriterion`); non-finite states always stop a run.
- **Warned about** after the run (:class:`~ffct.errors.SaturationWarning`): an
  actuator saturated in more than :data:`SATURATION_WARNING_FRACTION` of the control
  samples; the computed torque then no longer linearizes the loop. The fractions are
  in :attr:`~ffct.simulation.simulator.Metrics.saturation`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ffct.errors import ConfigurationError
from ffct.feedback import check_gains
from ffct.robot import Robot

__all__ = ["DEFAULT_DIVERGENCE", "SATURATION_WARNING_FRACTION", "Divergence",
           "DivergenceCriterion", "DivergenceWatch", "Watched", "actuated_names",
           "check_gains", "sampled_pd_spectral_radius", "saturation_fractions"]

#: Fraction of control samples with a saturated actuator above which a run warns.
SATURATION_WARNING_FRACTION = 0.05


def sampled_pd_spectral_radius(kp: float, kv: float, control_rate: float,
                               delay: bool = False) -> float:
    """Spectral radius of one task row's PD loop, sampled with a zero-order hold.

    On an exact computed-torque loop every task row is a double integrator
    ``e'' = u`` whose input ``u = -kp e - kv e'`` is computed at the control instants
    and held for ``T = 1 / control_rate``; with ``delay`` it is applied one sample
    late. Per period ``x+ = A x + B u`` with ``A = [[1, T], [0, 1]]``,
    ``B = [T^2/2, T]``. The loop is stable exactly when the radius is below 1
    (the paper's 100 / 22 at 60 Hz: 0.90; at 10 Hz: 1.26).

    Args:
        kp: Position gain [1/s^2].
        kv: Velocity gain [1/s].
        control_rate: [Hz].
        delay: Apply each output one sample late.
    """
    t = 1.0 / control_rate
    a = np.array([[1.0, t], [0.0, 1.0]])
    b = np.array([[t * t / 2.0], [t]])
    k = np.array([[kp, kv]])
    if delay:  # state (e, e', u_previous)
        m = np.block([[a, b], [-k, np.zeros((1, 1))]])
    else:
        m = a - b @ k
    return float(np.abs(np.linalg.eigvals(m)).max())


@dataclass(frozen=True)
class DivergenceCriterion:
    """When a closed-loop run counts as diverged.

    Two criteria, either stops a run:

    - **Tracking error growth.** For every monitored frame with a reference, the
      position error norm [m] and the orientation error angle [rad] are watched over
      consecutive windows of ``window`` seconds. A window *grows* when its largest
      error is at least ``growth`` times the running envelope (the largest error of
      all earlier windows; the first window never grows). The run diverges when
      ``windows`` consecutive windows grow and the last one's largest error exceeds
      the floor (``position_floor``, ``orientation_floor``). Windows that end
      before ``start`` set the envelope but never grow: errors rise from zero while
      the reference spins up and the springs wind up (polynomially, so by large
      ratios at first). Exponential growth keeps a constant ratio per window and is
      caught; bounded errors, steps (a sensing grid crossed) and start-up
      transients are not, and neither is growth slower than ``growth`` per window
      (within one run it cannot be told from a slow build-up of a bounded error).
      Defaults: 0.5 s windows, x2, 3 windows (so x8 in 1.5 s), from 1 s on, floors
      1 mm and 5 mrad. A PD loop that the sampling makes unstable grows far
      faster (the paper's gains at 10 Hz: x3 per 0.5 s).
    - **Energy from nowhere.** The mechanical energy (the plant's, plus the joint
      springs' potential) may grow only by the actuator work: friction only
      dissipates. The run diverges when ``E - E0 - W`` exceeds ``energy_tolerance``
      times the energy scale (largest ``|E|`` plus largest ``|E - E0|`` plus the
      gross actuator work so far) and ``energy_floor``. This catches an unstable
      integration; it is skipped when a body wrench (thrusters) does work the
      simulator does not count.

    Attributes:
        window: Window length [s] (at least 3 control samples are used).
        growth: Growth factor per window, > 1.
        windows: Consecutive growing windows that make a divergence, >= 1.
        start: Windows ending before this time never grow [s].
        position_floor: Position errors below this never count [m].
        orientation_floor: Orientation errors below this never count [rad].
        energy_tolerance: Unexplained energy, as a fraction of the energy scale.
        energy_floor: Unexplained energy below this never counts [J].
    """

    window: float = 0.5
    growth: float = 2.0
    windows: int = 3
    start: float = 1.0
    position_floor: float = 1e-3
    orientation_floor: float = 5e-3
    energy_tolerance: float = 0.1
    energy_floor: float = 1e-6

    def __post_init__(self) -> None:
        checks = (("window", self.window > 0), ("growth", self.growth > 1),
                  ("windows", isinstance(self.windows, int) and self.windows >= 1),
                  ("start", self.start >= 0),
                  ("position_floor", self.position_floor >= 0),
                  ("orientation_floor", self.orientation_floor >= 0),
                  ("energy_tolerance", self.energy_tolerance > 0),
                  ("energy_floor", self.energy_floor >= 0))
        for name, ok in checks:
            value = getattr(self, name)
            if not (ok and math.isfinite(value)):
                raise ConfigurationError(f"DivergenceCriterion.{name}", "need window > 0, "
                                         "growth > 1, an integer windows >= 1, start >= 0, "
                                         "floors >= 0 and energy_tolerance > 0, all finite; "
                                         f"got {value!r}")


#: The default criterion (0.5 s windows, x2, 3 windows from 1 s, floors 1 mm, 5 mrad).
DEFAULT_DIVERGENCE = DivergenceCriterion()


@dataclass(frozen=True)
class Divergence:
    """A detected divergence: when, what, and why (see :class:`DivergenceCriterion`)."""

    time: float
    quantity: str
    value: float
    reason: str


@dataclass(frozen=True)
class Watched:
    """One watched tracking quantity: its name, floor, and display unit."""

    name: str
    floor: float
    unit: str
    scale: float  # display value = scale * SI value


class DivergenceWatch:
    """Applies a :class:`DivergenceCriterion` to one run, sample by sample.

    Args:
        criterion: The criterion.
        control_rate: Samples per second [Hz].
        quantities: The tracking quantities, in the order :meth:`update` gets them.
        energy: Whether to apply the energy criterion.
    """

    def __init__(self, criterion: DivergenceCriterion, control_rate: float,
                 quantities: Sequence[Watched], energy: bool) -> None:
        self.criterion = criterion
        self.quantities = tuple(quantities)
        self.samples = max(3, round(criterion.window * control_rate))
        self.window = self.samples / control_rate  # [s]
        self.energy = energy
        n = len(self.quantities)
        # plain lists: a few numbers per control sample, cheaper than numpy calls
        self._current = [0.0] * n
        self._envelope = [0.0] * n
        self._streak = [0] * n
        self._from = [0.0] * n  # the envelope when the current streak began
        self._count = 0
        self._e0: float | None = None
        self._peak = 0.0
        self._spread = 0.0
        self._gross = 0.0
        self._work = 0.0

    def update(self, t: float, errors: Sequence[float], energy: float,
               work: float) -> Divergence | None:
        """Take the sample at time ``t`` [s]; returns the divergence, if any.

        Args:
            t: Time [s].
            errors: The tracking quantities at ``t`` (SI units).
            energy: Mechanical energy [J] (springs included).
            work: Actuator work done so far [J].
        """
        c = self.criterion
        current = self._current
        finite = math.isfinite(energy)
        for i, e in enumerate(errors):
            if not math.isfinite(e):
                return Divergence(t, self.quantities[i].name, math.nan, "is not finite")
            if e > current[i]:
                current[i] = e
        if not finite:
            return Divergence(t, "mechanical energy", math.nan, "is not finite")
        if self.energy:
            if self._e0 is None:
                self._e0 = energy
            self._gross += abs(work - self._work)
            self._work = work
            self._peak = max(self._peak, abs(energy))
            self._spread = max(self._spread, abs(energy - self._e0))
            excess = energy - self._e0 - work
            scale = self._peak + self._spread + self._gross
            if excess > c.energy_tolerance * scale and excess > c.energy_floor:
                return Divergence(t, "mechanical energy", excess,
                                  f"exceeds what the actuators supplied by {excess:.3g} J "
                                  f"({excess / scale:.1%} of the run's energy scale "
                                  f"{scale:.3g} J; tolerance {c.energy_tolerance:.0%}): "
                                  "the integration is unstable")
        if not self.quantities:
            return None
        self._count += 1
        if self._count < self.samples:
            return None
        self._count = 0
        found = None
        counts = t >= c.start - 1e-9  # this window may grow
        for i, q in enumerate(self.quantities):
            cur, env = current[i], self._envelope[i]
            if counts and env > 0 and cur >= c.growth * env:
                if self._streak[i] == 0:
                    self._from[i] = env
                self._streak[i] += 1
            else:
                self._streak[i] = 0
            if found is None and self._streak[i] >= c.windows and cur >= q.floor:
                n = self._streak[i]
                found = Divergence(
                    t, q.name, cur,
                    f"grew from {q.scale * self._from[i]:.3g} {q.unit} to "
                    f"{q.scale * cur:.3g} {q.unit} in {n * self.window:.3g} s (at least "
                    f"x{c.growth:g} its running maximum in each of {n} consecutive "
                    f"{self.window:.3g} s windows; floor {q.scale * q.floor:.3g} {q.unit})")
            self._envelope[i] = max(env, cur)
            current[i] = 0.0
        return found


def actuated_names(robot: Robot) -> tuple[str, ...]:
    """A name per actuated velocity coordinate (a tau column), in v order."""
    model = robot.model
    names: list[str] = []
    for j in range(robot.body_joint_id + 1, model.njoints):
        nv = model.joints[j].nv
        names += [model.names[j]] if nv == 1 else [f"{model.names[j]}[{i}]" for i in range(nv)]
    return tuple(names)


def saturation_fractions(tau: np.ndarray, tau_commanded: np.ndarray) -> np.ndarray:
    """Fraction of samples in which each actuator saturated (applied != commanded).

    Args:
        tau: Applied torques, (N, n_joints).
        tau_commanded: Commanded torques before saturation, (N, n_joints).
    """
    if tau.shape != tau_commanded.shape:
        raise ConfigurationError("tau_commanded", f"shape {tau_commanded.shape} differs from "
                                 f"the applied torques' {tau.shape}")
    if tau.shape[0] == 0:
        return np.zeros(tau.shape[1])
    return np.mean(tau != tau_commanded, axis=0)

