"""What the peer controllers share: their result, their errors, the URDF they load, the solve.

A peer is a full-order controller of a free-flying robot written on another
toolkit's kernels (SPART, Drake), in that toolkit's own coordinates, with the
semantics of :class:`~ffct.controllers.FullOrderController`: no external wrench on
the body (zero momentum rate), the desired endpoint accelerations exactly, and for
a redundant task set the joint accelerations closest to ``-kv * joint velocities``.
The body columns are eliminated through the body rows of the equations of motion,
``H_b qdd_b + H_bm qdd_m + c_b = 0``, which gives the generalized Jacobian of
Umetani and Yoshida, ``J* = J_m - J_b H_b^-1 H_bm`` (:func:`generalized_jacobian_solve`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ffct.errors import FfctError
from ffct.robot import Robot

__all__ = [
    "PeerModelError",
    "PeerResult",
    "PeerUnavailableError",
    "generalized_jacobian_solve",
    "robot_urdf",
]


class PeerUnavailableError(FfctError, ImportError):
    """A peer toolkit is not installed (optional extra ``peers``)."""

    def __init__(self, package: str, reason: str = "") -> None:
        self.package = package
        detail = f" ({reason})" if reason else ""
        super().__init__(f"the {package} peer needs the '{package}' package{detail}: "
                         "pip install 'ffct[peers]'")


class PeerModelError(FfctError, ValueError):
    """A robot the peer cannot model as ffct does (a different URDF, base or joint)."""


@dataclass(frozen=True)
class PeerResult:
    """What one step of a peer controller produced.

    Attributes:
        tau: Joint torques [N m or N], (n_joints,), in ffct's (Pinocchio's) v order.
        accel: Planned generalized accelerations in the peer's own coordinates
            (SPART: ``[u0dot, umdot]``; Drake: its ``vdot``).
        body_force: The generalized force the peer's inverse dynamics leaves on the
            body, in the peer's coordinates (zero up to rounding: no body wrench).
    """

    tau: np.ndarray
    accel: np.ndarray
    body_force: np.ndarray


def robot_urdf(robot: Robot, urdf: str | os.PathLike[str] | None, peer: str) -> Path:
    """The URDF a peer loads: ``urdf``, else the file ffct loaded ``robot`` from.

    Raises:
        PeerModelError: A planar or fixed base, or no such file.
    """
    if robot.base != "free-flyer":
        raise PeerModelError(f"the {peer} peer models free-flyers only; robot "
                             f"'{robot.name}' has base {robot.base!r}")
    path = Path(urdf if urdf is not None else robot.source)
    if not path.is_file():
        raise PeerModelError(f"the {peer} peer loads the robot from its URDF file, but "
                             f"'{path}' is not a file; pass urdf= (robot '{robot.name}' "
                             f"came from: {robot.source or 'unknown'})")
    return path


def check_same_robot(robot: Robot, peer: str, total_mass: float,
                     joint_names: set[str]) -> None:
    """Raise unless the peer's model has ffct's joints and total mass.

    ffct may have changed the model after loading the URDF (payloads, locked joints,
    scaled masses); the peer, which reads the file, would then model another robot.

    Raises:
        PeerModelError: Different moving joints or a different total mass.
    """
    ours = set(robot.joint_names)
    if ours != joint_names:
        raise PeerModelError(
            f"the {peer} model of '{robot.name}' has moving joints "
            f"{sorted(joint_names)}, ffct's robot has {sorted(ours)} (locked joints "
            "or another URDF?)")
    if not np.isclose(total_mass, robot.total_mass, rtol=1e-12, atol=0.0):
        raise PeerModelError(
            f"the {peer} model of '{robot.name}' weighs {total_mass:.9g} kg, ffct's robot "
            f"{robot.total_mass:.9g} kg (payloads or scaled masses are not in the URDF)")


def generalized_jacobian_solve(h_b: np.ndarray, h_bm: np.ndarray, c_b: np.ndarray,
                               j_b: np.ndarray, j_m: np.ndarray, rhs: np.ndarray,
                               x0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Body and joint accelerations with no body force and the task rows met.

    Solves ``H_b qdd_b + H_bm qdd_m + c_b = 0`` and ``J_b qdd_b + J_m qdd_m = rhs``
    through the generalized Jacobian ``J* = J_m - J_b H_b^-1 H_bm``; a redundant
    ``J*`` (fewer rows than joints) takes the solution closest to ``x0``.

    Args:
        h_b: Body block of the mass matrix (nb, nb), in the peer's coordinates.
        h_bm: Body-joint coupling block (nb, n_joints).
        c_b: Body rows of the bias forces (nb,).
        j_b: Task Jacobian, body columns (m, nb).
        j_m: Task Jacobian, joint columns (m, n_joints).
        rhs: Desired task accelerations minus the task drift (m,).
        x0: Preferred joint accelerations for a redundant task set (n_joints,).

    Returns:
        The body accelerations (nb,) and the joint accelerations (n_joints,).
    """
    hb_inv = np.linalg.inv(h_b)
    hb_inv_hbm = hb_inv @ h_bm
    hb_inv_cb = hb_inv @ c_b
    j_star = j_m - j_b @ hb_inv_hbm
    rhs = rhs + j_b @ hb_inv_cb
    if j_star.shape[0] == j_star.shape[1]:
        qdd_m = np.linalg.solve(j_star, rhs)
    else:
        qdd_m = x0 + j_star.T @ np.linalg.solve(j_star @ j_star.T, rhs - j_star @ x0)
    return -(hb_inv_hbm @ qdd_m + hb_inv_cb), qdd_m
