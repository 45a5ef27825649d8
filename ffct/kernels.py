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

_JIT = {"cache": True, "nogil": True, "fastmath": {"reassoc", "contract"}, "error_model": "numpy"}
_NO_PIVOTS = np.empty(0, np.int64)  # the symmetric estimator reads no pivots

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
    """LU with partial pivoting in place (``P a = L U``); False if a pivot is zero.

    The diagonal of ``a`` ends up holding the *reciprocals* of U's pivots: the
    solves then multiply instead of divide (a division's latency is several times a
    multiply's, and the condition estimate runs several solves per step).
    """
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
        a[k, k] = inv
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
        b[i] = s * a[i, i]  # reciprocal pivot


@njit(**_JIT)
def lu_solve_transposed(a: np.ndarray, piv: np.ndarray, b: np.ndarray) -> None:
    """Solve ``A^T x = b`` in place with the factors of :func:`lu_factor`."""
    n = a.shape[0]
    for i in range(n):  # U^T w = b
        s = b[i]
        for j in range(i):
            s -= a[j, i] * b[j]
        b[i] = s * a[i, i]  # reciprocal pivot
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
def _inverse_norm1_estimate(a: np.ndarray, piv: np.ndarray, symmetric: bool,
                            work: np.ndarray) -> float:
    """Estimate ``|A^-1|_1`` from factors (Hager 1984, Higham 1988; LAPACK xLACON).

    ``symmetric`` means ``a`` holds a Cholesky factor (``A^-T = A^-1``; ``piv`` is
    then unused). ``work`` holds at least ``2 n`` floats.
    """
    n = a.shape[0]
    x = work[:n]
    y = work[n: 2 * n]
    inv_n = 1.0 / n
    for i in range(n):
        x[i] = inv_n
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
    step = 1.0 / max(n - 1, 1)
    for i in range(n):
        y[i] = (1.0 if i % 2 == 0 else -1.0) * (1.0 + i * step)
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
def lu_condition(a: np.ndarray, piv: np.ndarray, anorm: float, work: np.ndarray) -> float:
    """1-norm condition estimate of A from its LU factors and ``|A|_1``.

    ``work`` holds at least ``2 n`` floats.
    """
    return anorm * _inverse_norm1_estimate(a, piv, False, work)


# ---------------------------------------------------------------- Cholesky


@njit(**_JIT)
def chol_factor(g: np.ndarray) -> bool:
    """Cholesky ``G = L L^T`` in place (lower triangle); False if not positive definite.

    As in :func:`lu_factor`, the diagonal holds the reciprocals of L's diagonal.
    """
    m = g.shape[0]
    for j in range(m):
        s = g[j, j]
        for k in range(j):
            s -= g[j, k] * g[j, k]
        if not s > 0.0:
            return False
        inv = 1.0 / math.sqrt(s)
        g[j, j] = inv
        for i in range(j + 1, m):
            s2 = g[i, j]
            for k in range(j):
                s2 -= g[i, k] * g[j, k]
            g[i, j] = s2 * inv
    return True


@njit(**_JIT)
def chol_solve(g: np.ndarray, b: np.ndarray) -> None:
    """Solve ``G x = b`` in place with the factor of :func:`chol_factor`."""
    m = g.shape[0]
    for i in range(m):
        s = b[i]
        for k in range(i):
            s -= g[i, k] * b[k]
        b[i] = s * g[i, i]  # reciprocal diagonal
    for i in range(m - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, m):
            s -= g[k, i] * b[k]
        b[i] = s * g[i, i]  # reciprocal diagonal


# ---------------------------------------------------------------- solves


@njit(**_JIT)
def solve_square_work(a: np.ndarray, b: np.ndarray, piv: np.ndarray,
                      work: np.ndarray) -> float:
    """Solve ``a x = b`` in place (a becomes its LU, b becomes x); returns cond_1(a).

    ``piv`` holds at least n integers and ``work`` at least ``2 n`` floats: the hot
    path passes slices of buffers its controller owns, so nothing is allocated.
    """
    anorm = norm1(a)
    if anorm != anorm:
        return np.nan
    if not lu_factor(a, piv):
        return np.inf
    cond = lu_condition(a, piv, anorm, work)
    lu_solve(a, piv, b)
    return _finite_or_nan(b, cond)


