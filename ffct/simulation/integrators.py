"""Fixed-step integrators on the configuration Lie group.

The body pose of a free-flyer lives on SE(3) (SE(2) for a planar base) and its
velocity is a body-frame twist, so the state cannot be integrated as a flat vector.
Every integrator here moves configurations with ``pin.integrate``, the group
exponential ``q exp(theta)`` (right multiplication: ``theta`` in body axes), and the
velocity as a vector:

- :class:`CommutatorFree4` (the default, ``"rk4"``): the fourth-order
  commutator-free Lie group method of Celledoni, Marthinsen and Owren (2003), the
  classical Runge-Kutta tableau written with exponentials only. No ``dexp``
  inverse, no Jacobian: each stage is one ``pin.integrate`` and one dynamics call,
  and all the vector arithmetic of a stage is one small matrix product.
- :class:`RKMK4`: the classical fourth-order Runge-Kutta method in the
  Munthe-Kaas form. Stages are taken in the local coordinates ``theta`` of the group
  around the step's start, whose rate is ``dexp^-1(theta) v``; ``dexp`` is
  ``pin.dIntegrate`` and its body block is solved with LAPACK (``dgesv``). Kept as
  an independent fourth-order method to cross-check the default against.
- :class:`SemiImplicitEuler`: ``v += dt a; q = integrate(q, dt v)``, first order,
  one dynamics evaluation: for speed when accuracy does not matter.

Both fourth-order methods conserve momentum to ~1e-12 per second at 1 kHz. A step
takes a ``dynamics(q, v) -> qdd`` callable (the plant with the held torques) so that
state-dependent forces (joint springs, friction) act inside every stage.

Why not ``pin.dDifference`` for ``dexp^-1``: Pinocchio's ``Jlog3``/``Jlog6`` carry
relative errors up to ~3e-9 for rotation angles between 5e-5 and 5e-3 rad (the
range of one physics step), which puts a floor of a few 1e-12 on a step's error;
``pin.integrate`` is exact to round-off there.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

Dynamics = Callable[[np.ndarray, np.ndarray], np.ndarray]

_ARG1 = pin.ArgumentPosition.ARG1


class CommutatorFree4:
    """The fourth-order commutator-free Lie group method (CF4) for one model.

    With the frozen fields ``F_i = (V_i, a_i)`` (stage velocity, stage
    acceleration) and ``h = dt``::

        Q2 = q exp(h/2 V1)                       V2 = v + h/2 a1
        Q3 = q exp(h/2 V2)                       V3 = v + h/2 a2
        Q4 = Q2 exp(h V3 - h/2 V1)               V4 = v + h a3
        q+ = q exp(h/12 (3 V1 + 2 V2 + 2 V3 - V4)) exp(h/12 (-V1 + 2 V2 + 2 V3 + 3 V4))
        v+ = v + h/6 (a1 + 2 a2 + 2 a3 + a4)

    with ``V1 = v`` and ``a_i = dynamics(Q_i, V_i)``. On a vector space it is the
    classical Runge-Kutta method. Every vector above is a linear combination of
    ``v, a1, ..., a4``: they are kept as the rows of one buffer and each stage's
    vectors come from one product with a constant weight matrix.

    Args:
        model: The plant's Pinocchio model.
        body_nv: Size of the body block of v (unused: the method needs no block
            structure; kept for the common integrator signature).
    """

    order = 4

    def __init__(self, model: pin.Model, body_nv: int) -> None:
        self.model = model
        self.nb = body_nv
        self._rows = np.zeros((5, model.nv))  # v, a1, a2, a3, a4
        # a stage's exponent and velocity (scratch: the dynamics must not keep them)
        self._stage = np.zeros((2, model.nv))
        self._theta, self._vel = self._stage
        self._dt = float("nan")
        self._weights: tuple[np.ndarray, ...] = ()

    def _weights_for(self, dt: float) -> tuple[np.ndarray, ...]:
        """Weight matrices (rows: the stage's exponent, then its velocity) for ``dt``."""
        if dt != self._dt:
            h = dt
            w2 = np.array([[h / 2, 0, 0, 0, 0], [1, h / 2, 0, 0, 0]])
            # theta3 = h/2 V2; V3 = v + h/2 a2
            w3 = np.array([[h / 2, h * h / 4, 0, 0, 0], [1, 0, h / 2, 0, 0]])
            # from Q2: h V3 - h/2 V1 = h/2 v + h^2/2 a2; V4 = v + h a3
            w4 = np.array([[h / 2, 0, h * h / 2, 0, 0], [1, 0, 0, h, 0]])
            c = h / 12
            wf = np.array([[6 * c, c * h, c * h, -c * h, 0],       # h/12 (3V1+2V2+2V3-V4)
                           [6 * c, c * h, c * h, 3 * c * h, 0],    # h/12 (-V1+2V2+2V3+3V4)
                           [1, h / 6, h / 3, h / 3, h / 6]])       # v + h/6 (a1+2a2+2a3+a4)
            self._weights = (w2, w3, w4, wf)
            self._dt = dt
        return self._weights

    def step(self, dynamics: Dynamics, q: np.ndarray, v: np.ndarray,
             dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance ``(q, v)`` by ``dt`` [s]; returns the new configuration and velocity."""
        model, integrate, rows, dot = self.model, pin.integrate, self._rows, np.dot
        stage, theta, vel = self._stage, self._theta, self._vel
        w2, w3, w4, wf = self._weights_for(dt)
        rows[0] = v
        rows[1] = dynamics(q, v)
        dot(w2, rows, stage)                   # np.dot with out: 2x cheaper than @ here
        q2 = integrate(model, q, theta)
        rows[2] = dynamics(q2, vel)
        dot(w3, rows, stage)
        rows[3] = dynamics(integrate(model, q, theta), vel)
        dot(w4, rows, stage)
        rows[4] = dynamics(integrate(model, q2, theta), vel)
        s = dot(wf, rows)
        return integrate(model, integrate(model, q, s[0]), s[1]), s[2]


class RKMK4:
    """Fourth-order Runge-Kutta-Munthe-Kaas steps for one model.

    Stage ``i`` sits at ``q_i = integrate(q, theta_i)``; its local-coordinate rate is
    ``k_i = dexp^-1(theta_i) v_i`` with ``dexp = pin.dIntegrate`` (argument 1),
    identity on the flat joints, so only its body block is solved.

    Args:
        model: The plant's Pinocchio model.
        body_nv: Size of the body block of v (6, 3 or 0).
    """

    order = 4

    def __init__(self, model: pin.Model, body_nv: int) -> None:
        self.model = model
        self.nb = body_nv

    def _rate(self, q: np.ndarray, theta: np.ndarray, v_stage: np.ndarray) -> np.ndarray:
        """``dexp^-1(theta) v_stage``: the body block solved, the joints copied."""
        k = v_stage.copy()
        nb = self.nb
        if nb:
            jac = pin.dIntegrate(self.model, q, theta, _ARG1)
            k[:nb] = lapack.dgesv(jac[:nb, :nb], v_stage[:nb])[2]
        return k

    def step(self, dynamics: Dynamics, q: np.ndarray, v: np.ndarray,
             dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance ``(q, v)`` by ``dt`` [s]; returns the new configuration and velocity."""
        model, integrate = self.model, pin.integrate
        half = 0.5 * dt
        a1 = dynamics(q, v)
        theta = half * v                                        # k1 = v (dexp^-1(0) = I)
        v2 = v + half * a1
        a2 = dynamics(integrate(model, q, theta), v2)
        k2 = self._rate(q, theta, v2)
        theta = half * k2
        v3 = v + half * a2
        a3 = dynamics(integrate(model, q, theta), v3)
        k3 = self._rate(q, theta, v3)
        theta = dt * k3
        v4 = v + dt * a3
        a4 = dynamics(integrate(model, q, theta), v4)
        k4 = self._rate(q, theta, v4)
        c = dt / 6.0
        theta = c * (v + 2.0 * (k2 + k3) + k4)
        return integrate(model, q, theta), v + c * (a1 + 2.0 * (a2 + a3) + a4)


class SemiImplicitEuler:
    """Symplectic (semi-implicit) Euler: first order, one dynamics call per step."""

    order = 1

    def __init__(self, model: pin.Model, body_nv: int) -> None:
        self.model = model

    def step(self, dynamics: Dynamics, q: np.ndarray, v: np.ndarray,
             dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance ``(q, v)`` by ``dt`` [s]."""
        v_new = v + dt * dynamics(q, v)
        return pin.integrate(self.model, q, dt * v_new), v_new


Integrator = CommutatorFree4 | RKMK4 | SemiImplicitEuler

INTEGRATORS: dict[str, type[Integrator]] = {
    "rk4": CommutatorFree4,
    "rkmk4": RKMK4,
    "euler": SemiImplicitEuler,
}
"""Integrators by name: ``"rk4"`` is the default fourth-order method (CF4)."""
