"""Compiled kernels of the controllers' hot path (numba).

The linear algebra of one control step acts on matrices of size 2 to ~20, where a
call into numpy or LAPACK from Python costs more than the arithmetic (0.3-1 us per
call, about one Pinocchio RNEA). These kernels gather the rows, form the right-hand
side, factor, estimate the condition number and solve in one compiled call.

The algorithms are the textbook ones whose operations :mod:`ffct.analysis.opcount`
counts: Gaussian elimination with partial pivoting and back substitution for square
systems, Cholesky for the Gram matrix of least-norm solves. Every solve also returns
a 1-norm condition-number estimate (Hager's method as refined by Higham, the one
LAPACK's ``xGECON`` uses), for a few extra triangular solves.

All kernels work in place on caller-owned buffers and return the condition estimate
(``inf`` for an exactly singular matrix, ``nan`` if an input was not finite).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_JIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}

# ---------------------------------------------------------------- dense LU


@njit(**_JIT)
def _finite_or_nan(x: np.ndarray, cond: float) -> float:
    """``cond``, or NaN if any entry of x is not finite (a non-finite input upstream)."""
    s = 0.0
    for i in range(x.shape[0]):
        s += x[i] * 0.0  # NaN for NaN or +-inf entries, 0 otherwise
    return cond if s == 0.0 else np.nan


@njit(**_JIT)
def norm1(a: np.ndarray) -> float:
    """1-norm (largest absolute column sum) of a matrix."""
    best = 0.0
    for j in range(a.shape[1]):
        s = 0.0
        for i in range(a.shape[0]):
            s += abs(a[i, j])
        if s > best or s != s:
            best = s
    return best


@njit(**_JIT)
def lu_factor(a: np.ndarray, piv: np.ndarray) -> bool:
    """LU with partial pivoting in place (``P a = L U``); False if a pivot is zero."""
    n = a.shape[0]
    for k in range(n):
        p = k
        best = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > best:
                best = abs(a[i, k])
                p = i
        piv[k] = p
        if best == 0.0 or best != best:
            return False
        if p != k:
            for j in range(n):
                t = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = t
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            f = a[i, k] * inv
            a[i, k] = f
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
    return True


@njit(**_JIT)
def lu_solve(a: np.ndarray, piv: np.ndarray, b: np.ndarray) -> None:
    """Solve ``A x = b`` in place with the factors of :func:`lu_factor`; b is (n,)."""
    n = a.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            t = b[k]
            b[k] = b[p]
            b[p] = t
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= a[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * b[j]
        b[i] = s / a[i, i]


@njit(**_JIT)
def lu_solve_transposed(a: np.ndarray, piv: np.ndarray, b: np.ndarray) -> None:
    """Solve ``A^T x = b`` in place with the factors of :func:`lu_factor`."""
    n = a.shape[0]
    for i in range(n):  # U^T w = b
        s = b[i]
        for j in range(i):
            s -= a[j, i] * b[j]
        b[i] = s / a[i, i]
    for i in range(n - 1, -1, -1):  # L^T u = w
        s = b[i]
        for j in range(i + 1, n):
            s -= a[j, i] * b[j]
        b[i] = s
    for k in range(n - 1, -1, -1):  # x = P^T u
        p = piv[k]
        if p != k:
            t = b[k]
            b[k] = b[p]
            b[p] = t


@njit(**_JIT)
def lu_solve_columns(a: np.ndarray, piv: np.ndarray, b: np.ndarray) -> None:
    """Solve ``A X = B`` in place for a matrix of right-hand sides B (n, k)."""
    col = np.empty(a.shape[0])
    for c in range(b.shape[1]):
        for i in range(a.shape[0]):
            col[i] = b[i, c]
        lu_solve(a, piv, col)
        for i in range(a.shape[0]):
            b[i, c] = col[i]


@njit(**_JIT)
def _inverse_norm1_estimate(a: np.ndarray, piv: np.ndarray, symmetric: bool) -> float:
    """Estimate ``|A^-1|_1`` from factors (Hager 1984, Higham 1988; LAPACK xLACON).

    ``symmetric`` means ``a`` holds a Cholesky factor (``A^-T = A^-1``).
    """
    n = a.shape[0]
    x = np.full(n, 1.0 / n)
    y = np.empty(n)
    est = 0.0
    last_j = -1
    for it in range(5):
        for i in range(n):
            y[i] = x[i]
        if symmetric:
            chol_solve(a, y)
        else:
            lu_solve(a, piv, y)
        est = 0.0
        for i in range(n):
            est += abs(y[i])
        for i in range(n):
            x[i] = 1.0 if y[i] >= 0.0 else -1.0
        if symmetric:
            chol_solve(a, x)
        else:
            lu_solve_transposed(a, piv, x)
        j = 0
        zmax = abs(x[0])
        for i in range(1, n):
            if abs(x[i]) > zmax:
                zmax = abs(x[i])
                j = i
        if it > 0 and (j == last_j or zmax <= est):
            break
        last_j = j
        for i in range(n):
            x[i] = 0.0
        x[j] = 1.0
    # Higham's alternative vector guards against the estimator's rare failures
    for i in range(n):
        y[i] = (1.0 if i % 2 == 0 else -1.0) * (1.0 + i / max(n - 1, 1))
    if symmetric:
        chol_solve(a, y)
    else:
        lu_solve(a, piv, y)
    alt = 0.0
    for i in range(n):
        alt += abs(y[i])
    alt = 2.0 * alt / (3.0 * n)
    return max(est, alt)


@njit(**_JIT)
def lu_condition(a: np.ndarray, piv: np.ndarray, anorm: float) -> float:
    """1-norm condition estimate of A from its LU factors and ``|A|_1``."""
    return anorm * _inverse_norm1_estimate(a, piv, False)


# ---------------------------------------------------------------- Cholesky


@njit(**_JIT)
def chol_factor(g: np.ndarray) -> bool:
    """Cholesky ``G = L L^T`` in place (lower triangle); False if not positive definite."""
    m = g.shape[0]
    for j in range(m):
        s = g[j, j]
        for k in range(j):
            s -= g[j, k] * g[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        g[j, j] = d
        for i in range(j + 1, m):
            s2 = g[i, j]
            for k in range(j):
                s2 -= g[i, k] * g[j, k]
            g[i, j] = s2 / d
    return True


@njit(**_JIT)
def chol_solve(g: np.ndarray, b: np.ndarray) -> None:
    """Solve ``G x = b`` in place with the factor of :func:`chol_factor`."""
    m = g.shape[0]
    for i in range(m):
        s = b[i]
        for k in range(i):
            s -= g[i, k] * b[k]
        b[i] = s / g[i, i]
    for i in range(m - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, m):
            s -= g[k, i] * b[k]
        b[i] = s / g[i, i]


# ---------------------------------------------------------------- solves


@njit(**_JIT)
def solve_square(a: np.ndarray, b: np.ndarray, piv: np.ndarray) -> float:
    """Solve ``a x = b`` in place (a becomes its LU, b becomes x); returns cond_1(a)."""
    anorm = norm1(a)
    if anorm != anorm:
        return np.nan
    if not lu_factor(a, piv):
        return np.inf
    cond = lu_condition(a, piv, anorm)
    lu_solve(a, piv, b)
    return _finite_or_nan(b, cond)


@njit(**_JIT)
def solve_least_norm(a: np.ndarray, r: np.ndarray, damping2: float, g: np.ndarray,
                     x: np.ndarray) -> float:
    """``x = a^T (a a^T + damping2 I)^-1 r`` for a wide ``a`` (m <= n).

    Returns the 1-norm condition estimate of ``a a^T`` square-rooted, which
    approximates cond(a) (exactly so in the 2-norm). ``g`` is an (m, m) work buffer
    and ``r`` is overwritten.
    """
    m, n = a.shape
    for i in range(m):
        for j in range(i + 1):
            s = 0.0
            for k in range(n):
                s += a[i, k] * a[j, k]
            g[i, j] = s
            g[j, i] = s
        g[i, i] += damping2
    gnorm = norm1(g)
    if gnorm != gnorm:
        return np.nan
    if not chol_factor(g):
        return np.inf
    cond = math.sqrt(gnorm * _inverse_norm1_estimate(g, np.empty(0, np.int64), True))
    chol_solve(g, r)
    for k in range(n):
        s = 0.0
        for i in range(m):
            s += a[i, k] * r[i]
        x[k] = s
    return _finite_or_nan(x, cond)


# ---------------------------------------------------------------- controller rows


def block_index(rows: np.ndarray, desired_rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Pack a block's rows, desired-acceleration rows and columns into one int64 array.

    Layout ``[m, n, rows (m), desired_rows (m), cols (n)]``: one argument instead of
    three keeps the compiled call cheap (numba types every array argument per call).
    """
    m, n = len(rows), len(cols)
    if len(desired_rows) != m:
        raise ValueError("rows and desired_rows differ in length")
    return np.concatenate([[m, n], rows, desired_rows, cols]).astype(np.int64)