@njit(**_JIT)
def solve_square(a: np.ndarray, b: np.ndarray, piv: np.ndarray) -> float:
    """:func:`solve_square_work` with its own work buffer."""
    return solve_square_work(a, b, piv, np.empty(2 * a.shape[0]))


@njit(**_JIT)
def solve_least_norm(a: np.ndarray, r: np.ndarray, damping2: float, g: np.ndarray,
                     x: np.ndarray) -> float:
    """:func:`solve_least_norm_work` with its own work buffer."""
    return solve_least_norm_work(a, r, damping2, g, x, np.empty(least_norm_work(a.shape[0])))


#: Largest Gram matrix whose inverse 1-norm is computed exactly instead of estimated.
EXACT_NORM_MAX = 8


@njit(**_JIT)
def least_norm_work(m: int) -> int:
    """Floats of ``work`` that :func:`solve_least_norm_work` needs for m rows."""
    return m * m if m <= EXACT_NORM_MAX else 2 * m


@njit(**_JIT)
def _chol_inverse_norm1(g: np.ndarray, work: np.ndarray) -> float:
    """Exact ``|G^-1|_1`` from the factor of :func:`chol_factor` (``work``: m^2 floats).

    ``X = L^-1`` by columns, then the column sums of ``|X^T X|``: about m^3/2
    multiply-adds in independent chains, cheaper for m <= 8 than the estimator's
    five latency-bound triangular solves (measured 6 x 6: ~0.1 us against 0.4 us).
    """
    m = g.shape[0]
    x = work[: m * m].reshape((m, m))
    for j in range(m):
        x[j, j] = g[j, j]  # the factor holds reciprocal diagonals
        for i in range(j + 1, m):
            s = 0.0
            for k in range(j, i):
                s += g[i, k] * x[k, j]
            x[i, j] = -s * g[i, i]
    best = 0.0
    for j in range(m):
        col = 0.0
        for i in range(m):
            s = 0.0
            for k in range(max(i, j), m):
                s += x[k, i] * x[k, j]
            col += abs(s)
        if col > best or col != col:
            best = col
    return best


@njit(**_JIT)
def solve_least_norm_work(a: np.ndarray, r: np.ndarray, damping2: float, g: np.ndarray,
                          x: np.ndarray, work: np.ndarray) -> float:
    """``x = a^T (a a^T + damping2 I)^-1 r`` for a wide ``a`` (m <= n).

    Returns the 1-norm condition number of ``a a^T`` square-rooted, which
    approximates cond(a) (exactly so in the 2-norm): exact for m <= ``EXACT_NORM_MAX``,
    Hager's estimate above. ``g`` is an (m, m) work buffer, ``work`` holds at least
    :func:`least_norm_work` floats, and ``r`` is overwritten.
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
    if m <= EXACT_NORM_MAX:
        inv_norm = _chol_inverse_norm1(g, work)
    else:
        inv_norm = _inverse_norm1_estimate(g, _NO_PIVOTS, True, work)
    cond = math.sqrt(gnorm * inv_norm)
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
    columns. ``state`` is laid out by :func:`simplified_state` and ``index`` by
    :func:`steps_index`; their tails are the work buffers, so nothing is allocated.
    Returns the condition estimate.
    """
    m = index[start]
    n = index[start + 1]
    rows = start + 2
    drows = rows + m
    cols = drows + m
    nv = v.shape[0]
    damping2, kp, kv = state[0], state[1], state[2]
    nb_state = int(state[4])
    xref = 5 + nb_state  # posture error offset
    nb = nb_state if state[3] != 0.0 else 0  # zero body acceleration (Eq. 9) or Eq. (13)
    w = xref + nv  # work buffers: a (m, n), b (m), x0 (n), x (n), g (m, m), estimator
    a = state[w: w + m * n].reshape((m, n))
    w += m * n
    b = state[w: w + m]
    w += m
    piv = index[index.shape[0] - n:]
    for i in range(m):
        r = index[rows + i]
        s = desired[index[drows + i]]
        for k in range(nv):
            s -= djac[r, k] * v[k]
        for k in range(nb):
            s -= jac[r, k] * state[5 + k]
        for k in range(n):
            a[i, k] = jac[r, index[cols + k]]
        b[i] = s
    if m == n and damping2 == 0.0:
        cond = solve_square_work(a, b, piv, state[w: w + 2 * n])
        if cond == cond and cond != np.inf:
            for k in range(n):
                qdd[index[cols + k]] = b[k]
        return cond
    x0 = state[w: w + n]
    w += n
    x = state[w: w + n]
    w += n
    g = state[w: w + m * m].reshape((m, m))
    w += m * m
    for k in range(n):
        c = index[cols + k]
        x0[k] = kp * state[xref + c] - kv * v[c]
    for i in range(m):
        s = b[i]
        for k in range(n):
            s -= a[i, k] * x0[k]
        b[i] = s
    cond = solve_least_norm_work(a, b, damping2, g, x, state[w: w + least_norm_work(m)])
    for k in range(n):
        qdd[index[cols + k]] = x[k] + x0[k]
    return cond


