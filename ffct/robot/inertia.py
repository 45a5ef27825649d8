"""Mass-property checks: one rigid body's inertia, and a whole model's mass matrix.

Rules (the same for URDF links, Pinocchio joint bodies, payloads and objects):

- A mass is finite and >= 0; a body that must be able to move on its own (a
  floating robot's body) has a positive mass and a positive-definite inertia.
- A rotational inertia is a finite symmetric 3x3 matrix whose principal moments
  are >= 0 up to rounding (:data:`EIGEN_RTOL` of the largest, or
  :data:`EIGEN_ATOL`): a point mass or a
  thin rod (a zero moment) is allowed; a negative moment is not. The triangle
  inequality of the principal moments is not enforced (CAD exports often break it
  slightly, and it does not make the dynamics ill-posed).
- Massless links are allowed where the dynamics stays well-posed: every moving
  joint must move some mass, i.e. the joint-space mass matrix must be positive
  definite (:func:`check_moving_mass`). A joint is judged by the mass and inertia
  it carries (its subtree), never relative to the body's: a body 1e12 times
  heavier than its arms is valid (the paper's heavy-body limit).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ffct.errors import InvalidMassError, MasslessJointError

#: Relative tolerance on a negative principal moment (rounding in URDF exports).
EIGEN_RTOL = 1e-9
#: Absolute tolerance on a negative principal moment [kg m^2] (values like 1e-35).
EIGEN_ATOL = 1e-15
#: A joint moves no mass when its mass-matrix diagonal is below this fraction of the
#: mass and inertia of the links it carries (its subtree), or when the mass matrix
#: scaled to a unit diagonal has an eigenvalue below this (x its size) along it.
MASSLESS_RTOL = 1e-12


def principal_moments(inertia: np.ndarray) -> np.ndarray:
    """Eigenvalues of a symmetric 3x3 rotational inertia [kg m^2], ascending."""
    return np.linalg.eigvalsh(np.asarray(inertia, dtype=float))


def inertia_problem(inertia: np.ndarray, strict: bool = False,
                    symmetric_only: bool = False) -> str | None:
    """Why ``inertia`` is not a valid rotational inertia, or ``None`` if it is.

    Args:
        inertia: The 3x3 matrix [kg m^2].
        strict: Require positive definite (else positive semi-definite up to
            :data:`EIGEN_RTOL`).
        symmetric_only: Check only that it is a finite symmetric 3x3 matrix.
    """
    inertia = np.asarray(inertia, dtype=float)
    if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
        return "inertia must be a finite 3x3 matrix"
    if not np.allclose(inertia, inertia.T, atol=1e-12 * max(1.0, np.abs(inertia).max())):
        return "inertia matrix is not symmetric"
    if symmetric_only:
        return None
    eig = principal_moments(inertia)
    tol = max(EIGEN_RTOL * float(np.abs(eig).max()), EIGEN_ATOL)
    if (strict and eig.min() <= 0.0) or eig.min() < -tol:
        kind = "positive definite" if strict else "positive semi-definite"
        return (f"inertia must be {kind}; its principal moments are "
                f"{', '.join(f'{e:.4g}' for e in eig)} kg m^2")
    return None


def check_inertia(what: str, mass: float, inertia: np.ndarray, strict: bool = True) -> None:
    """Check a rigid body's mass [kg] (positive, finite) and rotational inertia.

    Args:
        what: The body, for messages ("payload 'p'").
        mass: Its mass [kg].
        inertia: Its rotational inertia about its centre of mass [kg m^2], (3, 3).
        strict: Require a positive-definite inertia (else semi-definite).

    Raises:
        InvalidMassError: A non-positive or non-finite mass, or an invalid inertia.
    """
    if not (np.isfinite(mass) and mass > 0.0):
        raise InvalidMassError(f"{what}: mass must be positive and finite, got {mass!r} kg")
    problem = inertia_problem(inertia, strict)
    if problem:
        raise InvalidMassError(f"{what}: {problem}")


def make_inertia(mass: float, lever: np.ndarray, rotational: np.ndarray) -> pin.Inertia:
    """A ``pin.Inertia`` from mass [kg], centre of mass [m] and rotational inertia [kg m^2].

    ``pin.Inertia(m, c, I)`` refuses an ``I`` that is positive semi-definite only up
    to rounding (a principal moment of -1e-20 after links are merged), which ffct's
    rules accept (:func:`inertia_problem`); this one sets the fields instead.
    """
    out = pin.Inertia.Zero()
    out.mass = float(mass)
    out.lever = np.asarray(lever, dtype=float).copy()
    out.inertia = np.asarray(rotational, dtype=float).copy()
    return out


def scaled_inertia(inertia: pin.Inertia, factor: float) -> pin.Inertia:
    """Mass and rotational inertia multiplied by ``factor``, centre of mass kept."""
    return make_inertia(inertia.mass * factor, inertia.lever, inertia.inertia * factor)


def check_joint_bodies(model: pin.Model, robot: str) -> None:
    """Check the body each joint carries (links merged by fixed joints, payloads).

    Raises:
        InvalidMassError: A negative or non-finite mass, or an inertia that is not
            positive semi-definite, naming the joint.
    """
    if model.njoints < 2:
        return
    bodies = [model.inertias[j] for j in range(1, model.njoints)]
    masses = np.array([b.mass for b in bodies])
    inertias = np.array([b.inertia for b in bodies])
    finite = np.isfinite(masses) & np.isfinite(inertias).all(axis=(1, 2))
    eig = np.linalg.eigvalsh(np.where(finite[:, None, None], inertias, 0.0))
    tol = np.maximum(EIGEN_RTOL * np.abs(eig).max(axis=1), EIGEN_ATOL)
    for k in np.flatnonzero(~finite | ~(masses >= 0.0) | (eig[:, 0] < -tol)):
        joint = model.names[int(k) + 1]
        if not (finite[k] and masses[k] >= 0.0):
            raise InvalidMassError(f"robot '{robot}': the link carried by joint '{joint}' has "
                                   f"a negative or non-finite mass {masses[k]:.4g} kg, or a "
                                   "non-finite inertia")
        raise InvalidMassError(f"robot '{robot}': the link carried by joint '{joint}': "
                               f"{inertia_problem(inertias[k])}")


def _probe_configuration(model: pin.Model) -> np.ndarray:
    """A fixed, generic configuration: every coordinate moved by up to 1 rad (or m)."""
    step = np.random.default_rng(20240917).uniform(-1.0, 1.0, model.nv)
    return pin.integrate(model, pin.neutral(model), step)


def model_size(model: pin.Model, data: pin.Data, first: int = 1) -> float:
    """The model's extent [m] at the configuration of ``data`` (its forward kinematics).

    The largest distance of a joint origin or a link's centre of mass, from joint
    ``first`` on, from the origin of joint ``first - 1`` (the body frame, or the
    world for a fixed base). It depends on no mass, so scaling the body's mass
    leaves it unchanged.
    """
    origin = data.oMi[first - 1].translation
    size = 0.0
    for j in range(first, model.njoints):
        placement = data.oMi[j]
        for point in (placement.translation, placement.act(model.inertias[j].lever)):
            size = max(size, float(np.linalg.norm(point - origin)))
    return size


def _moves_no_mass(model: pin.Model, data: pin.Data, mass: np.ndarray, size: float,
                   first: int) -> np.ndarray:
    """Coordinates along which the joint moves nothing: judged by what it carries.

    A joint's diagonal entry of the mass matrix is ``S^T Y S``, with ``Y`` the
    composite inertia of its subtree (``data.Ycrb``, in its own frame) and ``S`` its
    motion subspace: it is compared with the same subtree's mass and inertia
    (``m |S_lin|^2 + (m size^2 + tr I_o) |S_ang|^2``, ``I_o`` the rotational inertia
    about the joint's origin), never with the body's.
    """
    out = np.zeros(model.nv, dtype=bool)
    for j in range(first, model.njoints):
        composite = data.Ycrb[j]
        jacobian = pin.getJointJacobian(model, data, j, pin.LOCAL)
        about_origin = float(np.trace(composite.matrix()[3:, 3:]))
        for k in range(model.idx_vs[j], model.idx_vs[j] + model.nvs[j]):
            s = jacobian[:, k]
            scale = (composite.mass * (s[:3] @ s[:3] + size**2 * (s[3:] @ s[3:]))
                     + about_origin * (s[3:] @ s[3:]))
            out[k] = mass[k, k] <= MASSLESS_RTOL * scale
    return out


def massless_joints(model: pin.Model, first: int = 1) -> list[str]:
    """Moving joints (from joint index ``first`` on) whose motion moves no mass.

    A joint moves no mass when, for one of its coordinates, the links it carries
    (children included: its subtree) have no mass or no inertia about its axis,
    relative to the subtree's own mass and inertia (:data:`MASSLESS_RTOL` of
    ``m (|S_lin|^2 + size^2 |S_ang|^2) + tr(I_o) |S_ang|^2``, ``size`` the model's
    extent, :func:`model_size`), or when its columns are in the null space of the
    mass matrix (two coaxial joints separated by a massless link), judged on the
    mass matrix scaled to a unit diagonal. Both judgements are independent of the
    body's mass: a body 1e12 times heavier is a valid robot. Checked at two
    configurations, the neutral one and a fixed generic one; a joint is reported
    if the mass matrix is singular along it at both.
    """
    if model.nv == 0:
        return []
    data = model.createData()
    singular = np.ones(model.nv, dtype=bool)  # v coordinates along which M is singular
    for probe in (pin.neutral, _probe_configuration):
        q = probe(model)
        mass = pin.crba(model, data, q, pin.Convention.LOCAL)  # upper triangle only
        mass = np.triu(mass) + np.triu(mass, 1).T
        pin.forwardKinematics(model, data, q)
        pin.computeJointJacobians(model, data, q)
        here = _moves_no_mass(model, data, mass, model_size(model, data, first), first)
        keep = np.flatnonzero(~here & (np.diag(mass) > 0.0))
        unit = 1.0 / np.sqrt(np.diag(mass)[keep])
        eig, vec = np.linalg.eigh(mass[np.ix_(keep, keep)] * np.outer(unit, unit))
        null = vec[:, eig <= MASSLESS_RTOL * len(keep)]
        if null.size:
            here[keep] |= np.abs(null).max(axis=1) > 1e-6
        here[np.diag(mass) <= 0.0] = True
        singular &= here
        if not singular.any():
            return []
    return [model.names[j] for j in range(first, model.njoints)
            if singular[model.idx_vs[j]:model.idx_vs[j] + model.nvs[j]].any()]


def check_moving_mass(model: pin.Model, robot: str, first: int = 1) -> None:
    """Refuse moving joints that move no mass (see :func:`massless_joints`).

    Raises:
        MasslessJointError: Such joints exist (the message names them and the remedy).
    """
    joints = massless_joints(model, first)
    if joints:
        raise MasslessJointError(robot, joints)
