"""Configuration and velocity vectors of a Pinocchio model: sizes and checks.

:class:`StateSpace` gives every object that owns a ``pin.Model`` (a robot, a robot
holding an object, a closed-chain plant) the same ``nq``, ``nv``, ``check_q`` and
``check_v``. A configuration must be finite, of size ``nq``, and every block that
Pinocchio stores as a unit vector must have unit norm (within
:data:`UNIT_NORM_TOL`): the quaternion of a free-flyer or spherical joint, the
(cos, sin) pair of a planar joint or of an unbounded (continuous) revolute joint.
Pinocchio does not check this, and a non-unit quaternion silently scales the
rotation it stands for (and so every torque computed from it).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin

from ffct.errors import ConfigurationError

#: Largest accepted deviation of a quaternion's or (cos, sin) pair's norm from 1.
UNIT_NORM_TOL = 1e-6

# joint type -> (offset of the unit block in the joint's q, its size, what it is)
_UNIT_BLOCKS = {
    "JointModelFreeFlyer": (3, 4, "quaternion"),
    "JointModelSpherical": (0, 4, "quaternion"),
    "JointModelPlanar": (2, 2, "(cos, sin)"),
    "JointModelRUBX": (0, 2, "(cos, sin)"),
    "JointModelRUBY": (0, 2, "(cos, sin)"),
    "JointModelRUBZ": (0, 2, "(cos, sin)"),
    "JointModelRevoluteUnboundedUnaligned": (0, 2, "(cos, sin)"),
}


@dataclass(frozen=True)
class UnitBlock:
    """Entries of q that must form a unit vector.

    Attributes:
        start: First index in q.
        stop: One past the last index in q.
        label: What the entries are, for messages (``"the body orientation
            quaternion q[3:7]"``).
    """

    start: int
    stop: int
    label: str


def unit_blocks(model: pin.Model) -> tuple[UnitBlock, ...]:
    """The blocks of q that Pinocchio stores as unit vectors, in q order."""
    blocks = []
    for j in range(1, model.njoints):
        kind = _UNIT_BLOCKS.get(model.joints[j].shortname())
        if kind is None:
            continue
        offset, size, what = kind
        start = model.idx_qs[j] + offset
        span = f"q[{start}:{start + size}]"
        owner = ("the body orientation" if j == 1 and model.parents[j] == 0
                 and model.joints[j].shortname() in ("JointModelFreeFlyer", "JointModelPlanar")
                 else f"joint '{model.names[j]}'")
        blocks.append(UnitBlock(start, start + size, f"{owner} {what} {span}"))
    return tuple(blocks)


def as_vector(x: object, size: int, what: str) -> np.ndarray:
    """``x`` as a finite float vector of length ``size`` (a list, tuple or array).

    Raises:
        ConfigurationError: Not numeric, wrong shape, or NaN/infinite entries
            (the message lists their indices).
    """
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigurationError(what, f"not a numeric vector ({exc})") from None
    if arr.ndim != 1 or arr.shape[0] != size:
        raise ConfigurationError(what, f"expected shape ({size},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = np.flatnonzero(~np.isfinite(arr)).tolist()
        raise ConfigurationError(what, f"entries {bad} are NaN or infinite")
    return arr


class StateSpace:
    """Mixin for classes with a ``model: pin.Model``: state sizes and checks.

    The model's joint structure must not change after the first call to
    :meth:`check_q` (the unit-norm blocks are computed once).
    """

    model: pin.Model

    @property
    def nq(self) -> int:
        """Size of the configuration vector q."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Size of the velocity vector v (the number of generalized speeds n)."""
        return self.model.nv

    @cached_property
    def unit_blocks(self) -> tuple[UnitBlock, ...]:
        """Blocks of q that must have unit norm (see :func:`unit_blocks`)."""
        return unit_blocks(self.model)

    def check_q(self, q: object, what: str = "q") -> np.ndarray:
        """``q`` as a float array, after checking its size, finiteness and unit blocks.

        Args:
            q: A configuration: array, list or tuple of ``nq`` numbers.
            what: Name of the argument, for messages.

        Returns:
            ``q`` as a float array (not a copy if it already is one).

        Raises:
            ConfigurationError: Wrong size, NaN or infinite entries (listed), or a
                quaternion or (cos, sin) pair whose norm is off 1 by more than
                :data:`UNIT_NORM_TOL` (the message names the entries and the norm).
        """
        arr = as_vector(q, self.nq, what)
        for block in self.unit_blocks:
            part = arr[block.start:block.stop]
            norm = float(np.sqrt(part @ part))
            if abs(norm - 1.0) > UNIT_NORM_TOL:
                values = ", ".join(f"{x:.6g}" for x in part)
                raise ConfigurationError(
                    what, f"{block.label} must have unit norm (tolerance {UNIT_NORM_TOL:g}), "
                    f"got norm {norm:.6g} from ({values}); normalize it")
        return arr

    def check_v(self, v: object, what: str = "v") -> np.ndarray:
        """``v`` (or an acceleration) as a finite float array of size ``nv``.

        Raises:
            ConfigurationError: Wrong size, or NaN or infinite entries.
        """
        return as_vector(v, self.nv, what)
