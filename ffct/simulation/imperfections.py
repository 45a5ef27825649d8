"""Imperfections of a real robot, each optional and off by default.

The paper attributes its ~5 mm peak-to-peak endpoint error to "spring forces in the
joints due to wiring and tubing and ... sensor limitations" (vision resolution 4 mm
in one axis and 10 mm in the other). These model them, plus the usual suspects:

- controller mass and inertia errors (the controller's model is scaled);
- position sensing quantised to a grid and noise (the body position from vision;
  joint angles from RVDTs are exact unless ``angle_noise`` is set);
- joint springs about the initial angles, viscous and Coulomb friction (plant side);
- actuator torque limits (the plant saturates the commanded torque);
- a control delay of one sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from ffct.errors import ConfigurationError, suggestion
from ffct.robot import Robot

#: The paper's vision resolution: 4 mm in x, 10 mm in y [m].
PAPER_QUANTIZATION = (0.004, 0.010)
#: Largest relative error of the controller's masses (a factor of 1001: beyond, a unit slip).
MAX_MASS_ERROR = 1e3


@dataclass(frozen=True)
class Imperfections:
    """What differs between the controller's world and the real one.

    Attributes:
        mass_error: Relative error of every mass and inertia in the controller's model
            (0.01: the controller believes every link is 1% heavier).
        quantization: Sensing grid of the body position in world x, y (and z) [m],
            e.g. :data:`PAPER_QUANTIZATION`; ``None`` for exact sensing. The grid's
            origin is drawn at random (from ``seed``): a camera is not aligned with the
            robot's start.
        position_noise: Standard deviation of body-position noise [m].
        angle_noise: Standard deviation of joint and body angle noise [rad].
        rate_noise: Standard deviation of velocity noise [rad/s or m/s].
        spring: Joint stiffness about the initial angles [N m/rad] (wiring, tubing).
        viscous: Viscous joint friction [N m s/rad].
        coulomb: Coulomb joint friction [N m] (smoothed over 0.01 rad/s).
        torque_limit: Actuator saturation [N m], scalar; ``None`` for none.
        delay: Apply each control output one control sample late.
        seed: Seed of the sensor noise.
    """

    mass_error: float = 0.0
    quantization: tuple[float, ...] | None = None
    position_noise: float = 0.0
    angle_noise: float = 0.0
    rate_noise: float = 0.0
    spring: float = 0.0
    viscous: float = 0.0
    coulomb: float = 0.0
    torque_limit: float | None = None
    delay: bool = False
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("position_noise", "angle_noise", "rate_noise", "spring", "viscous",
                     "coulomb"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigurationError(f"Imperfections.{name}", f"must be >= 0, got {value}")
        if not (math.isfinite(self.mass_error) and -1 < self.mass_error <= MAX_MASS_ERROR):
            raise ConfigurationError("Imperfections.mass_error", "must be > -1 and <= "
                                     f"{MAX_MASS_ERROR:g} (a relative error), got "
                                     f"{self.mass_error}")
        if self.quantization is not None and not (
                isinstance(self.quantization, (tuple, list)) and 1 <= len(self.quantization) <= 3
                and all(math.isfinite(s) and s > 0 for s in self.quantization)):
            raise ConfigurationError("Imperfections.quantization", "grid steps must be 1 to 3 "
                                     f"finite positive lengths [m] (x, y, z), got "
                                     f"{self.quantization}; None for exact sensing")
        if self.torque_limit is not None and not (
                isinstance(self.torque_limit, (int, float)) and math.isfinite(self.torque_limit)
                and self.torque_limit > 0):
            raise ConfigurationError("Imperfections.torque_limit", "must be a finite positive "
                                     f"torque [N m], got {self.torque_limit!r}; None for no "
                                     "limit")
        if not isinstance(self.delay, bool):
            raise ConfigurationError("Imperfections.delay", f"must be True or False, got "
                                     f"{self.delay!r}")
        if (not isinstance(self.seed, (int, np.integer)) or isinstance(self.seed, bool)
                or self.seed < 0):
            raise ConfigurationError("Imperfections.seed", f"must be an integer >= 0 (numpy's "
                                     f"random generators take no negative seed), got "
                                     f"{self.seed!r}")

    @property
    def any(self) -> bool:
        """Whether anything differs from the ideal."""
        return self != Imperfections(seed=self.seed)

    def controller_robot(self, robot: Robot) -> Robot:
        """The controller's (mis-)model of ``robot``."""
        if self.mass_error == 0.0:
            return robot
        k = 1.0 + self.mass_error
        return robot.with_scaled_masses(body=k if robot.base != "fixed" else 1.0, arms=k,
                                        payload=k)

    def describe(self) -> str:
        """One line for logs and plots, e.g. ``"sensing 4x10 mm, springs 0.3 N m/rad"``."""
        parts = []
        if self.mass_error:
            parts.append(f"mass error {100 * self.mass_error:+.3g}%")
        if self.quantization:
            parts.append("sensing " + "x".join(f"{1e3 * s:g}" for s in self.quantization)
                         + " mm")
        if self.position_noise:
            parts.append(f"position noise {1e3 * self.position_noise:g} mm")
        if self.angle_noise:
            parts.append(f"angle noise {self.angle_noise:g} rad")
        if self.rate_noise:
            parts.append(f"rate noise {self.rate_noise:g}")
        if self.spring:
            parts.append(f"springs {self.spring:g} N m/rad")
        if self.viscous or self.coulomb:
            parts.append(f"friction {self.viscous:g} N m s/rad, {self.coulomb:g} N m")
        if self.torque_limit:
            parts.append(f"torque limit {self.torque_limit:g} N m")
        if self.delay:
            parts.append("one-sample delay")
        return ", ".join(parts) or "none"


