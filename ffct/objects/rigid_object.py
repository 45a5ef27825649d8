"""A rigid object to be grasped: mass, centre of mass and inertia in the object frame."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ffct.errors import InvalidMassError
from ffct.robot import check_inertia


def _as_vec3(x: object, what: str) -> np.ndarray:
    arr = np.asarray(x, dtype=float).reshape(-1)
    if arr.size == 2:
        arr = np.r_[arr, 0.0]
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InvalidMassError(f"{what}: expected a finite 2- or 3-vector, got {x!r}")
    return arr


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=float)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True)
class RigidObject:
    """A rigid object to be grasped.

    Attributes:
        mass: Mass [kg], positive.
        com: Centre of mass in the object frame [m], (3,) (a 2-vector gets z = 0).
        inertia: Rotational inertia about the centre of mass, object-frame axes
            [kg m^2], (3, 3) symmetric positive semi-definite; a scalar ``I`` means
            ``I`` about every axis (a planar object's z inertia, kept valid in 3D).
            Default: a point mass.
        name: Name of the object frame in the system model.

    Raises:
        InvalidMassError: Non-positive or non-finite mass, or an invalid inertia.
    """

    mass: float
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    name: str = "object"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InvalidMassError(f"object name must be a non-empty string, got {self.name!r}")
        try:
            mass = float(self.mass)
        except (TypeError, ValueError):
            raise InvalidMassError(f"object '{self.name}': mass must be a number, got "
                                   f"{self.mass!r}") from None
        inertia = np.asarray(self.inertia, dtype=float)
        if inertia.ndim == 0:
            inertia = float(inertia) * np.eye(3)
        check_inertia(f"object '{self.name}'", mass, inertia, strict=False)
        object.__setattr__(self, "mass", mass)
        object.__setattr__(self, "com", _frozen(_as_vec3(self.com, f"object '{self.name}' com")))
        object.__setattr__(self, "inertia", _frozen(inertia))

    @classmethod
    def box(cls, mass: float, size: Sequence[float], com: Sequence[float] = (0.0, 0.0, 0.0),
            name: str = "object") -> RigidObject:
        """A uniform solid box, edges ``size = (a, b, c)`` [m] along the object axes.

        Its inertia about the centre of mass is ``m (b^2 + c^2) / 12`` etc.
        """
        a, b, c = (float(s) for s in size)
        if not all(math.isfinite(s) and s >= 0.0 for s in (a, b, c)):
            raise InvalidMassError(f"object '{name}': box edges must be >= 0, got {size!r}")
        inertia = float(mass) / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
        return cls(mass, np.asarray(com, float), inertia, name)

    def spatial_inertia(self) -> pin.Inertia:
        """The object's spatial inertia in the object frame."""
        return pin.Inertia(self.mass, self.com.copy(), self.inertia.copy())

    def scaled(self, factor: float) -> RigidObject:
        """The same object with mass and inertia multiplied by ``factor``."""
        return RigidObject(self.mass * factor, self.com, self.inertia * factor, self.name)