@njit(**_JIT)
def simplified_blocks(jac_a: np.ndarray, djac_a: np.ndarray, jac_b: np.ndarray,
                      djac_b: np.ndarray, v: np.ndarray, desired: np.ndarray,
                      index: np.ndarray, start_a: int, start_b: int, state: np.ndarray,
                      qdd: np.ndarray) -> float:
    """Two arm blocks of :func:`simplified_block` in one compiled call.

    A call from Python costs about 45 ns per argument, about as much as a block's
    arithmetic, so the simplified controller solves its arm blocks two per call.
    ``start_b < 0`` means there is no second block (``jac_b``, ``djac_b`` unused).
    Returns the worse condition estimate (NaN if either is NaN).
    """
    cond = simplified_block(jac_a, djac_a, v, desired, index, start_a, state, qdd)
    if start_b >= 0:
        c = simplified_block(jac_b, djac_b, v, desired, index, start_b, state, qdd)
        if c != c or c > cond:
            cond = c
    return cond


def simplified_work_size(m: int, n: int) -> int:
    """Floats of work a block of m rows and n columns needs (see :func:`simplified_block`)."""
    return m * n + m + 2 * n + m * m + max(2 * m, m * m)  # square path: first 2n only


def simplified_state(nb: int, nv: int, damping2: float, kp: float, kv: float,
                     work: int = 0) -> np.ndarray:
    """The float state of :func:`simplified_block`, one array to keep the call cheap.

    Layout ``[damping^2, kp, kv, known, nb, body_accel (nb), xref (nv), work]``,
    where ``known`` is 0 for zero body acceleration or 1 for a known one in
    ``body_accel``, ``xref`` is the posture error ``q_ref - q`` in the tangent space,
    and ``work`` floats (the largest :func:`simplified_work_size` of the controller's
    blocks) are scratch space shared by the blocks, which run one after the other.
    """
    state = np.zeros(5 + nb + nv + work)
    state[:5] = damping2, kp, kv, 0.0, nb
    return state


def steps_index(blocks: list[np.ndarray]) -> np.ndarray:
    """Concatenate :func:`block_index` arrays: ``[k, start_0, ..., start_{k-1}, ...]``.

    Block ``b`` starts at ``index[1 + b]``; all blocks of a controller share one array,
    whose tail of ``max n`` entries is the pivot buffer of the LU solves.
    """
    k = len(blocks)
    starts, pos = [], 1 + k
    for b in blocks:
        starts.append(pos)
        pos += len(b)
    pivots = max(int(b[1]) for b in blocks)
    return np.concatenate([[k], starts, *blocks, np.zeros(pivots)]).astype(np.int64)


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
    cond_b = lu_condition(hb, piv, hnorm, np.empty(2 * nb))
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
