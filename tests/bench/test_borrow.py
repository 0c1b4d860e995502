"""bench/_borrow.py: a borrowed view is the same array (type, data, shape, strides), writes
through it land in the owner, and it carries no owner reference (a null meminfo)."""

from __future__ import annotations

import numpy as np
from numba.core import types

from contactpatch._jit import kernel
from contactpatch.bench._borrow import borrowed, keep_alive


@kernel
def _fill_through_view(a, b2):
    own = np.zeros(5)
    v = borrowed(own)
    w = borrowed(a)
    m = borrowed(b2)
    for i in range(5):
        v[i] = 2.0 * w[i] + m[i % 2, i % 3]
        w[i] += 1.0
    s = v.sum() + m.shape[0] * 10.0 + m.shape[1]
    keep_alive((own,))
    return own, s


def test_borrowed_view_is_the_array():
    a = np.arange(5.0)
    b2 = np.arange(6.0).reshape(2, 3)
    own, s = _fill_through_view(a, b2)
    expect = 2.0 * np.arange(5.0) + np.array([b2[i % 2, i % 3] for i in range(5)])
    np.testing.assert_array_equal(own, expect)          # the kernel's own array, written via v
    np.testing.assert_array_equal(a, np.arange(5.0) + 1.0)   # the caller's, written via w
    assert s == expect.sum() + 23.0


def test_borrowed_types_only_arrays():
    assert borrowed._defn(None, types.float64) is None        # not an array: no typing
    assert keep_alive._defn(None, types.float64) is None
