"""Multi-output recursive least squares: fixed forgetting and bounded-gain variable forgetting.

Model [K eq 4-5]: ``y(t) = W(t) a`` with y of p outputs, a of n unknowns, W (p x n) measured.
Cost [K eq 8]: ``J = int_0^t exp(-int_s^t lambda) ||y(s) - W(s) a_hat(t)||^2 ds``, every row
weighted equally (METHODS.md §C).

Continuous law [K eq 9-11, 19]:

* ``d a_hat/dt = -P W^T e`` with ``e = W a_hat - y``                                    (9)
* ``dP/dt = lambda P - P W^T W P``  (``d P^-1/dt = -lambda P^-1 + W^T W``)          (10, 11)
* eq 18 (absent from the seed; Slotine & Li, *Applied Nonlinear Control*, 1991, §8.7,
  "bounded-gain forgetting"): ``lambda(t) = lambda0 (1 - ||P||/k0)``, clipped to [0, lambda0]
* eq 19, read as in METHODS.md §C: when ``||P|| > k0`` the forgetting is cancelled (lambda = 0,
  the default ``MODE_VEF``); ``MODE_VEF_FREEZE`` instead freezes P literally (dP/dt = 0).

Discrete step (METHODS.md §C, exact for ``P_k^-1 = mu P_{k-1}^-1 + dt W^T W``):

1. ``mu = exp(-lambda_k dt)``
2. ``K = P W^T (mu/dt I + W P W^T)^-1``
3. ``a_hat += K (y - W a_hat)``
4. ``P = (P - K W P)/mu``

Steps 2-4 are carried out as ``P <- P/mu`` followed by p scalar (rank-one) updates, one per row
of W, which is the same update by the matrix-inversion lemma (rows are weighted equally and
independently) and needs no p x p inverse. Each rank-one update is
``g = P w; s = 1/dt + w.g; a += g (y_i - w.a)/s; P -= g g^T/s``: the downdate is an outer product,
computed on one triangle and mirrored, so P stays symmetric to the last bit, and ``s >= 1/dt``
keeps it positive definite (the downdate removes at most the fraction ``w.g/s < 1`` of P along g).

``||P||`` is the Frobenius norm. METHODS.md §C writes the spectral norm; the Frobenius norm is an
upper bound of it (equal to it when one eigenvalue dominates, within 17 % on the default car,
where the two lateral eigenvalues of P are 1e6 and 6.1e5 times lambda), costs n^2 operations and
keeps the bound exact: lambda = 0 whenever ||P||_F >= k0, so ||P||_2 <= ||P||_F <= k0 e^(lam0 dt)
stays bounded without excitation. (A warm-started power iteration for ||P||_2 was tried first: it
lags when the dominant direction of P turns quickly and then let P run away.)

A sample with a non-finite value in y or W is skipped (a_hat, P unchanged) and flagged.

Kernels: :func:`_rls_step` for any p and n; the 7 x 6 problem (the tyre-force estimator's)
runs :func:`_rls_step76`, the same operations with literal sizes (about 1.7x faster, same
numbers bitwise, tested), chosen by :func:`rls_batch` and :class:`RLSFilter` from the shapes.

Units: those of the problem; dt [s], lambda [1/s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

MODE_VEF = 0
"""Bounded-gain variable exponential forgetting, lambda = 0 above k0 (default)."""
MODE_FIXED = 1
"""Fixed forgetting lambda = lam_fixed (MATLAB ``recursiveLS`` 'ForgettingFactor' analogue)."""
MODE_VEF_FREEZE = 2
"""Bounded-gain forgetting with [K] eq 19 read literally: P frozen while ||P|| > k0."""

_MODES = {"vef": MODE_VEF, "fixed": MODE_FIXED, "vef-freeze": MODE_VEF_FREEZE}


@dataclass(frozen=True)
class RLSConfig:
    """Settings of one RLS filter.

    mode: "vef" (bounded-gain forgetting, [K] eq 18-19), "fixed" or "vef-freeze";
    dt: sample time [s]; lam0: maximum forgetting rate lambda0 [1/s]; k0: gain bound k0 (same
    unit as P); lam_fixed: forgetting rate of mode "fixed" [1/s] (a per-sample forgetting
    factor f of MATLAB corresponds to ``lam_fixed = -ln(f)/dt``).
    """

    mode: str = "vef"
    dt: float = 1e-3
    lam0: float = 100.0
    k0: float = 1e8
    lam_fixed: float = 10.0

    def __post_init__(self):
        if self.mode not in _MODES:
            raise ValueError(f"RLS mode '{self.mode}': choose from {', '.join(_MODES)}")
        if not (self.dt > 0 and self.lam0 >= 0 and self.k0 > 0 and self.lam_fixed >= 0):
            raise ValueError("RLS: dt, k0 must be > 0 and lam0, lam_fixed >= 0")

    @property
    def mode_id(self) -> int:
        return _MODES[self.mode]

    def params(self) -> np.ndarray:
        """The kernel's parameter vector [mode, dt, lam0, k0, lam_fixed]."""
        return np.array([self.mode_id, self.dt, self.lam0, self.k0, self.lam_fixed], dtype=float)