@njit(**_JIT)
def gather_task(jac: np.ndarray, djac: np.ndarray, v: np.ndarray, desired: np.ndarray,
                index: np.ndarray, offset: int, out_a: np.ndarray, out_b: np.ndarray) -> None:
    """Copy task rows into a stacked system over all of v.

    ``A[offset+i] = J[rows[i]]`` and ``b[offset+i] = a_des[desired_rows[i]] - (J-dot
    v)[rows[i]]``, with ``index`` from :func:`block_index` (its columns are unused).
    """
    m = index[0]
    nv = v.shape[0]
    for i in range(m):
        r = index[2 + i]
        s = desired[index[2 + m + i]]
        for k in range(nv):
            out_a[offset + i, k] = jac[r, k]
            s -= djac[r, k] * v[k]
        out_b[offset + i] = s


@njit(**_JIT)
def simplified_block(jac: np.ndarray, djac: np.ndarray, v: np.ndarray, desired: np.ndarray,
                     index: np.ndarray, start: int, state: np.ndarray,
                     qdd: np.ndarray) -> float:
    """One arm block of the simplified controller, Eqs. (12)-(13), written into qdd.

    Rows of the endpoint Jacobian ``jac`` over the arm columns (``index[start:]``
    as laid out by :func:`block_index`); right-hand side ``a_des - J-dot v - J_b
    qdd_b``. Square and undamped: LU. Otherwise the least-norm (or damped) solution
    closest to the posture accelerations ``x0 = kp xref - kv v`` on the block's
    columns. ``state`` is laid out by :func:`simplified_state`. Returns the condition
    estimate.
    """
    m = index[start]
    n = index[start + 1]
    rows = start + 2
    drows = rows + m
    cols = drows + m
    nv = v.shape[0]
    damping2, kp, kv = state[0], state[1], state[2]
    xref = state.shape[0] - nv  # posture error offset
    nb = xref - 4 if state[3] != 0.0 else 0  # zero body acceleration (Eq. 9) or Eq. (13)
    a = np.empty((m, n))
    b = np.empty(m)
    for i in range(m):
        r = index[rows + i]
        s = desired[index[drows + i]]
        for k in range(nv):
            s -= djac[r, k] * v[k]
        for k in range(nb):
            s -= jac[r, k] * state[4 + k]
        for k in range(n):
            a[i, k] = jac[r, index[cols + k]]
        b[i] = s
    if m == n and damping2 == 0.0:
        cond = solve_square(a, b, np.empty(n, np.int64))
        if cond == cond and cond != np.inf:
            for k in range(n):
                qdd[index[cols + k]] = b[k]
        return cond
    x0 = np.empty(n)
    for k in range(n):
        c = index[cols + k]
        x0[k] = kp * state[xref + c] - kv * v[c]
    for i in range(m):
        s = b[i]
        for k in range(n):
            s -= a[i, k] * x0[k]
        b[i] = s
    x = np.empty(n)
    cond = solve_least_norm(a, b, damping2, np.empty((m, m)), x)
    for k in range(n):
        qdd[index[cols + k]] = x[k] + x0[k]
    return cond


