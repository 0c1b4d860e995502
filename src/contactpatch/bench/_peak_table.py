"""The truth friction peak (lambda*, mu*) of the MF tyre per sample, from a table.

The numeric peak (``tyre.magic_formula.mf_longitudinal_peak``: a 401-point grid and a golden
section to 1e-9 in kappa, about 450 pure-slip MF evaluations) costs tens of microseconds; a
10 s log at 1 kHz has 40 000 wheel samples. The table holds it on a uniform grid of
``N_NODES`` loads over [FZ_LO_REL, FZ_HI_REL] x FNOMIN (the upper end at FZMAX when the .tir's
limits are on: the peak has a kink there) for each friction scale of the road's surfaces
(the scale axis is the road's own scales: exact, no interpolation across it). Between nodes:
the 4-point (cubic) Lagrange interpolation; its error is ~h^4 f''''/128, below 1e-9 relative
for every reference .tir (tests/bench/test_peak_table.py). Every interval's midpoint is
checked against the numeric peak when the table is built; an interval whose midpoint is off
by more than CHECK_REL (a kink, e.g. the peak reaching kappa = -1 at some load) and loads
outside the grid fall back to the numeric peak for that sample, so the interpolated truth is
within 1e-6 relative of the numeric peak everywhere.

A table is built once per tyre (its coefficient bytes) and set of scales and memoised; the
per-sample assembly is one kernel over the samples (no Python per sample).
"""

from __future__ import annotations

import math

import numpy as np

from contactpatch._jit import kernel
from contactpatch.tyre import _mf_params as ix
from contactpatch.tyre.magic_formula import mf_longitudinal_peak

__all__ = ["N_NODES", "FZ_LO_REL", "FZ_HI_REL", "CHECK_REL", "PeakTable", "peak_table",
           "peaks_from_table"]

N_NODES = 129
"""Load nodes per friction scale [-]."""
FZ_LO_REL = 0.05
"""Lowest tabulated load [-], times FNOMIN x LFZO (below: the numeric peak per sample)."""
FZ_HI_REL = 3.0
"""Highest tabulated load [-], times FNOMIN x LFZO (above: the numeric peak per sample)."""
CHECK_REL = 5e-7
"""Largest relative error [-] of an interval's midpoint (against the numeric peak) for the
interval to be interpolated; a tenth of the 1e-6 target, since the midpoint is where the
cubic's error is largest only up to the shape of f''''."""


class PeakTable:
    """(lambda*, mu*) on a load grid, one row per friction scale.

    Attributes
    ----------
    scales : numpy.ndarray, shape (n_scale,) [-]
        Friction scales (LMUX = LMUY multipliers) of the rows.
    fz_lo, dfz : float [N]
        First load node and node spacing.
    lam, mu : numpy.ndarray, shape (n_scale, N_NODES) [-]
        lambda* (braking slip, positive) and mu* at the nodes.
    exact : numpy.ndarray of int, shape (n_scale, N_NODES - 1)
        1 where an interval is left to the numeric peak (its midpoint check failed).
    """

    def __init__(self, scales, fz_lo, dfz, lam, mu, exact):
        self.scales = scales
        self.fz_lo = fz_lo
        self.dfz = dfz
        self.lam = lam
        self.mu = mu
        self.exact = exact


@kernel
def _lagrange4(tab, row, j, s):
    """Cubic Lagrange interpolation through tab[row, j-1 .. j+2] at j + s (0 <= s <= 1); the
    same arithmetic as ``_lookup``."""
    sm, sp, s2 = s + 1.0, s - 1.0, s - 2.0
    wa = -(s * sp * s2) / 6.0
    wb = sm * sp * s2 / 2.0
    wc = -(sm * s * s2) / 2.0
    wd = sm * s * sp / 6.0
    return (wa * tab[row, j - 1] + wb * tab[row, j] + wc * tab[row, j + 1]
            + wd * tab[row, j + 2])


