"""Grasp-wrench distribution of a cooperative plan, and the cooperative result.

Inverse dynamics on a closed chain's system model gives ``F = M qdd + h``; the
generalized force is ``F - J_c^T lambda`` for any closure wrench ``lambda``: the joint
torques are not unique, the difference being internal (squeeze) forces in the
object. :class:`WrenchDistribution` chooses ``lambda`` explicitly: the pin joint (if
any) stays torque-free, the squeeze along the line between the grasp points equals a
setpoint (default 0), and the rest follows the load-sharing rule, by default the
least-squares joint torques. Every choice produces the same motion of a rigid closed
chain; only the internal forces and the torques differ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffct.controllers.base import ControlResult
from ffct.controllers.units import characteristic_length, row_scale
from ffct.errors import TaskError
from ffct.objects import CooperativeSystem
from ffct.solve import COND_LIMIT, Scaling, check_condition, saddle_solve

#: Load-sharing rules for the part of the grasp wrenches the squeeze leaves free.
LOAD_SHARING = ("min-torque", "equal")


@dataclass(frozen=True, slots=True)
class CooperativeResult(ControlResult):
    """A cooperative control step: torques, planned accelerations and grasp wrenches.

    Attributes:
        generalized_force: ``M qdd + h - J_c^T lambda`` on the system model (nv,):
            body rows (the residual wrench), joint torques, and zero for the pin
            joint of two point grasps.
        qdd: Planned system accelerations (nv,).
        body_nv: Number of body rows.
        grasp_wrenches: Wrench each hand applies to the object, (2, 6), in
            ``grasp.frames`` order: force [N] and moment [N m] about the hand's
            grasp point, world axes (planar robots: x, y, theta rows only).
        squeeze: Internal force compressing the object along the line between the
            grasp points [N] (negative: tension).
        actuated: v indices of the robot's own joints in ``generalized_force``.

    ``tau`` is in system coordinates, ``(nv - body_nv,)`` like the plant's torque
    input, with a zero for the object's pin joint (two point grasps);
    :attr:`robot_tau` drops that zero.
    """

    grasp_wrenches: np.ndarray
    squeeze: float
    actuated: slice | np.ndarray

    @property
    def robot_tau(self) -> np.ndarray:
        """Torques of the robot's own joints [N m or N], (robot.n_joints,), its v order."""
        return self.generalized_force[self.actuated]


def _moved(wrench: np.ndarray, frm: np.ndarray, to: np.ndarray) -> np.ndarray:
    """The wrench (force, moment about ``frm``) with its moment taken about ``to``."""
    out = wrench.copy()
    out[3:] += np.cross(frm - to, wrench[:3])
    return out