#: Named sets, combinable on the command line (``--imperfections sensing,springs``).
PRESETS: dict[str, Imperfections] = {
    "none": Imperfections(),
    "mass": Imperfections(mass_error=0.01),
    "sensing": Imperfections(quantization=PAPER_QUANTIZATION),
    "noise": Imperfections(position_noise=0.001, rate_noise=0.002),
    # a few mm of endpoint error on the Table 1 robot by themselves, as the paper's
    # "spring forces in the joints due to wiring and tubing"
    "springs": Imperfections(spring=0.03, viscous=0.005, coulomb=0.002),
    "limits": Imperfections(torque_limit=5.0),
    "delay": Imperfections(delay=True),
}
PRESETS["paper"] = replace(PRESETS["sensing"], spring=PRESETS["springs"].spring,
                           viscous=PRESETS["springs"].viscous,
                           coulomb=PRESETS["springs"].coulomb)


def combine(names: str | list[str]) -> Imperfections:
    """Merge named presets (comma-separated or a list); later ones override.

    Raises:
        ConfigurationError: An unknown preset name (the message lists them).
    """
    items = [str(n).strip() for n in (names.split(",") if isinstance(names, str) else names)]
    if not items or not all(items):
        raise ConfigurationError("imperfections", f"{names!r} has an empty preset name; presets "
                                 f"are: {', '.join(PRESETS)} (comma-separated)")
    out = Imperfections()
    default = Imperfections()
    for name in items:
        if name not in PRESETS:
            raise ConfigurationError("imperfections", f"unknown preset '{name}'; "
                                     f"{suggestion(name, PRESETS)}presets are: "
                                     f"{', '.join(PRESETS)}")
        preset = PRESETS[name]
        changes = {f: getattr(preset, f) for f in preset.__dataclass_fields__
                   if getattr(preset, f) != getattr(default, f)}
        out = replace(out, **changes)
    return out