def simplified_state(nb: int, nv: int, damping2: float, kp: float, kv: float) -> np.ndarray:
    """The float state of :func:`simplified_block`, one array to keep the call cheap.

    Layout ``[damping^2, kp, kv, known, body_accel (nb), xref (nv)]``, where
    ``known`` is 0 for zero body acceleration or 1 for a known one in ``body_accel``,
    and ``xref`` is the posture error ``q_ref - q`` in the tangent space.
    """
    state = np.zeros(4 + nb + nv)
    state[:3] = damping2, kp, kv
    return state


def steps_index(blocks: list[np.ndarray]) -> np.ndarray:
    """Concatenate :func:`block_index` arrays: ``[k, start_0, ..., start_{k-1}, ...]``.

    Block ``b`` starts at ``index[1 + b]``; all blocks of a controller share one array.
    """
    k = len(blocks)
    starts, pos = [], 1 + k
    for b in blocks:
        starts.append(pos)
        pos += len(b)
    return np.concatenate([[k], starts, *blocks]).astype(np.int64)


@njit(**_JIT)
def momentum_rows(ag: np.ndarray, dag: np.ndarray, v: np.ndarray, rate: np.ndarray,
                  rows: np.ndarray, out_a: np.ndarray, out_b: np.ndarray) -> None:
    """Momentum-rate rows, Eq. (7).

    ``A[i] = A_g[rows[i]]`` and ``b[i] = h-dot_i - (A_g-dot v)[rows[i]]``.
    """
    nv = v.shape[0]
    for i in range(rows.shape[0]):
        r = rows[i]
        s = rate[i]
        for k in range(nv):
            out_a[i, k] = ag[r, k]
            s -= dag[r, k] * v[k]
        out_b[i] = s


