"""The truth friction peak (lambda*, mu*) of the MF tyre per sample, from a table.

The numeric peak (``tyre.magic_formula.mf_longitudinal_peak``: a 401-point grid and a golden
section to 1e-9 in kappa, about 450 pure-slip MF evaluations) costs tens of microseconds; a
10 s log at 1 kHz has 40 000 wheel samples. The table holds it, per tyre and friction scale (a
road surface's LMUX = LMUY multiplier: exact rows, no interpolation across scales), on a
uniform load grid from ``FZ_LO_REL`` x FNOMIN x LFZO with the spacing of ``N_NODES`` nodes up
to ``FZ_HI_REL`` x FNOMIN x LFZO:

* with the .tir's limits on, the grid ends at FZMAX and a load above it gets the peak at FZMAX
  (the MF clamps Fz there: lambda* is the same, mu* = |Fx(FZMAX)| / Fz, as the numeric peak);
* with limits off, a row grows (rebuilt with more nodes) when a call meets a larger load.

lambda* at a node is the numeric peak refined by two parabolic-vertex steps on |Fx(kappa)|
(steps of 1e-5 lambda*): the golden section's lambda* is reproducible only to a few 1e-7
relative (the curve is flat at its top, so where the search stops is set by rounding), and a
table of such noisy nodes would make every interval look bad. Between nodes: the 4-point
(cubic) Lagrange interpolation. Each interval's midpoint is checked when the row is built:
against the refined peak (the interpolation error, at most ``CHECK_REL``) and against the
numeric peak itself (at most ``NUMERIC_REL``: the result is compared with the numeric peak);
an interval that fails either, and loads below the grid, are answered by the numeric peak.
Measured on the 26 reference .tir files: within 1e-6 relative of the numeric peak
(tests/bench/test_peak_table.py).

Rows are memoised per (tyre coefficients, scale), least recently used first out; their arrays
are read-only. The per-sample assembly is one kernel over the samples (no Python per sample).
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict

import numpy as np

from contactpatch._jit import kernel
from contactpatch.tyre import _mf_params as ix
from contactpatch.tyre._mf_kernels import _pure_fx_braking
from contactpatch.tyre.magic_formula import mf_longitudinal_peak

__all__ = ["N_NODES", "FZ_LO_REL", "FZ_HI_REL", "CHECK_REL", "NUMERIC_REL", "PeakTable",
           "peak_table", "peaks_from_table", "lookup"]

N_NODES = 513
"""Load nodes from FZ_LO_REL to FZ_HI_REL [-] (sets the spacing; rows may have more)."""
FZ_LO_REL = 0.01
"""Lowest tabulated load [-], times FNOMIN x LFZO (below: the numeric peak per sample)."""
FZ_HI_REL = 3.0
"""Load [-] (times FNOMIN x LFZO) at node N_NODES - 1; limits on: the grid ends at FZMAX."""
CHECK_REL = 5e-7
"""Largest relative error [-] of the interpolation at an interval's midpoint (against the
refined peak) for the interval to be interpolated: a fifth of the 1e-6 target, since the
midpoint is where the cubic's error is largest only up to the shape of f''''."""
NUMERIC_REL = 8e-7
"""Largest relative difference [-] at an interval's midpoint between the interpolated value
and the numeric peak (whose lambda* carries its own rounding noise of a few 1e-7)."""
N_MAX = 4097
"""Most nodes in a row (a load of ~90 FNOMIN without limits; beyond: the numeric peak)."""
_ROWS_MAX = 256


class PeakTable:
    """(lambda*, mu*) on a load grid, one row per friction scale.

    Attributes
    ----------
    scales : numpy.ndarray, shape (n_scale,) [-]
        Friction scales (LMUX = LMUY multipliers) of the rows.
    fz_lo, dfz : float [N]
        First load node and node spacing.
    fz_top : float [N]
        FZMAX when the limits are on (loads above get the peak at FZMAX), else inf.
    n : numpy.ndarray of int, shape (n_scale,)
        Nodes of each row.
    lam, mu : numpy.ndarray, shape (n_scale, max(n)) [-]
        lambda* (braking slip, positive) and mu* at the nodes (padded with 0).
    exact : numpy.ndarray of int, shape (n_scale, max(n) - 1)
        1 where an interval is left to the numeric peak (a midpoint check failed).
    top_lam, top_f : numpy.ndarray, shape (n_scale,) [-], [N]
        lambda* and |Fx| at FZMAX (limits on; else 0).
    """

    def __init__(self, scales, fz_lo, dfz, fz_top, n, lam, mu, exact, top_lam, top_f):
        self.scales, self.fz_lo, self.dfz, self.fz_top = scales, fz_lo, dfz, fz_top
        self.n, self.lam, self.mu, self.exact = n, lam, mu, exact
        self.top_lam, self.top_f = top_lam, top_f


@kernel(nogil=True)
def _refine(p, fz, scale, lam0):
    """lambda* of the numeric peak refined by two parabolic-vertex steps on |Fx(kappa)|."""
    if not (lam0 > 0.0 and lam0 < 1.0):
        return lam0
    k = -lam0
    lo, hi = -1.0, 0.0
    if p[ix.SW_LIMITS] != 0.0:
        lo, hi = max(lo, p[ix.KPUMIN]), min(hi, p[ix.KPUMAX])
    for _ in range(2):
        h = 1e-5 * abs(k)
        if k - h < lo or k + h > hi:
            return lam0
        fa = abs(_pure_fx_braking(p, fz, k - h, scale))
        f0 = abs(_pure_fx_braking(p, fz, k, scale))
        fb = abs(_pure_fx_braking(p, fz, k + h, scale))
        den = fa - 2.0 * f0 + fb
        if not den < 0.0:
            break
        step = 0.5 * h * (fa - fb) / den
        if abs(step) > h:
            return lam0
        k += step
    return -k


@kernel
def _lagrange4(tab, j, s):
    """Cubic Lagrange interpolation through tab[j-1 .. j+2] at j + s; as ``_lookup``."""
    sm, sp, s2 = s + 1.0, s - 1.0, s - 2.0
    wa = -(s * sp * s2) / 6.0
    wb = sm * sp * s2 / 2.0
    wc = -(sm * s * s2) / 2.0
    wd = sm * s * sp / 6.0
    return wa * tab[j - 1] + wb * tab[j] + wc * tab[j + 1] + wd * tab[j + 2]


@kernel(nogil=True)
def _fill(p, scale, fz_lo, dfz, lam, mu, exact, check_rel, numeric_rel):
    n = lam.size
    for k in range(n):
        f = fz_lo + k * dfz
        lk, mk = mf_longitudinal_peak(p, f, scale)
        lam[k] = _refine(p, f, scale, lk)
        mu[k] = mk
    for j in range(n - 1):
        jj = min(max(j, 1), n - 3)
        s = (j + 0.5) - jj
        f = fz_lo + (j + 0.5) * dfz
        lt, mt = mf_longitudinal_peak(p, f, scale)
        lr = _refine(p, f, scale, lt)
        li = _lagrange4(lam, jj, s)
        mi = _lagrange4(mu, jj, s)
        bad = (abs(li - lr) > check_rel * abs(lr) or abs(mi - mt) > check_rel * abs(mt)
               or abs(li - lt) > numeric_rel * abs(lt))
        exact[j] = 1 if bad else 0


def _grid(p: np.ndarray) -> tuple[float, float, float, int]:
    """(first node, spacing, FZMAX or inf, nodes to FZMAX or 0) of a tyre's grid."""
    fz0 = float(p[ix.FNOMIN] * p[ix.LFZO])
    lo = FZ_LO_REL * fz0
    dfz = (FZ_HI_REL - FZ_LO_REL) * fz0 / (N_NODES - 1)
    if p[ix.SW_LIMITS] != 0.0 and p[ix.FZMAX] > lo:
        top = float(p[ix.FZMAX])
        n = int(min(max(math.ceil((top - lo) / dfz) + 1, 5), N_MAX))
        return lo, (top - lo) / (n - 1), top, n
    return lo, dfz, math.inf, 0


class _Row:
    __slots__ = ("lam", "mu", "exact", "top_lam", "top_f")


def _build_row(p, scale, lo, dfz, top, n) -> _Row:
    row = _Row()
    row.lam, row.mu = np.empty(n), np.empty(n)
    row.exact = np.zeros(n - 1, dtype=np.int64)
    _fill(p, scale, lo, dfz, row.lam, row.mu, row.exact, CHECK_REL, NUMERIC_REL)
    row.top_lam = row.top_f = 0.0
    if math.isfinite(top):
        row.top_lam = float(mf_longitudinal_peak(p, top, scale)[0])
        row.top_f = abs(float(_pure_fx_braking(p, top, -row.top_lam, scale)))
    for a in (row.lam, row.mu, row.exact):
        a.flags.writeable = False
    return row


_ROWS: OrderedDict = OrderedDict()
_LOCK = threading.Lock()


def _row(p, pkey, scale, n) -> _Row:
    key = (pkey, scale)
    with _LOCK:
        row = _ROWS.get(key)
        if row is not None and row.lam.size >= n:
            _ROWS.move_to_end(key)
            return row
    lo, dfz, top, n_top = _grid(p)
    row = _build_row(p, scale, lo, dfz, top, n_top or n)
    with _LOCK:
        old = _ROWS.get(key)
        if old is None or old.lam.size < row.lam.size:
            _ROWS[key] = old = row
        _ROWS.move_to_end(key)
        while len(_ROWS) > _ROWS_MAX:
            _ROWS.popitem(last=False)
    return old


def peak_table(p, scales, fz_max: float = 0.0) -> PeakTable:
    """The peak table of a tyre on a set of friction scales (rows memoised).

    Parameters
    ----------
    p : numpy.ndarray, shape (N_PARAMS,)
        Packed MF coefficients (``TyreModel.p``).
    scales : numpy.ndarray, shape (n,) [-]
        Friction scales of the rows (the road's surfaces, ``surf[:, S_MU]``).
    fz_max : float [N]
        Largest load the table must cover (limits off: rows grow to it; at most N_MAX nodes).

    Returns
    -------
    PeakTable
        The table; its arrays are fresh, the memoised rows behind them read-only.
    """
    p = np.ascontiguousarray(p, dtype=float)
    scales = np.ascontiguousarray(scales, dtype=float)
    lo, dfz, top, n_top = _grid(p)
    need = n_top or N_NODES
    if not n_top and np.isfinite(fz_max) and fz_max > lo:
        need = max(need, int(min((fz_max - lo) / dfz + 3.0, N_MAX)))
        need = min(-(-need // 64) * 64 + 1, N_MAX)        # grow in steps, not per call
    pkey = p.tobytes()
    rows = [_row(p, pkey, float(s), need) for s in scales]
    n = np.array([r.lam.size for r in rows], dtype=np.int64)
    m = int(n.max()) if n.size else 2
    lam, mu = np.zeros((len(rows), m)), np.zeros((len(rows), m))
    exact = np.ones((len(rows), m - 1), dtype=np.int64)
    for i, r in enumerate(rows):
        lam[i, :r.lam.size], mu[i, :r.lam.size] = r.lam, r.mu
        exact[i, :r.exact.size] = r.exact
    top_lam = np.array([r.top_lam for r in rows])
    top_f = np.array([r.top_f for r in rows])
    return PeakTable(scales, lo, dfz, top, n, lam, mu, exact, top_lam, top_f)


@kernel(nogil=True)
def _lookup(p, scales, fz_lo, dfz, fz_top, nn, lam_t, mu_t, exact, top_lam, top_f, fz, rows,
            lam, mu):
    n_exact = 0
    for k in range(fz.shape[0]):
        for i in range(fz.shape[1]):
            r = rows[k, i]
            f = fz[k, i]
            if f >= fz_top:                      # limits on: the MF clamps Fz at FZMAX
                lam[k, i] = top_lam[r]
                mu[k, i] = top_f[r] / f
                continue
            n = nn[r]
            u = (f - fz_lo) / dfz
            j = min(int(math.floor(u)), n - 2) if (u >= 0.0 and u <= n - 1.0) else -1
            if j < 0 or exact[r, j] != 0:
                lam[k, i], mu[k, i] = mf_longitudinal_peak(p, f, scales[r])
                n_exact += 1
                continue
            # the 4-point Lagrange weights at s from node jj (as _lagrange4)
            jj = min(max(j, 1), n - 3)
            s = u - jj
            sm, sp, s2 = s + 1.0, s - 1.0, s - 2.0
            wa = -(s * sp * s2) / 6.0
            wb = sm * sp * s2 / 2.0
            wc = -(sm * s * s2) / 2.0
            wd = sm * s * sp / 6.0
            lam[k, i] = (wa * lam_t[r, jj - 1] + wb * lam_t[r, jj] + wc * lam_t[r, jj + 1]
                         + wd * lam_t[r, jj + 2])
            mu[k, i] = (wa * mu_t[r, jj - 1] + wb * mu_t[r, jj] + wc * mu_t[r, jj + 1]
                        + wd * mu_t[r, jj + 2])
    return n_exact


def lookup(p, scales, fz, rows) -> tuple[np.ndarray, np.ndarray, int]:
    """(lambda*, mu*, samples answered by the numeric peak); see :func:`peaks_from_table`."""
    p = np.ascontiguousarray(p, dtype=float)
    fz = np.ascontiguousarray(fz, dtype=float)
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    t = peak_table(p, scales, float(fz.max()) if fz.size else 0.0)
    lam = np.empty_like(fz)
    mu = np.empty_like(fz)
    n_exact = _lookup(p, t.scales, t.fz_lo, t.dfz, t.fz_top, t.n, t.lam, t.mu, t.exact,
                      t.top_lam, t.top_f, fz, rows, lam, mu)
    return lam, mu, int(n_exact)


def peaks_from_table(p, scales, fz, rows) -> tuple[np.ndarray, np.ndarray]:
    """(lambda*, mu*) per sample and wheel from the memoised table.

    Parameters
    ----------
    p : numpy.ndarray, shape (N_PARAMS,)
        Packed MF coefficients.
    scales : numpy.ndarray, shape (n_scale,) [-]
        Friction scale of each row (surface) index.
    fz : numpy.ndarray, shape (n, 4) [N]
        Wheel loads.
    rows : numpy.ndarray of int, shape (n, 4)
        Surface (row of ``scales``) under each wheel.

    Returns
    -------
    lam_star, mu_star : numpy.ndarray, shape (n, 4) [-]
        Braking slip at the peak (positive) and the peak friction, within 1e-6 relative of
        ``mf_longitudinal_peak`` at each sample's load and scale (0, 0 at loads <= 0).
    """
    lam, mu, _ = lookup(p, scales, fz, rows)
    return lam, mu