# ---------------------------------------------------------------------------------------------
# Kernels
# ---------------------------------------------------------------------------------------------


@njit(cache=True)
def _frobenius(p_mat):
    """||P||_F, an upper bound of ||P||_2 (equal when one eigenvalue dominates)."""
    n = p_mat.shape[0]
    acc = 0.0
    for i in range(n):
        for j in range(n):
            acc += p_mat[i, j] * p_mat[i, j]
    return math.sqrt(acc)


@njit(cache=True)
def _rls_step(a, p_mat, y, w, prm, g):
    """One RLS update in place. Returns (ok, lambda, a-priori squared residual sum).

    a (n), p_mat (n, n): state, modified in place; y (p), w (p, n): this sample;
    prm: [mode, dt, lam0, k0, lam_fixed]; g (n): workspace.
    """
    n = a.shape[0]
    p = y.shape[0]
    for i in range(p):
        if not math.isfinite(y[i]):
            return False, 0.0, 0.0
        for j in range(n):
            if not math.isfinite(w[i, j]):
                return False, 0.0, 0.0
    mode = int(prm[0])
    dt = prm[1]
    lam0 = prm[2]
    k0 = prm[3]
    # eq 18 (Slotine & Li 8.7): bounded-gain forgetting rate
    norm_p = _frobenius(p_mat)
    if mode == MODE_FIXED:
        lam = prm[4]
    else:
        lam = lam0 * (1.0 - norm_p / k0)
        lam = min(max(lam, 0.0), lam0)
    frozen = mode == MODE_VEF_FREEZE and norm_p > k0
    # step 1: forgetting, P <- P/mu, mu = exp(-lambda dt)
    inv_mu = math.exp(lam * dt)
    p_work = p_mat.copy() if frozen else p_mat
    if inv_mu != 1.0:
        for i in range(n):
            for j in range(n):
                p_work[i, j] *= inv_mu
    # a-priori residual y - W a
    e2 = 0.0
    for r in range(p):
        acc = y[r]
        for j in range(n):
            acc -= w[r, j] * a[j]
        e2 += acc * acc
    # steps 2-4 row by row (matrix-inversion lemma)
    inv_dt = 1.0 / dt
    for r in range(p):
        s = inv_dt
        res = y[r]
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += p_work[i, j] * w[r, j]
            g[i] = acc
            s += w[r, i] * acc
            res -= w[r, i] * a[i]
        inv_s = 1.0 / s
        gain = res * inv_s
        for i in range(n):
            a[i] += g[i] * gain
        for i in range(n):
            hi = g[i] * inv_s
            for j in range(i, n):
                pij = p_work[i, j] - hi * g[j]
                p_work[i, j] = pij
                p_work[j, i] = pij
    return True, lam, e2


P76 = 7
"""Outputs of the literal-size kernel :func:`_rls_step76` (the tyre-force problem)."""
N76 = 6
"""Unknowns of the literal-size kernel :func:`_rls_step76`."""


