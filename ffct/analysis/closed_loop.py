"""Closed-loop consequences of the open-loop ``T`` under the PD law, Eqs. (18)-(20).

With ``a = T a_des`` (Eq. 14, :mod:`ffct.analysis.open_loop`) and the PD law
``a_des = a_ref + Kv e' + Kp e``, each diagonal entry of ``T`` is a loop gain that
changes the bandwidth and damping (Eqs. 18-19) and each off-diagonal entry leaks one
axis' acceleration into another (Eq. 20).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ffct.analysis.open_loop import OpenLoopError
from ffct.errors import ConfigurationError
from ffct.simulation.scenarios.paper import PAPER_KP, PAPER_KV

__all__ = ["ClosedLoopPrediction", "closed_loop_prediction"]


@dataclass(frozen=True)
class ClosedLoopPrediction:
    """Closed-loop consequences of ``T`` under the PD law ``a_des = a_ref + Kv e' + Kp e``.

    With ``a = T a_des`` the tracking error obeys ``e'' + T Kv e' + T Kp e = (I - T)
    a_ref``. Row by row, a diagonal gain ``K_g = T_ii`` scales both gains, which
    changes the bandwidth and damping by ``sqrt(K_g)`` (Eqs. 18-19); an off-diagonal
    ``K_x = T_ij`` leaks a commanded acceleration ``a_cross`` of row j into row i as
    ``e = K_x a_cross`` (Eq. 20). The coupled system's modes are exact: for each
    eigenvalue ``lambda`` of ``T``, ``omega = sqrt(lambda Kp)`` and
    ``zeta = sqrt(lambda) zeta_0``.

    Attributes:
        kp: Position gain [1/s^2].
        kv: Velocity gain [1/s].
        labels: Row labels.
        loop_gain: ``K_g`` per row, the diagonal of T.
        omega: Nominal bandwidth ``sqrt(Kp)`` [rad/s].
        zeta: Nominal damping ratio ``Kv / (2 sqrt(Kp))``.
        omega_new: Per-row bandwidth, Eq. (18) [rad/s].
        zeta_new: Per-row damping ratio, Eq. (19).
        cross_coupling: ``K_x``: T with its diagonal zeroed, (m, m).
        equivalent_mass_error: ``K_g - 1`` per row: the relative error of the
            controller's mass and inertia estimates that would change the loop gain
            as much (scaling every mass by ``1 + eps`` makes ``T = (1 + eps) I``).
        mode_gain: Eigenvalues of T (complex in general).
        mode_omega: Bandwidth of each mode [rad/s].
        mode_zeta: Damping ratio of each mode.
    """

    kp: float
    kv: float
    labels: tuple[str, ...]
    loop_gain: np.ndarray
    omega: float
    zeta: float
    omega_new: np.ndarray
    zeta_new: np.ndarray
    cross_coupling: np.ndarray
    equivalent_mass_error: np.ndarray
    mode_gain: np.ndarray
    mode_omega: np.ndarray
    mode_zeta: np.ndarray

    def cross_coupling_error(self, a_cross: np.ndarray) -> np.ndarray:
        """Acceleration error of each row for commanded accelerations ``a_cross`` (Eq. 20)."""
        return self.cross_coupling @ np.asarray(a_cross, dtype=float)

    def error_response(self, frequency: float) -> np.ndarray:
        """Tracking-error amplitude per reference-acceleration amplitude at a frequency.

        The complex matrix ``(-w^2 I + j w T Kv + T Kp)^-1 (I - T)`` (position error
        [m] per [m/s^2] of a sinusoidal reference acceleration at ``w`` [rad/s]).
        """
        t_mat = np.diag(self.loop_gain) + self.cross_coupling
        w = float(frequency)
        eye = np.eye(t_mat.shape[0])
        lhs = -w * w * eye + 1j * w * self.kv * t_mat + self.kp * t_mat
        return np.linalg.solve(lhs, eye - t_mat)


def closed_loop_prediction(error: OpenLoopError | np.ndarray, kp: float = PAPER_KP,
                           kv: float = PAPER_KV) -> ClosedLoopPrediction:
    """Eqs. (18)-(20) for a square ``T``, with the paper's gains by default.

    Args:
        error: An :class:`OpenLoopError` (square) or a square ``T`` array.
        kp: Position gain [1/s^2], positive.
        kv: Velocity gain [1/s], positive.

    Raises:
        ConfigurationError: A non-square T or non-positive gains.
    """
    if isinstance(error, OpenLoopError):
        if not error.square:
            raise ConfigurationError("T", f"Eqs. (18)-(20) need the desired rows measured: "
                                     f"got rows {error.labels} for {error.input_labels}")
        t_mat, labels = np.asarray(error.T), error.labels
    else:
        t_mat = np.asarray(error, dtype=float)
        labels = tuple(f"a{i}" for i in range(t_mat.shape[0]))
    if t_mat.ndim != 2 or t_mat.shape[0] != t_mat.shape[1]:
        raise ConfigurationError("T", f"must be square, got shape {t_mat.shape}")
    if not (kp > 0 and kv > 0):
        raise ConfigurationError("gains", f"kp and kv must be positive, got {kp}, {kv}")
    omega = math.sqrt(kp)
    zeta = kv / (2.0 * omega)
    gain = np.diag(t_mat).copy()
    root = np.sqrt(np.maximum(gain, 0.0))
    modes = np.linalg.eigvals(t_mat)
    if np.all(np.abs(modes.imag) < 1e-12):
        modes = modes.real
    mode_root = np.sqrt(modes.astype(complex))
    mode_root = mode_root.real if np.all(np.abs(mode_root.imag) < 1e-12) else mode_root
    return ClosedLoopPrediction(
        float(kp), float(kv), tuple(labels), gain, omega, zeta, root * omega, root * zeta,
        t_mat - np.diag(gain), gain - 1.0, modes, mode_root * omega, mode_root * zeta)
