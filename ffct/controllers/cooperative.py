"""Cooperative controllers: two arms move one grasped object, full-order and simplified.

The paper's cooperative-arm object control, with the closed kinematic chain written
as rows of the Jacobian equation ("closed kinematic chains as velocity
constraints", Koningstein et al., the paper's Ref. 5). On the system model of
:class:`~ffct.objects.CooperativeSystem` (robot + object, the object riding on one
hand), with ``a_o`` the object's acceleration (linear and angular, world axes, at
the object frame origin) and ``J_c = J_hand - J_site`` the closure (the closing
hand relative to the object's grasp site for it), the cooperative controllers are
the full-order and simplified controllers with the closure rows added to their hard
rows (:meth:`ClosedChain._constraint_rows`), then the grasp-wrench distribution
(:class:`~ffct.controllers.wrenches.WrenchDistribution`) after RNEA:

- Full-order (Eqs. 6-8 with the object): momentum-rate rows of the whole system,
  object included, and the closure rows, exact; the object task rows; all columns::

      [ A_g ]        [ h-dot_des - A_g-dot v ]
      [ J_c ] qdd =  [ 0         - J_c-dot v ]
      [ J_o ]        [ a_o_des   - J_o-dot v ]

- Simplified (Eqs. 9-12 with the object): body acceleration assumed, body velocity
  kept in the drift terms and in RNEA; the closure and object rows over the joint
  columns (the arms, and the object's pin joint for two point grasps), one block.

Inverse dynamics on the system model includes the object's inertia.

:func:`object_open_loop` measures ``T`` and ``f_NL`` of the object task (Eqs. 14-15)
on a plant, as the paper's Eq. (17) does for a 6.9 kg object.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from ffct.controllers.base import Posture
from ffct.controllers.full_order import FullOrderController
from ffct.controllers.simplified import SimplifiedController
from ffct.controllers.wrenches import LOAD_SHARING, CooperativeResult, WrenchDistribution
from ffct.errors import ConfigurationError, TaskError
from ffct.objects import CooperativeSystem
from ffct.solve import COND_LIMIT, Equation
from ffct.tasks import LWA, TASK_ROWS, EndpointTask, Rows, row_index

__all__ = [
    "COOPERATIVE_CONTROLLERS",
    "LOAD_SHARING",
    "ClosedChain",
    "CooperativeFullOrderController",
    "CooperativeResult",
    "CooperativeSimplifiedController",
    "ObjectOpenLoop",
    "WrenchDistribution",
    "object_open_loop",
]

_ROW_LABELS = ("x", "y", "z", "rx", "ry", "rz")


def _check_system(system: object, kind: str | None, momentum: bool, name: str) -> str:
    """Validate the system and the size of the Jacobian equation; the task kind."""
    if not isinstance(system, CooperativeSystem):
        raise TaskError(f"{name} controller: expected an ffct.objects.CooperativeSystem, got "
                        f"{type(system).__name__}")
    kind = system.default_task_kind if kind is None else kind
    if kind not in TASK_ROWS:
        return kind  # EndpointTask.bind raises the error that lists the kinds
    nb, nv = system.body_nv, system.nv
    m, c = len(TASK_ROWS[kind]), len(system.closure_rows)
    rows = (nb if momentum else 0) + m + c
    cols = nv if momentum else nv - nb
    if rows > cols:
        what = f"{nb} momentum + " if momentum else ""
        raise TaskError(
            f"{name} Jacobian: over-determined, {what}{m} object ({kind!r}) + {c} closure "
            f"rows for {cols} columns with grasps {'/'.join(system.grasp.kinds)}; use fewer "
            "object rows (e.g. kind 'xy' or 'position'), or point grasps (a planar robot's "
            "two-link arms cannot hold an object rigidly and still move it in x, y, theta)")
    return kind


class ClosedChain:
    """What a controller adds for a closed chain: closure rows and the wrench distribution.

    Mixed into a controller (first base), it adds the closure ``J_c qdd = -J_c-dot v``
    (the closing hand's classical acceleration relative to its grasp site, zero,
    LOCAL_WORLD_ALIGNED, rows ``system.closure_rows``) to the hard rows, and turns
    RNEA's generalized force into a :class:`CooperativeResult`.
    """

    system: CooperativeSystem
    wrenches: WrenchDistribution
    model: pin.Model
    n_momentum: int
    nb: int

    def _closed_chain(self, system: CooperativeSystem, load_sharing: str, squeeze: float,
                      cond_limit: float, name: str) -> None:
        """Set the chain's attributes (before the controller's ``__init__``)."""
        self.system = system
        self.closure_dim = len(system.closure_rows)
        self._closure_sel = row_index(system.closure_rows)
        self._hand, self._site = system.closing_frame_id, system.site_frame_id
        self.wrenches = WrenchDistribution(system, load_sharing, squeeze, cond_limit, name)

    def _constraint_count(self) -> int:
        return self.closure_dim

    def _constraint_rows(self) -> Rows:
        """Closure rows ``J_hand - J_site`` and the classical acceleration difference."""
        model, data, sel = self.model, self.data, self._closure_sel  # type: ignore[attr-defined]
        jac = pin.getFrameJacobian(model, data, self._hand, LWA)
        jac -= pin.getFrameJacobian(model, data, self._site, LWA)
        drift = (pin.getFrameClassicalAcceleration(model, data, self._hand, LWA).vector
                 - pin.getFrameClassicalAcceleration(model, data, self._site, LWA).vector)
        return Rows(jac[sel], drift[sel])

    def _finish(self, force: np.ndarray, qdd: np.ndarray, eq: Equation) -> CooperativeResult:
        closure = eq.hard.jacobian[self.n_momentum: self.n_momentum + self.closure_dim]
        grasp, squeeze = self.wrenches(self.data, force, closure)  # type: ignore[attr-defined]
        return CooperativeResult(force, qdd, self.nb, grasp, squeeze, self.system.actuated_v)


class CooperativeFullOrderController(ClosedChain, FullOrderController):
    """Full-order cooperative CT controller: momentum, closure and object rows.

    The paper's full-order Jacobian equation (Eqs. 6-8) for the cooperative task:
    momentum-rate rows of robot + object and the closure rows (hard), the object
    task rows, solved for all accelerations; then RNEA with the object's inertia and
    the grasp-wrench distribution. ``desired_accel`` is the object's acceleration on
    the task rows (LOCAL_WORLD_ALIGNED at the object frame origin: "xytheta" planar,
    "pose" 3D).

    Args:
        system: The cooperative system (the controller's model of it).
        kind: Object task kind (default "xytheta" for a planar robot, "pose" in 3D).
        load_sharing: "min-torque" (default) or "equal"; see
            :class:`~ffct.controllers.wrenches.WrenchDistribution`.
        squeeze: Squeeze setpoint [N] (default 0: no internal force).
        method: "augmented" or "structured" (see
            :class:`~ffct.controllers.full_order.FullOrderController`).
        damping: Damped least squares on the object rows (the closure stays exact).
        posture: Secondary objective for redundant systems (joint and pin columns).
        cond_limit: Largest accepted condition number.

    Raises:
        TaskError: Not a cooperative system, an over-determined equation, or bad
            options.
    """

    name = "cooperative-full-order"

    def __init__(self, system: CooperativeSystem, kind: str | None = None, *,
                 load_sharing: str = "min-torque", squeeze: float = 0.0,
                 method: str = "augmented", damping: float = 0.0,
                 posture: Posture | None = None, cond_limit: float = COND_LIMIT) -> None:
        kind = _check_system(system, kind, True, "cooperative full-order")
        self._closed_chain(system, load_sharing, squeeze, cond_limit, self.name)
        super().__init__(system.assembly, [EndpointTask(system.object_frame, kind)],
                         method=method, damping=damping, posture=posture,
                         cond_limit=cond_limit)


class CooperativeSimplifiedController(ClosedChain, SimplifiedController):
    """Simplified cooperative CT controller: body acceleration assumed, body velocity kept.

    The paper's simplified controller (Eqs. 9-12) for the cooperative task: the
    closure (hard) and object rows over the joint columns (both arms, and the
    object's pin joint for two point grasps) in one solve, with drift terms and RNEA
    at the full state, body velocity included. The body rows of RNEA are a residual,
    ignored.

    Args:
        system: The cooperative system (the controller's model of it).
        kind: Object task kind (default "xytheta" planar, "pose" in 3D).
        load_sharing: "min-torque" (default) or "equal"; see
            :class:`~ffct.controllers.wrenches.WrenchDistribution`.
        squeeze: Squeeze setpoint [N].
        damping: Damped least squares on the object rows (the closure stays exact).
        posture: Secondary objective for redundant systems.
        cond_limit: Largest accepted condition number.

    Raises:
        TaskError: Not a cooperative system, an over-determined equation, or bad
            options.
    """

    name = "cooperative-simplified"
    matrix_name = "cooperative arm Jacobian"

    def __init__(self, system: CooperativeSystem, kind: str | None = None, *,
                 load_sharing: str = "min-torque", squeeze: float = 0.0,
                 damping: float = 0.0, posture: Posture | None = None,
                 cond_limit: float = COND_LIMIT) -> None:
        kind = _check_system(system, kind, False, "cooperative simplified")
        self._closed_chain(system, load_sharing, squeeze, cond_limit, self.name)
        super().__init__(system.assembly, [EndpointTask(system.object_frame, kind)],
                         split_arms=False, damping=damping, posture=posture,
                         cond_limit=cond_limit)


#: The cooperative controllers by the names reports use.
COOPERATIVE_CONTROLLERS = MappingProxyType({
    "cooperative-full": CooperativeFullOrderController,
    "cooperative-simplified": CooperativeSimplifiedController,
})


@dataclass(frozen=True)
class ObjectOpenLoop:
    """Open-loop response of the object task on a plant, Eqs. (14)-(15).

    ``a_actual = T a_des + f_NL`` on the controller's object task rows.

    Attributes:
        t: ``T = d a_actual / d a_des`` (m, m), column i the response to a unit
            desired acceleration on row i, ``f_NL`` removed.
        f_nl: The response to ``a_des = 0`` (m,) [m/s^2, rad/s^2].
        labels: Row names ("x", "y", "rz", ...), world axes.
    """

    t: np.ndarray
    f_nl: np.ndarray
    labels: tuple[str, ...]

    def deviation(self) -> float:
        """Largest entry of ``|T - I|``: the loop-gain change and cross coupling."""
        return float(np.abs(self.t - np.eye(self.t.shape[0])).max())


def object_open_loop(controller: CooperativeFullOrderController | CooperativeSimplifiedController,
                     plant: object, q: np.ndarray, v: np.ndarray) -> ObjectOpenLoop:
    """``T`` and ``f_NL`` of a cooperative controller's object task on a plant.

    The controller's torques for ``a_des = 0`` and for each unit ``a_des = e_i``
    are applied to the plant (``plant.forward_dynamics``), and the object's actual
    acceleration is measured there (``plant.object_acceleration``). Both are linear
    in ``a_des``, so the differences are exact.

    Args:
        controller: A cooperative controller (its own model of the system).
        plant: The truth model, e.g. :class:`ffct.simulation.closed_chain.ClosedChainPlant`
            built on a system with the same coordinates.
        q: System configuration (nq,).
        v: System velocity (nv,).

    Raises:
        ConfigurationError: Controller and plant of different sizes.
    """
    if getattr(plant, "nv", None) != controller.nv:
        raise ConfigurationError("plant", f"the plant has nv={getattr(plant, 'nv', None)} but "
                                 f"the controller nv={controller.nv}; build both on systems "
                                 "with the same robot and grasp kinds")
    rows = list(controller.tasks[0].rows)
    m = len(rows)

    def response(a_des: np.ndarray) -> np.ndarray:
        res = controller.compute(q, v, a_des)
        qdd = plant.forward_dynamics(q, v, res.tau)  # type: ignore[attr-defined]
        return plant.object_acceleration(q, v, qdd)[rows]  # type: ignore[attr-defined]

    f_nl = response(np.zeros(m))
    t = np.empty((m, m))
    for i in range(m):
        t[:, i] = response(np.eye(m)[i]) - f_nl
    return ObjectOpenLoop(t, f_nl, tuple(_ROW_LABELS[r] for r in rows))


# ------------------------------------------------------------------------ report
def _sweep_rows(system: CooperativeSystem, which: str,
                factors: np.ndarray) -> list[tuple[float, np.ndarray]]:
    """The simplified controller's object T at rest, over a mass factor."""
    from ffct.simulation.closed_chain import ClosedChainPlant

    out = []
    for f in factors:
        scaled = system.with_scaled_masses(**{which: float(f)})
        ctrl = CooperativeSimplifiedController(scaled)
        res = object_open_loop(ctrl, ClosedChainPlant(scaled), scaled.q_grasp,
                               np.zeros(scaled.nv))
        out.append((float(f), _clean(res.t)))
    return out


def _clean(t: np.ndarray) -> np.ndarray:
    """Round-off (and its sign) removed from exact zeros, for printing."""
    return np.where(np.abs(t) < 1e-10, 0.0, t)


def report_section(ctx: object) -> object:
    """The cooperative section of ``ffct reproduce``: our object T beside Eq. (17).

    Computes, for :func:`ffct.objects.paper_cooperative_system` (the Table 1 robot
    and a 6.9 kg object, ffct's conventions for what the paper leaves open), the
    simplified and full-order controllers' T on the closed-chain plant, a rigid +
    point variant, and T over body and object mass factors (the Figs. 1-2 sweeps for
    the cooperative task); writes ``cooperative_t.csv`` and records the claims.

    Args:
        ctx: The report's :class:`~ffct.report.ReportContext`.

    Returns:
        The section's :class:`~ffct.report.SectionOutput`.
    """
    from ffct.analysis.paper import PAPER_COOPERATIVE_PAYLOAD, PAPER_T_COOPERATIVE
    from ffct.objects import paper_cooperative_system
    from ffct.report import SectionOutput, fmt, matrix, pct, table
    from ffct.simulation.closed_chain import ClosedChainPlant

    system = paper_cooperative_system()
    q, v = system.q_grasp, np.zeros(system.nv)
    plant = ClosedChainPlant(system)
    simple = object_open_loop(CooperativeSimplifiedController(system), plant, q, v)
    full = object_open_loop(CooperativeFullOrderController(system), plant, q, v)
    heavy_system = system.with_scaled_masses(body=1e6)
    heavy = object_open_loop(CooperativeSimplifiedController(heavy_system),
                             ClosedChainPlant(heavy_system), q, v)
    q_robot = system.robot_configuration(q)
    mixed_system = CooperativeSystem.grasping(system.robot, system.object, q_robot,
                                              kinds=("rigid", "point"))
    mixed = object_open_loop(CooperativeSimplifiedController(mixed_system, "xy"),
                             ClosedChainPlant(mixed_system), mixed_system.q_grasp,
                             np.zeros(mixed_system.nv))
    t_simple, t_mixed = _clean(simple.t), _clean(mixed.t)
    xy = t_simple[:2, :2]
    xy_dev = float(np.abs(xy - np.eye(2)).max())
    paper_dev = float(np.abs(PAPER_T_COOPERATIVE - np.eye(2)).max())
    length = float(np.linalg.norm(np.diff(system.grasp_points(q), axis=0)))
    factors = np.logspace(-3, 3, 7 if getattr(ctx, "fast", False) else 13)
    sweeps = {which: _sweep_rows(system, which, factors) for which in ("body", "obj")}
    path = ctx.path("cooperative_t.csv")  # type: ignore[attr-defined]
    lines = ["parameter,factor,T_xx,T_xy,T_yx,T_yy,T_thth,T_thy_rad_per_m,max_xy_dev"]
    rows = []
    for which, label in (("body", "body"), ("obj", "object")):
        for f, t in sweeps[which]:
            dev = float(np.abs(t[:2, :2] - np.eye(2)).max())
            lines.append(f"{label},{f:.6g},{t[0, 0]:.8f},{t[0, 1]:.8f},{t[1, 0]:.8f},"
                         f"{t[1, 1]:.8f},{t[2, 2]:.8f},{t[2, 1]:.8f},{dev:.8f}")
            rows.append((label, f"{f:.3g}", fmt(t[0, 0]), fmt(t[1, 1]), fmt(t[0, 1]),
                         fmt(t[2, 2]), fmt(t[2, 1]), pct(dev)))
    path.write_text("\n".join(lines) + "\n")
    body_dev = [float(np.abs(t[:2, :2] - np.eye(2)).max()) for _, t in sweeps["body"]]
    within = [f for (f, _), d in zip(sweeps["body"], body_dev, strict=True) if d < 0.03]
    text = [
        "The Table 1 robot at its ready configuration holds a "
        f"{system.object.mass:g} kg object with both endpoints (the paper's payload: "
        f"{PAPER_COOPERATIVE_PAYLOAD:g} kg). The paper does not give the object's "
        "geometry or its grasps; ffct's choices (`ffct.objects.paper_cooperative_system`): "
        "a uniform box 0.10 m deep, as long as "
        f"the hands are apart ({length:.3f} m), 0.05 m high, its frame at the midpoint of "
        "the endpoints with the body's axes; each endpoint a point grasp (a pin: "
        "two-link arms control positions only, and two rigid grasps would leave the "
        "object one degree of freedom). The simplified cooperative controller solves "
        "the object's x, y, theta rows and the 2 closure rows over the 4 arm columns and "
        "the pin; T is measured at rest on the closed-chain plant "
        "(`ffct.controllers.cooperative.object_open_loop`, Pinocchio constraint "
        "dynamics).",
        "",
        table(["", "T"], [
            ("paper, Eq. (17) (x, y)", matrix(PAPER_T_COOPERATIVE)),
            ("ours, x, y block", matrix(xy)),
            ("ours, x, y, theta", matrix(t_simple)),
            ("ours, rigid left + point right, x, y task", matrix(t_mixed)),
            ("ours, body mass x 1e6", f"identity to {heavy.deviation():.1e}"),
            ("ours, full-order controller", f"identity to {full.deviation():.1e}"),
        ]),
        "",
        f"The x, y block deviates from the identity by at most {pct(xy_dev)} (the paper's "
        f"Eq. 17: {pct(paper_dev)}); at the mirror-symmetric ready pose our x-y coupling "
        "is zero. The theta row is in rad/s^2 per m/s^2: a desired y acceleration also "
        f"turns the object by {fmt(t_simple[2, 1], 4)} rad/s^2 per m/s^2 "
        f"({pct(t_simple[2, 1] * length / 2)} of the y acceleration, at the grasp points), "
        "through the body's reaction, which the simplified model neglects; the paper "
        "does not report that row.",
        "",
        "Over mass factors (`cooperative_t.csv`; the object factor scales its mass and "
        "inertia, the body factor the body's):",
        "",
        table(["factor on", "factor", "T_xx", "T_yy", "T_xy", "T_thth", "T_thy [rad/m]",
               "max |T_xy-block - I|"], rows),
    ]
    ctx.claim(  # type: ignore[attr-defined]
        "cooperative T close to the identity for a 6.9 kg object (Eq. 17)",
        matrix(PAPER_T_COOPERATIVE), f"{matrix(xy)} (x, y block)",
        "holds" if xy_dev < 0.01 else "does not hold")
    ctx.claim(  # type: ignore[attr-defined]
        "cooperative full-order controller is exact (T = I)", "T = I",
        f"|T - I| = {full.deviation():.1e}",
        "holds" if full.deviation() < 1e-9 else "does not hold")
    ctx.claim(  # type: ignore[attr-defined]
        "cooperative T within 3% over body mass factors 1e-3..1e3 (as Fig. 1)", "<= 3%",
        f"x, y block within 3% for factors {within[0]:.3g}..{within[-1]:.3g}" if within
        else "nowhere within 3%",
        "holds" if len(within) == len(factors) else "holds in part" if within
        else "does not hold")
    return SectionOutput("\n".join(text), (path,))
