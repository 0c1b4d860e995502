"""The bench's results are those of the commit the speed work started from (99daeb8).

Every manoeuvre, and the tyre models, ABS modes, noise modes, vehicles and rates that take other
paths through the kernel (tests/bench/bench_digests.py lists them), is simulated and compared
with the digests recorded at 99daeb8:

* every log column except the truth peaks, and every raw array (states, inputs, outputs, ABS
  flags, wheel surfaces, the integration-grid arrays): on the CPU and numba the digests were
  made with, bit for bit (SHA-256); on any machine, the weighted column sums within 1e-12 of
  sum |x| (last-bit differences of another CPU's FMA contraction stay far below that, a change
  of one sample by more than ~1e-8 relative does not);
* the truth-peak columns (from the table since, bench/_peak_table.py): within 1e-6 relative of
  the numeric peak ``mf_longitudinal_peak`` at the sample's load and road, on a subsample.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from bench_digests import (  # tests/bench (pytest puts the test's folder on sys.path)
    CASES,
    DIGEST_FILE,
    PEAK_PREFIXES,
    case_record,
    machine,
    run_case,
)

DIGESTS = json.loads(DIGEST_FILE.read_text())
SAME_MACHINE = DIGESTS["machine"] == machine()
SUM_REL = 1e-12
"""Tolerance of the weighted sums, relative to sum |x| of the column (see the docstring)."""
PEAK_REL = 1e-6
"""The table's stated accuracy against the numeric peak."""
HISTORY_DEPENDENT = {"straight-braking/brush"}
"""Cases whose last bits depend on what numba compiled before in the process, at 99daeb8 as
today (the brush tyre's table: from a fresh cache, brush-first and step-steer-first processes
differ in 26 digests at ~1e-15 relative, docs/bench_speed.md): held to the 1e-12 sums on every
machine, not to SHA-256, so the suite's verdict does not depend on its order."""


def _compare(name, rec, ref, exact=True):
    assert rec["dtype"] == ref["dtype"] and rec["shape"] == ref["shape"], name
    if SAME_MACHINE and exact:
        assert rec["sha256"] == ref["sha256"], f"{name}: not bit-identical to 99daeb8"
    if "sum" in ref:
        scale = np.asarray(ref["abssum"]) + 1e-300
        for key in ("sum", "wsum"):
            err = np.abs(np.asarray(rec[key]) - np.asarray(ref[key])) / scale
            assert np.all(err <= SUM_REL), f"{name} {key}: {err.max():.2e}"


@pytest.mark.parametrize("case", list(CASES))
def test_run_unchanged(case):
    res = run_case(case)
    rec = case_record(res)
    ref = DIGESTS["cases"][case]
    assert rec["columns"] == ref["columns"]
    assert set(rec["column_digests"]) == set(ref["column_digests"])
    exact = case not in HISTORY_DEPENDENT
    for col, r in ref["column_digests"].items():
        _compare(f"{case}: {col}", rec["column_digests"][col], r, exact)
    assert set(rec["raw"]) == set(ref["raw"])
    for f, r in ref["raw"].items():
        _compare(f"{case}: raw.{f}", rec["raw"][f], r, exact)
    if res.meta["tyre_model"] == "mf":
        _check_peaks(res)


def _check_peaks(res):
    from contactpatch.tyre.magic_formula import mf_longitudinal_peak

    tab = res.table
    rows = np.unique(np.r_[np.arange(0, len(tab), 97), len(tab) - 1])
    for w in ("fl", "fr", "rl", "rr"):
        fz = tab[f"true_fz_{w}"].to_numpy()[rows]
        scale = tab[f"true_mu_road_{w}"].to_numpy()[rows]
        lam = tab[f"{PEAK_PREFIXES[0]}{w}"].to_numpy()[rows]
        mu = tab[f"{PEAK_PREFIXES[1]}{w}"].to_numpy()[rows]
        for k in range(rows.size):
            lt, mt = mf_longitudinal_peak(res.plant.tp, float(fz[k]), float(scale[k]))
            assert abs(lam[k] - lt) <= PEAK_REL * abs(lt), (w, rows[k], lam[k], lt)
            assert abs(mu[k] - mt) <= PEAK_REL * abs(mt), (w, rows[k], mu[k], mt)