@njit(**_JIT)
def full_augmented(a: np.ndarray, b: np.ndarray, qdd: np.ndarray) -> float:
    """The paper's single augmented solve, Eq. (8): square ``a qdd = b``."""
    cond = solve_square(a, b, np.empty(a.shape[0], np.int64))
    for k in range(qdd.shape[0]):
        qdd[k] = b[k]
    return cond


@njit(**_JIT)
def full_kkt(a: np.ndarray, b: np.ndarray, nb: int, v: np.ndarray, params: np.ndarray,
             xref: np.ndarray, qdd: np.ndarray) -> float:
    """Augmented form of a redundant (or damped) full-order problem.

    Minimize ``|qdd_m - x0|^2`` with ``x0 = kp xref - kv v`` (joint columns; the body
    columns are free) subject to
    the momentum rows (first ``nb`` rows, always exact) and the task rows (exact, or
    soft with weight ``1 / damping2``). One LU of the symmetric indefinite system
    ``[[S, A^T], [A, -damping2 P]]``, ``params = (damping^2, kp, kv)``.
    """
    damping2, kp, kv = params[0], params[1], params[2]
    m, n = a.shape
    k = np.zeros((n + m, n + m))
    rhs = np.zeros(n + m)
    for j in range(nb, n):
        k[j, j] = 1.0
        rhs[j] = kp * xref[j] - kv * v[j]
    for i in range(m):
        for j in range(n):
            k[n + i, j] = a[i, j]
            k[j, n + i] = a[i, j]
        rhs[n + i] = b[i]
        if i >= nb:
            k[n + i, n + i] = -damping2
    cond = solve_square(k, rhs, np.empty(n + m, np.int64))
    for j in range(n):
        qdd[j] = rhs[j]
    return cond