@dataclass
class Sensor:
    """Turns the true state into what the controller sees.

    The body position is quantised (and noisy) as a vision system would report it;
    angles and rates get optional noise. Velocities are otherwise exact (a rate gyro
    and differentiated encoders, filtered).
    """

    robot: Robot
    imperfections: Imperfections
    rng: np.random.Generator = field(init=False)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.imperfections.seed)
        base = self.robot.base
        self._pos = {"free-flyer": [0, 1, 2], "planar": [0, 1], "fixed": []}[base]
        self._exact = not any((self.imperfections.quantization,
                               self.imperfections.position_noise,
                               self.imperfections.angle_noise, self.imperfections.rate_noise))
        self._steps = self._offset = None
        if self.imperfections.quantization and self._pos:
            self._steps = np.resize(np.asarray(self.imperfections.quantization, float),
                                    len(self._pos))
            self._offset = self.rng.uniform(0.0, 1.0, len(self._pos)) * self._steps

    @property
    def grid_steps(self) -> np.ndarray | None:
        """Sensing grid step per body position axis [m] (None: not quantised)."""
        return None if self._steps is None else self._steps.copy()

    @property
    def grid_offset(self) -> np.ndarray | None:
        """Origin of the sensing grid per body position axis [m], drawn from the seed."""
        return None if self._offset is None else self._offset.copy()

    @property
    def draws(self) -> int:
        """Standard normal draws per measurement (0: no noise).

        In the order :meth:`apply` reads them: the body position's noise, the joint
        angles' then the body angle's, the velocities'.
        """
        imp, base = self.imperfections, self.robot.base
        angle = self.robot.n_joints + {"planar": 1, "free-flyer": 3}.get(base, 0)
        return ((len(self._pos) if imp.position_noise else 0)
                + (angle if imp.angle_noise else 0) + (self.robot.nv if imp.rate_noise else 0))

    def measure(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The measured ``(q, v)``, its noise drawn from :attr:`rng`."""
        if self._exact:
            return q, v
        return self.apply(q, v, self.rng.standard_normal(self.draws))

    def apply(self, q: np.ndarray, v: np.ndarray,
              draws: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The measured ``(q, v)`` for given standard normal draws (:attr:`draws` of them).

        One call of ``rng.standard_normal(n)`` gives the numbers that separate calls of
        ``rng.normal(0, sigma)`` for each part would, scaled: a run's draws can be made
        up front (the compiled loop, :mod:`ffct.simulation.compiled`).
        """
        if self._exact:
            return q, v
        imp, q_m, v_m = self.imperfections, q.copy(), v.copy()
        d = 0
        if self._pos:
            pos = q_m[self._pos]
            if imp.position_noise:
                pos = pos + imp.position_noise * draws[:len(pos)]
                d = len(pos)
            if self._steps is not None:
                pos = np.round((pos - self._offset) / self._steps) * self._steps + self._offset
            q_m[self._pos] = pos
        if imp.angle_noise:
            nb, nj = self.robot.body_nv, self.robot.n_joints
            noise = np.zeros(self.robot.nv)
            noise[nb:] = imp.angle_noise * draws[d:d + nj]
            d += nj
            if self.robot.base == "planar":
                noise[2] = imp.angle_noise * draws[d]
                d += 1
            elif self.robot.base == "free-flyer":
                noise[3:6] = imp.angle_noise * draws[d:d + 3]
                d += 3
            q_m = pin.integrate(self.robot.model, q_m, noise)
        if imp.rate_noise:
            v_m += imp.rate_noise * draws[d:d + self.robot.nv]
        return q_m, v_m


class JointDisturbance:
    """Spring and friction torques of the plant's joints (wiring and tubing).

    ``tau_dist = -k (q - q0) - c qdot - f tanh(qdot / 0.01)`` on every actuated
    joint (not on ``passive`` ones), about the angles ``q0`` at the start of the run.
    """

    def __init__(self, robot: Robot, imperfections: Imperfections, q0: np.ndarray,
                 passive: np.ndarray | None = None) -> None:
        self.nb = robot.body_nv
        self.robot = robot
        self.k = imperfections.spring
        self.c = imperfections.viscous
        self.f = imperfections.coulomb
        self.q0 = q0.copy()
        self.active = bool(self.k or self.c or self.f)
        # joints without wiring (a grasp's passive pin) get no spring or friction
        self.mask = np.ones(robot.n_joints)
        if passive is not None and len(passive):
            self.mask[np.asarray(passive) - self.nb] = 0.0

    def potential(self, q: np.ndarray) -> float:
        """Energy stored in the springs ``1/2 k sum (q - q0)^2`` at ``q`` [J]."""
        if not self.k:
            return 0.0
        dq = pin.difference(self.robot.model, self.q0, q)[self.nb:]
        return 0.5 * self.k * float(self.mask @ (dq * dq))

    def torque(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Disturbance torques (n_joints,) at the state ``(q, v)``."""
        dq = pin.difference(self.robot.model, self.q0, q)[self.nb:]
        w = v[self.nb:]
        return self.mask * (-self.k * dq - self.c * w - self.f * np.tanh(w / 0.01))
