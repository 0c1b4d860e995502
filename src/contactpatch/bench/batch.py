"""Batches of bench runs on a thread pool: one process uses every core.

The integration kernel (``integrate._run``) is compiled with ``nogil``: while a thread is in
it, the others run Python or their own kernels. :func:`run_batch` maps :func:`integrate.run`
over a list of cases; :func:`simulate_batch` maps :func:`simulate.simulate` (the kernels run
in parallel, the table assembly of the runs interleaves under the GIL). Each result is bit
for bit the one a lone call gives (tests/bench/test_batch.py). Figures: docs/bench_speed.md.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

from contactpatch.bench.integrate import RunArrays, run
from contactpatch.bench.simulate import SimulationResult, simulate

__all__ = ["run_batch", "simulate_batch"]


def _workers(n: int, workers: int | None) -> int:
    return max(1, min(n, workers or os.cpu_count() or 1))


def _map(fn, items, workers):
    if not items:
        return []
    w = _workers(len(items), workers)
    if w == 1:
        return [fn(it) for it in items]
    with ThreadPoolExecutor(max_workers=w) as pool:
        return list(pool.map(fn, items))


def run_batch(cases, workers: int | None = None) -> list[RunArrays]:
    """:func:`contactpatch.bench.integrate.run` over a list of cases on threads.

    Parameters
    ----------
    cases : sequence of dict
        Each the keyword arguments of ``run``: x0, duration [s], rate_hz [Hz], plant_params,
        road, ctrl, tables (optionally max_step [s]).
    workers : int or None
        Threads; None: the machine's CPU count (at most the number of cases).

    Returns
    -------
    list of RunArrays
        The runs, in the order of ``cases``.
    """
    return _map(lambda c: run(**c), list(cases), workers)


def simulate_batch(cases, workers: int | None = None) -> list[SimulationResult]:
    """:func:`contactpatch.bench.simulate.simulate` over a list of cases on threads.

    Parameters
    ----------
    cases : sequence of (str, dict) or str
        Each a manoeuvre name with the keyword arguments of ``simulate`` (or the name alone).
    workers : int or None
        Threads; None: the machine's CPU count (at most the number of cases).

    Returns
    -------
    list of SimulationResult
        In the order of ``cases``.

    Raises
    ------
    InputError
        A case's error, as ``simulate`` raises it (the first in the order of ``cases``).
    """
    items = [(c, {}) if isinstance(c, str) else (c[0], dict(c[1])) for c in cases]
    return _map(lambda it: simulate(it[0], **it[1]), items, workers)
