"""Open-loop error of a computed-torque controller: ``a_actual = T a_des + f_NL`` (Eq. 14).

A controller computes torques from *its* model; a plant (the truth model) turns them
into accelerations. For every controller without limits the torques are affine in
the desired task acceleration, and so are the plant's accelerations and any task
quantity measured from them::

    a_actual = T a_des + f_NL                                          (Eq. 14)

``T`` (the paper's transformation matrix) should be the identity and ``f_NL`` (the
unmodelled nonlinear terms) zero; the paper's simplified controller, which neglects
body accelerations, makes ``T`` differ from the identity by the body's reaction.
This module computes both exactly, two independent ways:

- :func:`open_loop_error`: column by column from the plant's forward dynamics,
  ``f_NL = a(0)`` and ``T[:, j] = a(e_j) - a(0)``, then checks affinity at one more
  point. Generic: any :class:`~ffct.controllers.base.Controller`, any
  :class:`~ffct.simulation.plant.Plant`, and any ``measure(q, v, qdd)`` (default:
  the controller's endpoint tasks measured on the plant's robot; an object
  acceleration for a cooperative task).
- :func:`closed_form_error`: from the mass-matrix blocks and the controller's own
  Equation (affine in ``a_des``), for any controller whose torques are RNEA at its
  plan (the simplified family, fixed-base, full-order) and any task type.

Closed form (derived here; the paper gives none). The controller plans
``qdd^ = P a_des + p`` on its model (hats) and applies the joint rows of inverse
dynamics, ``tau = [M^ qdd^ + h^]_joints``. The plant, with body rows ``b`` and joint
rows ``m`` of its mass matrix ``M`` and bias ``h`` and no body force, solves
``M qdd = [0; tau] - h``. Eliminating the body block (its composite inertia
``M_bb``, always invertible) gives the joint-space inertia (a Schur complement) and
Umetani and Yoshida's generalized Jacobian::

    S  = M_mm - M_mb M_bb^-1 M_bm
    J* = J_m  - J_b  M_bb^-1 M_bm
    a  = J* S^-1 (tau - h_m + M_mb M_bb^-1 h_b) - J_b M_bb^-1 h_b + J-dot v

so that ``T = J* S^-1 [M^ P]_joints`` and ``f_NL`` collects the rest. For the
simplified controller on an exact model (``P`` = the arm Jacobian's inverse on the
arm columns, Eq. 12)::

    T = J* S^-1 M_mm J_m^-1

which tends to the identity as the body's mass and inertia grow (``J* -> J_m``,
``S -> M_mm``), and ``f_NL = 0`` at rest (``h = 0`` without gravity). For the
full-order controller on an exact model ``T`` is the identity.

:func:`ffct.analysis.closed_loop.closed_loop_prediction` turns ``T`` into the
closed-loop consequences of Eqs. (18)-(20) for given PD gains.

Frames and units: task rows are Pinocchio LOCAL_WORLD_ALIGNED (world axes at the
frame), linear rows in [m/s^2], angular rows in [rad/s^2]; ``T`` is dimensionless
within a row type.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffct.controllers.base import Controller
from ffct.errors import (
    ClosedFormUnavailableError,
    ConfigurationError,
    ModelErrorWarning,
    NotAffineError,
)
from ffct.robot import Robot
from ffct.simulation.plant import FreeFloatingPlant, Plant
from ffct.solve import check_condition
from ffct.tasks import (
    LWA,
    BoundEndpointTask,
    kinematics_needed,
    stacked_rows,
    task_kinematics,
)

__all__ = [
    "EndpointMeasure",
    "Measure",
    "OpenLoopError",
    "closed_form_error",
    "endpoint_measure",
    "open_loop_error",
    "row_labels",
]

#: ``measure(q, v, qdd) -> task accelerations`` on the plant's robot, shape (k,).
Measure = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]

#: Name of each row of a 6D LOCAL_WORLD_ALIGNED motion (linear, then angular).
_AXIS = ("x", "y", "z", "rx", "ry", "rz")


def row_labels(tasks: Sequence[BoundEndpointTask]) -> tuple[str, ...]:
    """One label per stacked task row, ``frame.axis`` (``right_tip.x``, ``tool.rz``).

    Tasks that are not endpoint tasks (an object task) are labelled from their
    ``label`` and row index, ``label.0``, ``label.1``, ...
    """
    out: list[str] = []
    for i, t in enumerate(tasks):
        labels = getattr(t, "row_labels", None)  # a bound task names its rows
        if isinstance(labels, tuple):
            out += labels
            continue
        frame = getattr(getattr(t, "task", None), "frame", None)
        rows = getattr(t, "rows", None)
        if frame is not None and rows is not None:
            out += [f"{frame}.{_AXIS[r]}" for r in rows]
        else:
            name = getattr(t, "label", f"task{i}")
            out += [f"{name}.{k}" for k in range(int(t.dim))]
    return tuple(out)


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class OpenLoopError:
    """The affine map from desired to actual task accelerations at one state (Eq. 14).

    Attributes:
        T: The transformation matrix, (k, m): actual row i per unit desired row j.
        f_nl: The unmodelled terms ``f_NL``, (k,): the actual acceleration for
            ``a_des = 0`` [m/s^2, rad/s^2].
        labels: Label of each measured row (k).
        input_labels: Label of each desired row (m).
        method: ``"forward-dynamics"`` or ``"closed-form"``.
        affinity_residual: Largest mismatch between ``T a + f_NL`` and the plant at a
            check point not used to build ``T`` [m/s^2]; NaN for the closed form.
    """

    T: np.ndarray
    f_nl: np.ndarray
    labels: tuple[str, ...]
    input_labels: tuple[str, ...]
    method: str
    affinity_residual: float = math.nan

    def __post_init__(self) -> None:
        """Store read-only copies of the arrays."""
        object.__setattr__(self, "T", _frozen(self.T))
        object.__setattr__(self, "f_nl", _frozen(self.f_nl))

    @property
    def square(self) -> bool:
        """Whether the measured rows are the desired rows (T square, same labels)."""
        return self.T.shape[0] == self.T.shape[1] and self.labels == self.input_labels

    @property
    def deviation(self) -> np.ndarray:
        """``T - I`` (square maps only).

        Raises:
            ConfigurationError: T is not square with matching labels.
        """
        if not self.square:
            raise ConfigurationError("T", f"no identity to compare with: measured rows "
                                     f"{self.labels} are not the desired rows "
                                     f"{self.input_labels}")
        return self.T - np.eye(self.T.shape[0])

    @property
    def max_deviation(self) -> float:
        """Largest ``|T - I|`` entry: the worst gain or cross-coupling error."""
        return float(np.abs(self.deviation).max())

    @property
    def loop_gains(self) -> np.ndarray:
        """Diagonal of T: the loop gain ``K_g`` of each row (Eqs. 18-19)."""
        return np.diag(self.T).copy()

    @property
    def max_cross_coupling(self) -> float:
        """Largest off-diagonal ``|T_ij|``: the cross-coupling gain ``K_x`` (Eq. 20)."""
        off = self.T - np.diag(np.diag(self.T)) if self.square else self.T
        return float(np.abs(off).max()) if off.size else 0.0

    def predict(self, a_des: np.ndarray) -> np.ndarray:
        """The actual task acceleration ``T a_des + f_NL`` for a desired one."""
        return self.T @ np.asarray(a_des, dtype=float) + self.f_nl

    def block(self, frame: str) -> OpenLoopError:
        """The rows and columns of one task frame (e.g. the moved arm's 2 x 2 ``T``).

        Raises:
            ConfigurationError: No row belongs to ``frame``.
        """
        rows = [i for i, s in enumerate(self.labels) if s.split(".")[0] == frame]
        cols = [j for j, s in enumerate(self.input_labels) if s.split(".")[0] == frame]
        if not rows or not cols:
            frames = sorted({s.split(".")[0] for s in self.labels})
            raise ConfigurationError("frame", f"no task rows of '{frame}'; frames are: "
                                     f"{', '.join(frames)}")
        return OpenLoopError(self.T[np.ix_(rows, cols)], self.f_nl[rows],
                             tuple(self.labels[i] for i in rows),
                             tuple(self.input_labels[j] for j in cols), self.method,
                             self.affinity_residual)


class EndpointMeasure:
    """Endpoint-task accelerations of a robot: the default ``measure`` of the analyses.

    Args:
        tasks: Bound tasks (e.g. ``controller.tasks``); their frames are looked up
            by name on ``robot``, so a controller's tasks can be measured on a plant
            whose masses (or payload frames) differ.
        robot: The robot to measure on (the plant's).

    Raises:
        FrameNotFoundError: A task frame that ``robot`` lacks.
    """

    def __init__(self, tasks: Sequence[BoundEndpointTask], robot: Robot) -> None:
        self.robot = robot
        self.labels = row_labels(tasks)
        self._data = robot.model.createData()
        # other task types (centre of mass, relative pose): their rows, bound on robot
        self._bound = None if all(isinstance(t, BoundEndpointTask) for t in tasks) else \
            tuple(t.task.bind(robot) for t in tasks)
        if self._bound is None:
            self.frame_ids = [robot.frame_id(t.task.frame) for t in tasks]
            self.rows = [np.asarray(t.rows, dtype=np.intp) for t in tasks]

    def __call__(self, q: np.ndarray, v: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Classical accelerations of the task frames, LOCAL_WORLD_ALIGNED, stacked.

        Tasks of other types give ``J qdd + drift`` from their rows on the robot.
        """
        model, data = self.robot.model, self._data
        if self._bound is not None:
            task_kinematics(model, data, q, v, np.zeros(model.nv),
                            kinematics_needed(self._bound))
            return np.concatenate([r.jacobian @ qdd + r.drift
                                   for r in (t.compute(data) for t in self._bound)])
        pin.forwardKinematics(model, data, q, v, qdd)
        return np.concatenate([
            pin.getFrameClassicalAcceleration(model, data, f, LWA).vector[r]
            for f, r in zip(self.frame_ids, self.rows, strict=True)])


def endpoint_measure(controller: Controller, robot: Robot | None = None) -> EndpointMeasure:
    """The controller's endpoint tasks measured on ``robot`` (default: its own model)."""
    return EndpointMeasure(controller.tasks, robot if robot is not None else controller.robot)


def open_loop_error(
    controller: Controller,
    plant: Plant | None,
    q: np.ndarray,
    v: np.ndarray,
    *,
    measure: Measure | None = None,
    labels: Sequence[str] | None = None,
    compute_kwargs: Mapping[str, np.ndarray | None] | None = None,
    check_affine: bool = True,
    tol: float = 1e-8,
) -> OpenLoopError:
    """``T`` and ``f_NL`` of a controller acting on a plant, from forward dynamics (Eq. 14).

    Runs ``m + 2`` open-loop steps (``m`` = ``controller.task_dim``): for each
    desired acceleration ``a``, the controller's torques go through
    ``plant.forward_dynamics`` (no body force) and ``measure`` reads the result.
    ``f_NL = a(0)``, ``T[:, j] = a(e_j) - a(0)``; one more step at a generic ``a``
    checks that the map is affine. For a task that is not an endpoint task, pass the
    quantity to measure, e.g. a grasped object's acceleration on a closed-chain plant::

        err = open_loop_error(controller, closed_chain_plant, q, v,
                              measure=object_acceleration,  # (q, v, qdd) -> (3,)
                              labels=["object.x", "object.y", "object.rz"])

    Args:
        controller: Any controller (its own model: ``controller.robot``).
        plant: The truth model; ``None`` for the controller's own model on
            :class:`~ffct.simulation.plant.FreeFloatingPlant`.
        q: Configuration (nq,).
        v: Velocity (nv,).
        measure: ``measure(q, v, qdd) -> (k,)`` on the plant's robot; default the
            controller's endpoint tasks (:func:`endpoint_measure`). A callable with a
            ``labels`` attribute names its rows.
        labels: Names of the measured rows (override ``measure.labels``).
        compute_kwargs: Passed to ``controller.compute`` (``body_accel``,
            ``momentum_rate``).
        check_affine: Verify affinity at a check point (one more step).
        tol: Affinity tolerance, relative to the size of the accelerations.

    Returns:
        The open-loop error, ``method="forward-dynamics"``.

    Raises:
        NotAffineError: The map is not affine (a controller with active limits).
        ConfigurationError: Bad state or measure output.
        SingularConfigurationError: The controller's Jacobian equation is singular.
    """
    plant = FreeFloatingPlant(controller.robot) if plant is None else plant
    q = plant.robot.check_q(q)
    v = plant.robot.check_v(v)
    measure = endpoint_measure(controller, plant.robot) if measure is None else measure
    kwargs = dict(compute_kwargs or {})
    m = controller.task_dim

    def actual(a_des: np.ndarray) -> np.ndarray:
        with warnings.catch_warnings():  # the a-priori indicator: T measured here instead
            warnings.simplefilter("ignore", ModelErrorWarning)
            res = controller.compute(q, v, a_des, **kwargs)
        qdd = plant.forward_dynamics(q, v, res.tau)
        out = np.asarray(measure(q, v, qdd), dtype=float).reshape(-1)
        return out

    f_nl = actual(np.zeros(m))
    if f_nl.ndim != 1 or not f_nl.size or not np.all(np.isfinite(f_nl)):
        raise ConfigurationError("measure", f"must return a finite vector, got {f_nl!r}")
    eye = np.eye(m)
    t_mat = np.column_stack([actual(eye[j]) - f_nl for j in range(m)])
    residual = math.nan
    if check_affine:
        probe = np.cos(np.arange(1, m + 1) * 1.3) * (1.0 + np.arange(m) / m)
        got = actual(probe)
        expected = t_mat @ probe + f_nl
        residual = float(np.abs(got - expected).max())
        scale = max(1.0, float(np.abs(got).max()), float(np.abs(f_nl).max()))
        if residual > tol * scale:
            raise NotAffineError(controller.name, residual, tol * scale)
    out_labels = tuple(labels) if labels is not None else tuple(
        getattr(measure, "labels", None) or (f"a{i}" for i in range(f_nl.size)))
    if len(out_labels) != f_nl.size:
        raise ConfigurationError("labels", f"{len(out_labels)} labels for {f_nl.size} "
                                 "measured rows")
    return OpenLoopError(t_mat, f_nl, out_labels, row_labels(controller.tasks),
                         "forward-dynamics", residual)


# ------------------------------------------------------------------------ closed form
def _mass_matrix(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    mass = pin.crba(model, data, q)
    return np.triu(mass) + np.triu(mass, 1).T


def _planned_acceleration(controller: Controller, q: np.ndarray, v: np.ndarray,
                          kwargs: Mapping[str, np.ndarray | None]) -> tuple[
                              np.ndarray, np.ndarray, np.ndarray]:
    """The controller's plan as an affine map ``qdd^ = P a_des + p``, and its velocity.

    From the controller's own Equation (:meth:`~ffct.controllers.base.Controller.equation`
    and its solve), which is affine in ``a_des``: ``p`` is the plan at ``a_des = 0``
    and column ``j`` of ``P`` the plan at ``e_j`` minus ``p``. Returns
    ``(P (nv, m), p (nv,), v_model (nv,))``, on the controller's own model.

    Raises:
        ClosedFormUnavailableError: A controller whose torques are not RNEA at its plan.
        SingularConfigurationError: The controller's Equation is singular.
    """
    if type(controller)._finish is not Controller._finish:
        raise ClosedFormUnavailableError(
            controller.name, "closed forms exist for controllers whose torques are RNEA at "
            "the plan of their Equation (Controller.equation); use open_loop_error")
    if kwargs:
        controller._check_inputs(dict(kwargs))
    m = controller.task_dim

    def plan(a_des: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        eq = controller.equation(q, v, a_des, **kwargs)
        sol = controller.solve(eq)
        if not (sol.cond <= controller.cond_limit or (controller.damping
                                                       and math.isfinite(sol.cond))):
            check_condition(sol.cond, controller.cond_limit,
                            f"{controller.name} controller: {controller.matrix_name}")
        return sol.qdd, eq.v_model

    p_vec, v_model = plan(np.zeros(m))
    eye = np.eye(m)
    p_mat = np.column_stack([plan(eye[j])[0] - p_vec for j in range(m)]) if m else \
        np.zeros((controller.nv, 0))
    return p_mat, p_vec, v_model


def closed_form_error(
    controller: Controller,
    plant: Plant | Robot | None,
    q: np.ndarray,
    v: np.ndarray,
    *,
    compute_kwargs: Mapping[str, np.ndarray | None] | None = None,
) -> OpenLoopError:
    """``T`` and ``f_NL`` of a controller's tasks from the mass-matrix blocks (Eq. 14).

    See the module docstring for the derivation. The plant is free-floating (no body
    force) or fixed-base, with the controller's kinematics and its own masses. The
    plan comes from the controller's Equation, so any task type works; the tasks
    are measured on the plant's robot.

    Args:
        controller: A controller whose torques are RNEA at its plan (the simplified
            family, fixed-base, full-order; not the cooperative ones, whose torques
            include the grasp wrenches); without limits.
        plant: The true robot, or a plant (its ``robot`` is used); ``None`` for the
            controller's own model.
        q: Configuration (nq,).
        v: Velocity (nv,).
        compute_kwargs: As for :func:`open_loop_error` (``body_accel``,
            ``momentum_rate``).

    Returns:
        The open-loop error of the controller's tasks, ``method="closed-form"``.

    Raises:
        ClosedFormUnavailableError: A controller with limits, or one whose torques are
            not RNEA at its plan.
        SingularConfigurationError: The controller's Equation is singular.
    """
    if controller.limits is not None:
        raise ClosedFormUnavailableError(controller.name, "a controller with limits solves a "
                                         "QP, which is not affine in a_des")
    true = controller.robot if plant is None else (plant if isinstance(plant, Robot)
                                                   else plant.robot)
    q = true.check_q(q)
    v = true.check_v(v)
    p_mat, p_vec, v_model = _planned_acceleration(controller, q, v, compute_kwargs or {})
    nb = controller.nb
    # the controller's torques: joint rows of RNEA at the plan, tau = K a_des + k
    model_c = controller.robot.model
    data_c = model_c.createData()
    mass_c = _mass_matrix(model_c, data_c, q)
    bias_c = pin.nonLinearEffects(model_c, data_c, q, v_model)
    k_mat = mass_c[nb:] @ p_mat
    k_vec = mass_c[nb:] @ p_vec + bias_c[nb:]
    # the plant: body block eliminated (Schur complement, generalized Jacobian)
    data = true.model.createData()
    mass = _mass_matrix(true.model, data, q)
    bias = pin.nonLinearEffects(true.model, data, q, v)
    rows = stacked_rows(true, controller.tasks, q, v)
    jac, drift = rows.jacobian, rows.drift
    mbb, mbm, mmb, mmm = mass[:nb, :nb], mass[:nb, nb:], mass[nb:, :nb], mass[nb:, nb:]
    jb, jm = jac[:, :nb], jac[:, nb:]
    hb, hm = bias[:nb], bias[nb:]
    if nb:
        mbb_inv_mbm = np.linalg.solve(mbb, mbm)
        mbb_inv_hb = np.linalg.solve(mbb, hb)
        schur = mmm - mmb @ mbb_inv_mbm
        j_star = jm - jb @ mbb_inv_mbm
        body_term = -jb @ mbb_inv_hb
        coupled_bias = hm - mmb @ mbb_inv_hb
    else:
        schur, j_star, body_term, coupled_bias = mmm, jm, np.zeros(jac.shape[0]), hm
    # a = J* S^-1 (tau - h_m + M_mb M_bb^-1 h_b) - J_b M_bb^-1 h_b + J-dot v
    t_mat = j_star @ np.linalg.solve(schur, k_mat)
    f_nl = j_star @ np.linalg.solve(schur, k_vec - coupled_bias) + body_term + drift
    labels = row_labels(controller.tasks)
    return OpenLoopError(t_mat, f_nl, labels, labels, "closed-form")