class WrenchDistribution:
    """Chooses the closure wrench, hence the joint torques, of a cooperative plan.

    With ``F = rnea(q, v, qdd)`` on the system model and ``lambda`` the wrench the
    object applies to the closing hand (closure rows, world axes, at its grasp
    point), the generalized force is ``F - J_c^T lambda``. ``lambda`` solves

        minimize   |A lambda - b|^2
        subject to pin joint torque = 0         (two point grasps)
                   squeeze          = setpoint

    by one KKT solve, where the objective is the load-sharing rule:

    - ``"min-torque"``: the least-squares joint torques, ``|tau|^2``;
    - ``"equal"``: the least internal wrench ``|W_1 - W_2|^2``, the hands'
      wrenches taken about the midpoint of the grasp points: each hand supplies
      half of the object's inertial wrench (Uchiyama's definition of zero internal
      force), apart from the squeeze setpoint.

    The squeeze is ``s = u . (f_1 - f_2) / 2`` with ``u`` the unit vector from the
    first grasp point to the second and ``f_i`` the force hand ``i`` applies to the
    object: positive when the hands press the object together.

    Args:
        system: The cooperative system.
        load_sharing: "min-torque" or "equal".
        squeeze: Squeeze setpoint [N].
        cond_limit: Largest accepted condition number of the KKT matrix.
        what: Controller name for error messages.

    Raises:
        TaskError: Unknown load-sharing rule or a non-finite squeeze.
    """

    def __init__(self, system: CooperativeSystem, load_sharing: str = "min-torque",
                 squeeze: float = 0.0, cond_limit: float = COND_LIMIT,
                 what: str = "cooperative") -> None:
        if load_sharing not in LOAD_SHARING:
            raise TaskError(f"unknown load sharing {load_sharing!r}; choose one of "
                            f"{', '.join(LOAD_SHARING)}")
        try:
            squeeze = float(squeeze)
        except (TypeError, ValueError):
            raise TaskError(f"squeeze must be a number [N], got {squeeze!r}") from None
        if not math.isfinite(squeeze):
            raise TaskError(f"squeeze must be finite [N], got {squeeze!r}")
        self.system = system
        self.load_sharing = load_sharing
        self.squeeze = squeeze
        self.cond_limit = cond_limit
        self.what = f"{what} controller: grasp-wrench distribution (KKT matrix)"
        model = system.model
        self._rows = np.asarray(system.closure_rows, np.intp)
        self._act = np.arange(system.nv)[system.actuated_v]
        self._pas = np.asarray(system.passive_v, np.intp)
        self._carrier = int(system.carrier)
        self._planar = bool(system.planar)
        self._wrows = [0, 1, 5] if self._planar else list(range(6))
        self._object_joint = system.object_joint_id
        self._inertia = system.object_inertia_joint.matrix()
        self._origin = model.frames[system.object_frame_id].placement.translation.copy()
        self._hands = [(model.frames[f].parentJoint, model.frames[f].placement.translation.copy())
                       for f in system.hand_frame_ids]
        # the KKT matrix made nondimensional (scale-free condition numbers): lambda's
        # forces [N] by 1 / l against its moments [N m], the squeeze row [N] by l
        # against the pin joints' torque rows [N m]
        length = characteristic_length(model)
        self._scaling = Scaling.symmetric(np.r_[row_scale(self._rows, length),
                                                np.ones(self._pas.size), length])

    def _object_wrench(self, data: pin.Data) -> tuple[np.ndarray, np.ndarray]:
        """The object's inertial wrench (Newton-Euler) about its origin, world axes."""
        j = self._object_joint
        placement = data.oMi[j]
        vel, acc = data.v[j].vector, data.a_gf[j].vector
        h = self._inertia @ vel
        f_loc = self._inertia @ acc
        f_loc[:3] += np.cross(vel[3:], h[:3])
        f_loc[3:] += np.cross(vel[3:], h[3:]) + np.cross(vel[:3], h[:3])
        origin = placement.act(self._origin)
        w_obj = np.empty(6)
        w_obj[:3] = placement.rotation @ f_loc[:3]
        w_obj[3:] = placement.rotation @ f_loc[3:] + np.cross(placement.translation - origin,
                                                              w_obj[:3])
        return w_obj, origin

    def __call__(self, data: pin.Data, force: np.ndarray,
                 closure_jacobian: np.ndarray) -> tuple[np.ndarray, float]:
        """Subtract ``J_c^T lambda`` from ``force`` in place; grasp wrenches and squeeze.

        Args:
            data: The controller's data after its rows (``oMi``) and RNEA at the
                planned accelerations (``v``, ``a_gf``).
            force: RNEA's generalized force (nv,), modified in place.
            closure_jacobian: The closure rows of ``J_hand - J_site`` (c, nv),
                LOCAL_WORLD_ALIGNED.

        Returns:
            The grasp wrenches (2, 6) and the squeeze [N].

        Raises:
            SingularConfigurationError: A singular KKT matrix (an arm at a
                singularity, so that the torques do not determine the wrenches).
        """
        jc, rows, carrier = closure_jacobian, self._rows, self._carrier
        c, npas = rows.size, self._pas.size
        w_obj, origin = self._object_wrench(data)
        (j0, h0), (j1, h1) = self._hands
        p0, p1 = data.oMi[j0].act(h0), data.oMi[j1].act(h1)
        line = p1 - p0
        u = line / math.sqrt(line @ line)
        p_car, p_cl = (p0, p1) if carrier == 0 else (p1, p0)
        sign = 1.0 if carrier == 0 else -1.0  # f_0 - f_1 = sign (f_carrier - f_closing)
        if self.load_sharing == "min-torque":  # tau = F_act - jc_act^T lambda
            a, b = jc[:, self._act].T, force[self._act]
        else:  # least internal wrench about the midpoint: w_mid + 2 X E lambda
            mid = 0.5 * (p_car + p_cl)
            arm = p_cl - mid
            xe = np.zeros((6, c))
            xe[rows, np.arange(c)] = 1.0
            for k, r in enumerate(rows):
                if r < 3:
                    xe[3:, k] = np.cross(arm, np.eye(3)[r])
            a, b = -2.0 * xe[self._wrows], _moved(w_obj, origin, mid)[self._wrows]
        # squeeze: sign u . (f_carrier - f_closing) / 2, f_carrier - f_closing =
        # f_obj + 2 (E lambda)_linear
        e = np.where(rows < 3, sign * u[np.minimum(rows, 2)], 0.0)
        constraints = np.empty((c, npas + 1))
        constraints[:, :npas] = jc[:, self._pas]  # the pin joint stays torque-free
        constraints[:, npas] = e
        target = np.empty(npas + 1)
        target[:npas] = force[self._pas]
        target[npas] = self.squeeze - sign * 0.5 * (u @ w_obj[:3])
        sol, cond = saddle_solve(a.T @ a, constraints, a.T @ b, target, self._scaling)
        if not cond <= self.cond_limit:
            check_condition(cond, self.cond_limit, self.what)
        lam = sol[:c]
        force -= jc.T @ lam
        w_cl = np.zeros(6)
        w_cl[rows] = -lam
        w_car = _moved(w_obj, origin, p_car) - _moved(w_cl, p_cl, p_car)
        wrenches = np.empty((2, 6))
        wrenches[carrier], wrenches[1 - carrier] = w_car, w_cl
        if self._planar:
            wrenches[:, 2:5] = 0.0
        return wrenches, 0.5 * float(u @ (wrenches[0, :3] - wrenches[1, :3]))