@njit(cache=True)
def _rls_step76(a, pf, y, w, prm, g, p_saved):
    """:func:`_rls_step` for p = 7 outputs and n = 6 unknowns (the tyre-force problem), with
    literal sizes so that the compiler unrolls the loops: the same operations in the same
    order, so bitwise the same numbers (tested). pf: P (36) row-major, in place; p_saved (36):
    workspace for mode vef-freeze. Returns (ok, lambda, a-priori squared residual sum)."""
    for i in range(P76):
        if not math.isfinite(y[i]):
            return False, 0.0, 0.0
        for j in range(N76):
            if not math.isfinite(w[i, j]):
                return False, 0.0, 0.0
    mode = int(prm[0])
    dt = prm[1]
    lam0 = prm[2]
    k0 = prm[3]
    acc = 0.0
    for i in range(N76 * N76):
        acc += pf[i] * pf[i]
    norm_p = math.sqrt(acc)
    if mode == MODE_FIXED:
        lam = prm[4]
    else:
        lam = lam0 * (1.0 - norm_p / k0)
        lam = min(max(lam, 0.0), lam0)
    frozen = mode == MODE_VEF_FREEZE and norm_p > k0
    if frozen:
        for i in range(N76 * N76):
            p_saved[i] = pf[i]
    inv_mu = math.exp(lam * dt)
    if inv_mu != 1.0:
        for i in range(N76 * N76):
            pf[i] *= inv_mu
    e2 = 0.0
    for r in range(P76):
        acc = y[r]
        for j in range(N76):
            acc -= w[r, j] * a[j]
        e2 += acc * acc
    inv_dt = 1.0 / dt
    for r in range(P76):
        s = inv_dt
        res = y[r]
        for i in range(N76):
            acc = 0.0
            for j in range(N76):
                acc += pf[N76 * i + j] * w[r, j]
            g[i] = acc
            s += w[r, i] * acc
            res -= w[r, i] * a[i]
        inv_s = 1.0 / s
        gain = res * inv_s
        for i in range(N76):
            a[i] += g[i] * gain
        for i in range(N76):
            hi = g[i] * inv_s
            for j in range(i, N76):
                pij = pf[N76 * i + j] - hi * g[j]
                pf[N76 * i + j] = pij
                pf[N76 * j + i] = pij
    if frozen:
        for i in range(N76 * N76):
            pf[i] = p_saved[i]
    return True, lam, e2


@njit(cache=True)
def _rls_run(a, p_mat, ys, ws, prm, out_a, out_pdiag, out_lam, out_e2, out_ok):
    """Run _rls_step over ys (N, p), ws (N, p, n); write per-sample outputs; state in place."""
    n_samples = ys.shape[0]
    n = a.shape[0]
    g = np.empty(n)
    for k in range(n_samples):
        ok, lam, e2 = _rls_step(a, p_mat, ys[k], ws[k], prm, g)
        out_ok[k] = ok
        out_lam[k] = lam
        out_e2[k] = e2
        for i in range(n):
            out_a[k, i] = a[i]
            out_pdiag[k, i] = p_mat[i, i]


@njit(cache=True)
def _rls_run76(a, pf, ys, ws, prm, out_a, out_pdiag, out_lam, out_e2, out_ok):
    """:func:`_rls_run` for the 7 x 6 problem with :func:`_rls_step76`; pf: P (36) row-major."""
    n_samples = ys.shape[0]
    g = np.empty(N76)
    p_saved = np.empty(N76 * N76)
    for k in range(n_samples):
        ok, lam, e2 = _rls_step76(a, pf, ys[k], ws[k], prm, g, p_saved)
        out_ok[k] = ok
        out_lam[k] = lam
        out_e2[k] = e2
        for i in range(N76):
            out_a[k, i] = a[i]
            out_pdiag[k, i] = pf[N76 * i + i]


@njit(cache=True)
def _rls_one(a, p_mat, y, w, prm, g, out):
    """One sample for the streaming face: _rls_step, then out = [ok, lambda, e2]."""
    ok, lam, e2 = _rls_step(a, p_mat, y, w, prm, g)
    out[0] = 1.0 if ok else 0.0
    out[1] = lam
    out[2] = e2


@njit(cache=True)
def _rls_one76(a, pf, y, w, prm, g, out):
    """:func:`_rls_one` for the 7 x 6 problem; g (6 + 36): gain workspace, then P's copy."""
    ok, lam, e2 = _rls_step76(a, pf, y, w, prm, g[:N76], g[N76:])
    out[0] = 1.0 if ok else 0.0
    out[1] = lam
    out[2] = e2


