"""Fixed-step integrators on the configuration Lie group.

The body pose of a free-flyer lives on SE(3) (SE(2) for a planar base) and its
velocity is a body-frame twist, so the state cannot be integrated as a flat vector.
Both integrators move configurations with ``pin.integrate`` (the group exponential):

- :func:`rkmk4_step`: the classical fourth-order Runge-Kutta method in the
  Munthe-Kaas form. Stages are taken in the local coordinates ``theta`` of the
  group around the step's start, whose rate is ``dexp^-1(theta) v``; the inverse
  ``dexp`` is the body block of ``pin.dIntegrate`` (joints are flat). Order 4 on
  the group, so momentum is conserved to ~1e-12 per second at 1 kHz.
- :func:`semi_implicit_euler_step`: ``v += dt a; q = integrate(q, dt v)``, first
  order, one dynamics evaluation: for speed when accuracy does not matter.

A step takes a ``dynamics(q, v) -> qdd`` callable (the plant with the held torques)
so that state-dependent forces (joint springs, friction) act inside every stage.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
from numba import njit

Dynamics = Callable[[np.ndarray, np.ndarray], np.ndarray]


@njit(cache=True, nogil=True)
def _dexp_inverse(jac: np.ndarray, w: np.ndarray, nb: int, out: np.ndarray) -> None:
    """``out = J^-1 w`` for ``J = dIntegrate/dv``: solve the body block, copy joints."""
    n = w.shape[0]
    for i in range(nb, n):
        out[i] = w[i]
    if nb == 0:
        return
    a = np.empty((nb, nb))
    b = np.empty(nb)
    for i in range(nb):
        b[i] = w[i]
        for j in range(nb):
            a[i, j] = jac[i, j]
    for k in range(nb):  # Gaussian elimination, partial pivoting (J is near identity)
        p = k
        for i in range(k + 1, nb):
            if abs(a[i, k]) > abs(a[p, k]):
                p = i
        if p != k:
            for j in range(nb):
                t = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = t
            t = b[k]
            b[k] = b[p]
            b[p] = t
        for i in range(k + 1, nb):
            f = a[i, k] / a[k, k]
            for j in range(k, nb):
                a[i, j] -= f * a[k, j]
            b[i] -= f * b[k]
    for i in range(nb - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, nb):
            s -= a[i, j] * out[j]
        out[i] = s / a[i, i]


@njit(cache=True, nogil=True)
def _first_stage(h: float, v: np.ndarray, a: np.ndarray, theta: np.ndarray,
                 v_next: np.ndarray) -> None:
    """``theta = h v`` (``dexp^-1(0) = I``) and ``v_next = v + h a``."""
    for i in range(v.shape[0]):
        theta[i] = h * v[i]
        v_next[i] = v[i] + h * a[i]


@njit(cache=True, nogil=True)
def _mid_stage(jac: np.ndarray, nb: int, v_stage: np.ndarray, h: float, v: np.ndarray,
               a: np.ndarray, k: np.ndarray, theta: np.ndarray, v_next: np.ndarray) -> None:
    """``k = dexp^-1 v_stage``, then ``theta = h k`` and ``v_next = v + h a``."""
    _dexp_inverse(jac, v_stage, nb, k)
    for i in range(v.shape[0]):
        theta[i] = h * k[i]
        v_next[i] = v[i] + h * a[i]


@njit(cache=True, nogil=True)
def _last_stage(jac: np.ndarray, nb: int, v4: np.ndarray, dt: float, v: np.ndarray,
                k2: np.ndarray, k3: np.ndarray, k4: np.ndarray, a1: np.ndarray,
                a2: np.ndarray, a3: np.ndarray, a4: np.ndarray, theta: np.ndarray,
                v_new: np.ndarray) -> None:
    """``k4 = dexp^-1 v4``; the Runge-Kutta sums of the step into theta and v_new."""
    _dexp_inverse(jac, v4, nb, k4)
    c = dt / 6.0
    for i in range(v.shape[0]):
        theta[i] = c * (v[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
        v_new[i] = v[i] + c * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i])


class RKMK4:
    """Fourth-order Runge-Kutta-Munthe-Kaas steps for one model.

    Args:
        model: The plant's Pinocchio model.
        body_nv: Size of the body block of v (6, 3 or 0).
    """

    order = 4

    def __init__(self, model: pin.Model, body_nv: int) -> None:
        self.model = model
        self.nb = body_nv
        nv = model.nv
        self._th = np.empty(nv)
        self._vs = [np.empty(nv) for _ in range(3)]
        self._ks = [np.empty(nv) for _ in range(3)]
        self._no_jac = np.zeros((0, 0))

    def _jac(self, q: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """``d integrate(q, theta) / d theta``; only its body block is used."""
        if self.nb:
            return pin.dIntegrate(self.model, q, theta, pin.ArgumentPosition.ARG1)
        return self._no_jac

    def step(self, dynamics: Dynamics, q: np.ndarray, v: np.ndarray,
             dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance ``(q, v)`` by ``dt`` [s]; returns the new configuration and velocity."""
        model, integrate, nb = self.model, pin.integrate, self.nb
        th, (v2, v3, v4), (k2, k3, k4) = self._th, self._vs, self._ks
        half = 0.5 * dt
        a1 = dynamics(q, v)
        _first_stage(half, v, a1, th, v2)                       # stage 2 at theta = dt/2 k1
        a2 = dynamics(integrate(model, q, th), v2)
        _mid_stage(self._jac(q, th), nb, v2, half, v, a2, k2, th, v3)
        a3 = dynamics(integrate(model, q, th), v3)
        _mid_stage(self._jac(q, th), nb, v3, dt, v, a3, k3, th, v4)
        a4 = dynamics(integrate(model, q, th), v4)
        v_new = np.empty(v.shape[0])
        _last_stage(self._jac(q, th), nb, v4, dt, v, k2, k3, k4, a1, a2, a3, a4, th, v_new)
        return integrate(model, q, th), v_new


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


INTEGRATORS: dict[str, type[RKMK4] | type[SemiImplicitEuler]] = {
    "rk4": RKMK4,
    "euler": SemiImplicitEuler,
}