@njit(**_JIT)
def full_structured(a: np.ndarray, b: np.ndarray, nb: int, v: np.ndarray, params: np.ndarray,
                    xref: np.ndarray, qdd: np.ndarray) -> float:
    """Full-order solve with the body columns eliminated (a Schur complement).

    ``a`` stacks the momentum rows (first ``nb``) on the task rows. With
    ``H = [H_b H_m]`` the momentum rows and ``J = [J_b J_m]`` the task rows:
    ``X = H_b^-1 [H_m | b_h]``, ``J* = J_m - J_b X_m`` (the generalized Jacobian),
    ``J* qdd_m = b_t - J_b X_b`` (LU if square, least norm around the posture
    ``x0 = kp xref - kv v`` otherwise), then
    ``qdd_b = X_b - X_m qdd_m``, ``params = (damping^2, kp, kv)``. Returns the worse
    of the two condition estimates.
    """
    damping2, kp, kv = params[0], params[1], params[2]
    m_all, n = a.shape
    nm = n - nb
    mt = m_all - nb
    hb = np.empty((nb, nb))
    x = np.empty((nb, nm + 1))
    for i in range(nb):
        for j in range(nb):
            hb[i, j] = a[i, j]
        for j in range(nm):
            x[i, j] = a[i, nb + j]
        x[i, nm] = b[i]
    piv = np.empty(nb, np.int64)
    hnorm = norm1(hb)
    if hnorm != hnorm:
        return np.nan
    if not lu_factor(hb, piv):
        return np.inf
    cond_b = lu_condition(hb, piv, hnorm)
    lu_solve_columns(hb, piv, x)
    js = np.empty((mt, nm))
    bs = np.empty(mt)
    for i in range(mt):
        for j in range(nm):
            s = a[nb + i, nb + j]
            for k in range(nb):
                s -= a[nb + i, k] * x[k, j]
            js[i, j] = s
        s = b[nb + i]
        for k in range(nb):
            s -= a[nb + i, k] * x[k, nm]
        bs[i] = s
    xm = np.empty(nm)
    if mt == nm and damping2 == 0.0:
        cond = solve_square(js, bs, np.empty(nm, np.int64))
        for j in range(nm):
            xm[j] = bs[j]
    else:
        x0 = np.empty(nm)
        for j in range(nm):
            x0[j] = kp * xref[nb + j] - kv * v[nb + j]
        for i in range(mt):
            s = bs[i]
            for j in range(nm):
                s -= js[i, j] * x0[j]
            bs[i] = s
        cond = solve_least_norm(js, bs, damping2, np.empty((mt, mt)), xm)
        for j in range(nm):
            xm[j] += x0[j]
    for j in range(nm):
        qdd[nb + j] = xm[j]
    for i in range(nb):
        s = x[i, nm]
        for j in range(nm):
            s -= x[i, j] * xm[j]
        qdd[i] = s
    return max(cond, cond_b) if cond == cond else cond


@njit(**_JIT)
def dense_solve(a: np.ndarray, b: np.ndarray, v: np.ndarray, params: np.ndarray,
                xref: np.ndarray, qdd: np.ndarray) -> float:
    """Solve ``a qdd = b`` over all columns.

    LU if square and undamped, else the least-norm (or damped) solution closest to
    ``x0 = kp xref - kv v``, with ``params = (damping^2, kp, kv)``.
    """
    damping2, kp, kv = params[0], params[1], params[2]
    m, n = a.shape
    if m == n and damping2 == 0.0:
        cond = solve_square(a, b, np.empty(n, np.int64))
        for j in range(n):
            qdd[j] = b[j]
        return cond
    x0 = np.empty(n)
    for j in range(n):
        x0[j] = kp * xref[j] - kv * v[j]
    for i in range(m):
        s = b[i]
        for j in range(n):
            s -= a[i, j] * x0[j]
        b[i] = s
    cond = solve_least_norm(a, b, damping2, np.empty((m, m)), qdd)
    for j in range(n):
        qdd[j] += x0[j]
    return cond