# ---------------------------------------------------------------------------------------------
# Public faces
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RLSResult:
    """Per-sample RLS outputs.

    a: estimates (N, n) after each sample; p_diag: diagonal of P (N, n); lam: forgetting rate
    used [1/s] (N,); e2: a-priori squared residual ``||y - W a_hat_prev||^2`` (N,);
    valid: False where the sample was skipped (non-finite y or W) (N,).
    """

    a: np.ndarray
    p_diag: np.ndarray
    lam: np.ndarray
    e2: np.ndarray
    valid: np.ndarray


@dataclass
class RLSState:
    """Filter state: estimate a (n), gain P (n, n, SPD)."""

    a: np.ndarray
    p: np.ndarray

    @classmethod
    def initial(cls, a0, p0) -> RLSState:
        """State from a0 (n) and P(0) (n, n, or n for a diagonal)."""
        a0 = np.array(a0, dtype=float)
        p0 = np.array(p0, dtype=float)
        if p0.ndim == 1:
            p0 = np.diag(p0)
        n = a0.shape[0]
        if a0.ndim != 1 or p0.shape != (n, n):
            raise ValueError(f"RLS: a0 must be (n,) and P0 (n, n); got {a0.shape}, {p0.shape}")
        if not np.allclose(p0, p0.T) or np.any(np.linalg.eigvalsh(p0) <= 0):
            raise ValueError("RLS: P0 must be symmetric positive definite")
        return cls(a=a0, p=np.ascontiguousarray(p0))

    def copy(self) -> RLSState:
        return RLSState(self.a.copy(), self.p.copy())


def rls_batch(ys, ws, state: RLSState, config: RLSConfig = RLSConfig()) -> RLSResult:
    """RLS over a whole record. ys: (N, p) outputs; ws: (N, p, n) regressors.

    ``state`` is copied, not modified. Units follow the problem; see the module docstring.
    """
    ys = np.ascontiguousarray(ys, dtype=float)
    ws = np.ascontiguousarray(ws, dtype=float)
    n = state.a.shape[0]
    if ys.ndim != 2 or ws.ndim != 3 or ws.shape != (ys.shape[0], ys.shape[1], n):
        raise ValueError(f"RLS: ys (N, p) and ws (N, p, {n}) expected; got {ys.shape}, {ws.shape}")
    st = state.copy()
    n_samples = ys.shape[0]
    out = RLSResult(np.empty((n_samples, n)), np.empty((n_samples, n)), np.empty(n_samples),
                    np.empty(n_samples), np.empty(n_samples, dtype=np.bool_))
    if ys.shape[1] == P76 and n == N76:
        _rls_run76(st.a, st.p.reshape(N76 * N76), ys, ws, config.params(), out.a, out.p_diag,
                   out.lam, out.e2, out.valid)
    else:
        _rls_run(st.a, st.p, ys, ws, config.params(), out.a, out.p_diag, out.lam, out.e2,
                 out.valid)
    return out


class RLSFilter:
    """Streaming RLS: ``step(y, W)`` per sample, the same kernel as :func:`rls_batch`.

    Holds only the state (``self.state``); numbers are bitwise those of the batch function.
    """

    def __init__(self, a0, p0, config: RLSConfig = RLSConfig()):
        self.state = RLSState.initial(a0, p0)
        self.config = config
        self._prm = config.params()
        n = self.state.a.shape[0]
        self._g = np.empty(n + N76 * N76 if n == N76 else n)
        # the 7 x 6 kernel works on P flat: a view of this state's P (used while it is the one)
        p = self.state.p
        self._p76 = p if n == N76 and p.flags.c_contiguous else None
        self._pf = p.reshape(n * n) if self._p76 is not None else None
        self._out = np.zeros(3)

    def step(self, y, w) -> tuple[np.ndarray, bool]:
        """Update with one sample (y (p), W (p, n), float64); returns (a copy of a_hat, valid)."""
        st = self.state
        y = np.asarray(y, dtype=np.float64)
        w = np.asarray(w, dtype=np.float64)
        if st.p is self._p76 and w.shape == (P76, N76):
            _rls_one76(st.a, self._pf, y, w, self._prm, self._g, self._out)
        else:
            _rls_one(st.a, st.p, y, w, self._prm, self._g, self._out)
        return st.a.copy(), self._out[0] == 1.0

    @property
    def lam(self) -> float:
        """Forgetting rate used in the last step [1/s]."""
        return float(self._out[1])