@kernel
def _locate(fz, fz_lo, dfz, n):
    """(interval j, offset s in [0, 1]) of load fz on the grid; j = -1 outside it."""
    u = (fz - fz_lo) / dfz
    if not (u >= 0.0 and u <= n - 1.0):
        return -1, 0.0
    j = min(int(math.floor(u)), n - 2)
    return j, u - j


@kernel
def _fill(p, scales, fz_lo, dfz, lam, mu, exact, check_rel):
    n = lam.shape[1]
    for r in range(scales.size):
        for k in range(n):
            lam[r, k], mu[r, k] = mf_longitudinal_peak(p, fz_lo + k * dfz, scales[r])
    for r in range(scales.size):
        for j in range(n - 1):
            jj = min(max(j, 1), n - 3)
            s = (j + 0.5) - jj
            lt, mt = mf_longitudinal_peak(p, fz_lo + (j + 0.5) * dfz, scales[r])
            li = _lagrange4(lam, r, jj, s)
            mi = _lagrange4(mu, r, jj, s)
            bad = (abs(li - lt) > check_rel * abs(lt)) or (abs(mi - mt) > check_rel * abs(mt))
            exact[r, j] = 1 if bad else 0


def _build(p: np.ndarray, scales: np.ndarray) -> PeakTable:
    fz0 = float(p[ix.FNOMIN] * p[ix.LFZO])
    lo, hi = FZ_LO_REL * fz0, FZ_HI_REL * fz0
    if p[ix.SW_LIMITS] != 0.0 and p[ix.FZMAX] > 0.0:
        hi = min(hi, float(p[ix.FZMAX]))
    dfz = (hi - lo) / (N_NODES - 1)
    lam = np.empty((scales.size, N_NODES))
    mu = np.empty((scales.size, N_NODES))
    exact = np.zeros((scales.size, N_NODES - 1), dtype=np.int64)
    _fill(p, scales, lo, dfz, lam, mu, exact, CHECK_REL)
    return PeakTable(scales, lo, dfz, lam, mu, exact)


_TABLES: dict = {}
_TABLES_MAX = 32


def peak_table(p, scales) -> PeakTable:
    """The (memoised) peak table of a tyre on a set of friction scales.

    Parameters
    ----------
    p : numpy.ndarray, shape (N_PARAMS,)
        Packed MF coefficients (``TyreModel.p``).
    scales : numpy.ndarray, shape (n,) [-]
        Friction scales of the rows (the road's surfaces, ``surf[:, S_MU]``).

    Returns
    -------
    PeakTable
        The table (shared between calls with the same tyre and scales: do not modify).
    """
    p = np.ascontiguousarray(p, dtype=float)
    scales = np.ascontiguousarray(scales, dtype=float)
    key = (p.tobytes(), scales.tobytes())
    table = _TABLES.get(key)
    if table is None:
        if len(_TABLES) >= _TABLES_MAX:
            _TABLES.clear()
        table = _TABLES[key] = _build(p, scales)
    return table


@kernel
def _lookup(p, scales, fz_lo, dfz, lam_t, mu_t, exact, fz, rows, lam, mu):
    n = lam_t.shape[1]
    for k in range(fz.shape[0]):
        for i in range(fz.shape[1]):
            r = rows[k, i]
            f = fz[k, i]
            u = (f - fz_lo) / dfz
            j = min(int(math.floor(u)), n - 2) if (u >= 0.0 and u <= n - 1.0) else -1
            if j < 0 or exact[r, j] != 0:
                lam[k, i], mu[k, i] = mf_longitudinal_peak(p, f, scales[r])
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
    t = peak_table(p, scales)
    fz = np.ascontiguousarray(fz, dtype=float)
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    lam = np.empty_like(fz)
    mu = np.empty_like(fz)
    _lookup(np.ascontiguousarray(p, dtype=float), t.scales, t.fz_lo, t.dfz, t.lam, t.mu,
            t.exact, fz, rows, lam, mu)
    return lam, mu
