"""The units of a controller's rows and columns, and the scales that remove them.

The solves judge conditioning on a nondimensional system (:mod:`ffct.solve.dense`):
every column multiplied by :func:`column_scale`, every row by :func:`row_scale`,
both built from the robot's :func:`characteristic_mass` and
:func:`characteristic_length`. A change of the unit of mass or of length then
changes nothing the solves factor.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

__all__ = ["characteristic_length", "characteristic_mass", "column_scale", "row_scale"]

#: Joint types whose velocity coordinates are all translations [m/s].
_LINEAR_JOINTS = frozenset({"JointModelPX", "JointModelPY", "JointModelPZ",
                            "JointModelPrismaticUnaligned", "JointModelTranslation"})
#: Joint types whose first velocity coordinates are translations: how many.
_LINEAR_LEADING = {"JointModelFreeFlyer": 3, "JointModelPlanar": 2}


def characteristic_length(model: pin.Model) -> float:
    """The radius of gyration of the whole model about its centre of mass [m].

    ``sqrt(trace(I_G) / (2 m))`` at the neutral configuration, with ``I_G`` the
    rotational inertia of every body together about the common centre of mass (a
    point mass at distance d gives d). Scaling every length by ``L`` scales it by
    ``L``; scaling every mass by the same factor leaves it unchanged. 1 m for a model
    without rotational inertia.
    """
    data = model.createData()
    pin.ccrba(model, data, pin.neutral(model), np.zeros(model.nv))
    mass = float(data.Ig.mass)
    trace = float(np.trace(data.Ig.inertia))
    length = math.sqrt(trace / (2.0 * mass)) if mass > 0.0 and trace > 0.0 else 1.0
    return length if math.isfinite(length) and length > 0.0 else 1.0


def characteristic_mass(model: pin.Model) -> float:
    """The total mass of the model [kg] (1 kg if it has none)."""
    mass = float(sum(inertia.mass for inertia in model.inertias))
    return mass if math.isfinite(mass) and mass > 0.0 else 1.0


def column_scale(model: pin.Model, length: float | None = None) -> np.ndarray:
    """The solves' constant column scale (nv,): the characteristic length on linear columns.

    Linear columns (a body's translation, prismatic joints) are accelerations in
    [m/s^2], angular ones in [rad/s^2]; with ``l`` = :func:`characteristic_length`
    (or ``length``) column ``j`` is multiplied by ``l`` if it is linear, 1 otherwise
    (:mod:`ffct.solve.dense`), which makes every column [rad/s^2]-like.
    """
    scale = np.ones(model.nv)
    length = characteristic_length(model) if length is None else length
    for j in range(1, model.njoints):
        joint = model.joints[j]
        kind = joint.shortname()
        start = joint.idx_v
        if kind in _LINEAR_JOINTS:
            scale[start: start + joint.nv] = length
        elif kind in _LINEAR_LEADING:
            scale[start: start + _LINEAR_LEADING[kind]] = length
    return scale


def row_scale(rows: Sequence[int], length: float, mass: float | None = None) -> np.ndarray:
    """The solves' constant factors of rows that select from a 6D motion (or momentum).

    ``rows`` index a 6D quantity, linear (0, 1, 2) then angular (3, 4, 5). Acceleration
    rows (``mass`` None: task and closure rows [m/s^2], [rad/s^2]) get ``1 / l`` when
    linear and 1 when angular; momentum-rate rows ([kg m/s^2], [kg m^2/s^2]) get
    ``1 / (m l)`` and ``1 / (m l^2)``. With :func:`column_scale` every entry of the
    scaled matrix is then dimensionless (:mod:`ffct.solve.dense`).
    """
    linear = np.asarray(rows, dtype=int) < 3
    if mass is None:  # [m/s^2] and [rad/s^2], against columns scaled to [rad/s^2]
        return np.where(linear, 1.0 / length, 1.0)
    return np.where(linear, 1.0 / (mass * length), 1.0 / (mass * length * length))
