"""The bench's log table assembled in one pass over the samples.

The columns of a log are picks of the raw arrays (states, inputs, outputs, ABS flags, the
truth peaks, the road's friction scale under each wheel), some scaled (the steering-wheel
angle). Read column by column, each pick walks the whole row-major raw array again (about
60 passes over 2-5 MB); :func:`gather_frame` reads each sample's rows once in a kernel and
writes every column into one (n_columns, n) float64 block, which becomes the DataFrame without
a copy. The values are the picks themselves (a scale of 1.0 multiplies exactly), bit for bit.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from contactpatch._jit import kernel

__all__ = ["SRC_T", "SRC_X", "SRC_U", "SRC_OUT", "SRC_ABS", "SRC_LAM", "SRC_MU", "SRC_MU_ROAD",
           "SRC_GIVEN", "gather_frame"]

SRC_T, SRC_X, SRC_U, SRC_OUT, SRC_ABS, SRC_LAM, SRC_MU, SRC_MU_ROAD, SRC_GIVEN = range(9)
"""Where a column comes from: time, raw.x, raw.u, raw.out, raw.abs_active, lambda*, mu*
(n, 4), the surface's friction scale under wheel ``col``, or an array given by name."""


CHUNK = 32
"""Samples per pass of the gather (their rows of the raw arrays stay in the L1/L2 cache)."""


@kernel(nogil=True)
def _gather(block, src, col, scale, t, x, u, o, ab, ws, surf_mu, lam, mu):
    n = block.shape[1]
    for k0 in range(0, n, CHUNK):
        k1 = min(k0 + CHUNK, n)
        for r in range(src.size):
            s = src[r]
            c = col[r]
            f = scale[r]
            if s == SRC_T:
                for k in range(k0, k1):
                    block[r, k] = t[k] * f
            elif s == SRC_X:
                for k in range(k0, k1):
                    block[r, k] = x[k, c] * f
            elif s == SRC_U:
                for k in range(k0, k1):
                    block[r, k] = u[k, c] * f
            elif s == SRC_OUT:
                for k in range(k0, k1):
                    block[r, k] = o[k, c] * f
            elif s == SRC_ABS:
                for k in range(k0, k1):
                    block[r, k] = ab[k, c] * f
            elif s == SRC_LAM:
                for k in range(k0, k1):
                    block[r, k] = lam[k, c] * f
            elif s == SRC_MU:
                for k in range(k0, k1):
                    block[r, k] = mu[k, c] * f
            elif s == SRC_MU_ROAD:
                for k in range(k0, k1):
                    block[r, k] = surf_mu[ws[k, c]] * f


def gather_frame(spec, raw, surf_mu, lam, mu, given=None) -> pd.DataFrame:
    """The log DataFrame of the columns in ``spec``, in that order.

    Parameters
    ----------
    spec : list of (str, int, int, float)
        (column name, source SRC_*, column of the source, scale [-]) per column.
    raw : RunArrays
        The integration's arrays (t, x, u, out, abs_active, wheel_surface).
    surf_mu : numpy.ndarray, shape (n_surface,) [-]
        Friction scale of each surface row.
    lam, mu : numpy.ndarray, shape (n, 4) [-]
        The truth peaks per sample and wheel.
    given : dict of str to numpy.ndarray or None
        The SRC_GIVEN columns by name (e.g. noisy sensor channels), shape (n,).

    Returns
    -------
    pandas.DataFrame
        float64 columns on one block.
    """
    n = raw.t.size
    block = np.empty((len(spec), n))
    names, src, col, scale = _spec_arrays(tuple(spec))
    _gather(block, src, col, scale, np.ascontiguousarray(raw.t, dtype=float),
            np.ascontiguousarray(raw.x), np.ascontiguousarray(raw.u),
            np.ascontiguousarray(raw.out), np.ascontiguousarray(raw.abs_active, dtype=float),
            np.ascontiguousarray(raw.wheel_surface, dtype=np.int64),
            np.ascontiguousarray(surf_mu, dtype=float), np.ascontiguousarray(lam),
            np.ascontiguousarray(mu))
    for r, (name, s, _, _) in enumerate(spec) if given else ():
        if s == SRC_GIVEN:
            block[r] = given[name]
    return pd.DataFrame(block.T, columns=names, copy=False)


_SPECS: dict = {}


def _spec_arrays(spec: tuple):
    """(column Index, src, col, scale) of a spec, memoised (a few specs serve every log; the
    Index is immutable and the arrays are only read)."""
    got = _SPECS.get(spec)
    if got is None:
        if len(_SPECS) > 64:
            _SPECS.clear()
        got = _SPECS[spec] = (pd.Index([s[0] for s in spec]),
                              np.array([s[1] for s in spec], dtype=np.int64),
                              np.array([s[2] for s in spec], dtype=np.int64),
                              np.array([s[3] for s in spec], dtype=float))
    return got
