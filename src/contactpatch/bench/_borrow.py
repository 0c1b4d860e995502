"""Borrowed array views for the bench kernel's step: the same array without its owner reference.

numba counts references to every array it hands to a compiled function: each call of a kernel
or formula that takes arrays increments and decrements the arrays' reference counts
(``NRT_incref``/``NRT_decref``, an atomic read-modify-write each on the array's ``meminfo``)
unless its reference-count pruning can pair them up, which it cannot across the branches of the
bench's step. In the RK4 loop that is a few dozen atomic operations per step, about a quarter of
the step's time. :func:`borrowed` returns the same array (same type, data, shape and strides)
with a null ``meminfo``: numba's reference counting skips a null ``meminfo`` (one comparison,
no atomic operation), and the compiled code of every function the view is handed to is the same
as for the owned array, because the type is the same, so every floating-point operation (and
its rounding) is unchanged.

Lifetime: a borrowed view does not keep its data alive. The caller keeps the owner alive for as
long as the view is used: a kernel's arguments are held by its caller; an array the kernel
allocates itself must be used after the last use of its view (:func:`keep_alive`), or numba
frees it after its own last use.
"""

from __future__ import annotations

import numba
from numba.core import cgutils, types
from numba.extending import intrinsic

__all__ = ["borrowed", "keep_alive"]


@intrinsic
def borrowed(typingctx, arr):
    """The array ``arr`` without an owner reference (see the module docstring)."""
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, sig, args):
        src = context.make_array(arr)(context, builder, value=args[0])
        dst = context.make_array(arr)(context, builder)
        dst.meminfo = cgutils.get_null_value(dst.meminfo.type)
        dst.parent = cgutils.get_null_value(dst.parent.type)
        dst.nitems = src.nitems
        dst.itemsize = src.itemsize
        dst.data = src.data
        dst.shape = src.shape
        dst.strides = src.strides
        return dst._getvalue()

    return arr(arr), codegen


@intrinsic
def keep_alive(typingctx, owners):
    """Nothing; a use of ``owners`` (a tuple of arrays), so that numba keeps them alive up to
    this point (the owners of borrowed views)."""
    if not isinstance(owners, types.BaseTuple):
        return None

    def codegen(context, builder, sig, args):
        return context.get_dummy_value()

    return types.none(owners), codegen


if numba.config.DISABLE_JIT:
    # interpreted (NUMBA_DISABLE_JIT=1, tests/test_nojit.py): an intrinsic cannot be called from
    # Python; the plain array is the same array, and Python keeps its owners alive anyway
    def borrowed(arr):  # noqa: F811
        """The array ``arr`` itself (interpreted path; see the module docstring)."""
        return arr

    def keep_alive(owners):  # noqa: F811
        """Nothing (interpreted path)."""
        return None
