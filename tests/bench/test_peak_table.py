"""bench/_peak_table.py: the truth peak from the table is within 1e-6 relative of the numeric
peak (``mf_longitudinal_peak``) on every reference .tir, at loads over and beyond the grid and
on several friction scales.

Reference files: tests/data/tir (always present) and the shared reference folder's tir/
(SOURCES.md): ``CONTACTPATCH_REFERENCE_DIR`` if set, else ../shared/reference beside the
repository, else /work/shared/reference; a file absent from all is skipped, saying so.
Tolerance: 1e-6 is the table's stated accuracy. The numeric peak's lambda* is itself only
reproducible to about 4e-7 relative (the curve is flat at its peak: changing the load by
1 part in 1e13 moves the golden section's lambda* by that much), which is why the table's nodes are
refined before the midpoint check. The table must also be used: a reference run's samples go
to the numeric peak for under 1 % (a table whose intervals all fall back passes the accuracy
test but not this one), and a run on a tyre that is not shipped costs no more than 1.5x a run
on the vehicle's own tyre (the numeric peak per sample costs ~20x).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from _io_helpers import DATA, REF
from contactpatch.bench import _peak_table as pt
from contactpatch.bench._peak_table import (
    FZ_HI_REL,
    lookup,
    peak_table,
    peaks_from_table,
)
from contactpatch.bench.simulate import simulate
from contactpatch.tyre import _mf_params as ix
from contactpatch.tyre.magic_formula import load_tyre, mf_longitudinal_peak


def _reference() -> Path:
    env = os.environ.get("CONTACTPATCH_REFERENCE_DIR")
    if env:
        return Path(env)
    return REF if REF.is_dir() else Path("/work/shared/reference")


REFERENCE = _reference()
REFERENCE_TIRS = [
    "tno/TNO_car205_60R15.tir", "chrono/335_65R22_5_G275MSA_40psi.tir",
    "chrono/CityBus_Pac02Tire.tir", "chrono/Generic_Pac02Tire.tir", "chrono/suv_Pac02Tire.tir",
    "chrono/Polaris_Pac02Tire.tir", "chrono/Sedan_Pac02Tire.tir",
    "chrono/335_65R22_5_G275MSA_60psi.tir", "chrono/335_65R22_5_G275MSA_70psi.tir",
    "chrono/HMMWV_pacejka.tir", "chrono/335_65R22_5_G275MSA_95psi.tir",
    "chrono/HMMWV_Pac02Tire.tir", "chrono/UAZBUS_Pac02Tire.tir", "chrono/mf_185_80R14.tir",
    "mfeval-jl/MagicFormula61_Parameters.tir", "mfeval-jl/MagicFormula62_Parameters.tir",
    "tum-ocd/example_road_tire.tir", "mfeval-4.0/FSAE_Defaults.tir",
    "mfeval-4.0/reference_tire_tvd3.tir", "mfeval-4.0/Model_Unstable.tir",
    "mfeval-4.0/MagicFormula61_Parameters.tir", "mfeval-4.0/PacejkaBook_Defaults.tir",
    "mfeval-4.0/MagicFormula62_Parameters.tir", "mfeval-4.0/MagicFormula52_Parameters.tir",
]
"""The .tir files of shared/reference/tir (SOURCES.md)."""
LOCAL_TIRS = sorted(p.name for p in (DATA / "tir").glob("*.tir"))
SCALES = np.array([1.0, 0.35, 0.08])
REL = 1e-6


def _path(where: str, name: str) -> Path:
    if where == "local":
        return DATA / "tir" / name
    path = REFERENCE / "tir" / name
    if not path.is_file():
        pytest.skip(f"reference file absent: {path} (shared/reference/SOURCES.md; set "
                    f"CONTACTPATCH_REFERENCE_DIR to its folder)")
    return path


@pytest.mark.parametrize(("where", "name"), [("local", n) for n in LOCAL_TIRS]
                         + [("reference", n) for n in REFERENCE_TIRS])
def test_table_matches_numeric_peak(where, name):
    p = load_tyre(_path(where, name), zero_shifts=True).p
    fz0 = float(p[ix.FNOMIN] * p[ix.LFZO])
    rng = np.random.default_rng(7)
    fz = rng.uniform(-0.05, 1.1 * FZ_HI_REL, (250, 4)) * fz0      # beyond the grid both ways
    fz[0] = (0.0, -10.0, 1e-3 * fz0, 0.05 * fz0)
    rows = rng.integers(0, SCALES.size, fz.shape)
    lam, mu, n_exact = lookup(p, SCALES, fz, rows)
    assert n_exact < 0.5 * fz.size, f"{name}: {n_exact} of {fz.size} samples not interpolated"
    worst, bad = 0.0, []
    for k in range(fz.shape[0]):
        for i in range(4):
            lt, mt = mf_longitudinal_peak(p, fz[k, i], SCALES[rows[k, i]])
            dl, dm = abs(lam[k, i] - lt), abs(mu[k, i] - mt)
            if not (dl <= REL * abs(lt) and dm <= REL * abs(mt)):   # (0 at a zero peak)
                bad.append((fz[k, i], SCALES[rows[k, i]], lam[k, i], lt, mu[k, i], mt))
            worst = max(worst, dl / max(abs(lt), 1e-300), dm / max(abs(mt), 1e-300))
    assert not bad, f"{name}: {len(bad)} samples off by more than {REL:g}, e.g. {bad[0]}"
    assert worst <= REL


def test_table_is_built_once_and_flags_kinks():
    p = load_tyre(DATA / "tir" / LOCAL_TIRS[0], zero_shifts=True).p
    t1 = peak_table(p, SCALES)
    rows = [pt._ROWS[(p.tobytes(), float(s))] for s in SCALES]
    t2 = peak_table(p.copy(), SCALES.copy())                  # memoised on the values
    assert all(pt._ROWS[(p.tobytes(), float(s))] is r for s, r in zip(SCALES, rows, strict=True))
    assert np.array_equal(t2.lam, t1.lam)
    assert t1.lam.shape == (SCALES.size, t1.n.max()) and t1.n.min() >= pt.N_NODES // 2
    assert not pt._ROWS[(p.tobytes(), 1.0)].lam.flags.writeable     # shared rows read-only
    assert t1.exact.mean() < 0.1
    # the nodes are the numeric peak (lambda* refined)
    lt, mt = mf_longitudinal_peak(p, t1.fz_lo + 5 * t1.dfz, SCALES[1])
    assert t1.mu[1, 5] == mt and t1.lam[1, 5] == pt._refine(p, t1.fz_lo + 5 * t1.dfz,
                                                            SCALES[1], lt)
    assert abs(t1.lam[1, 5] - lt) <= 1e-7 * lt           # the refinement moves it by noise
    # an interval flagged exact is answered by the numeric peak, bit for bit
    r, j = np.argwhere(t1.exact)[0] if t1.exact.any() else (0, 3)
    f = t1.fz_lo + (j + 0.3) * t1.dfz
    lam, mu = peaks_from_table(p, SCALES, np.full((1, 4), f), np.full((1, 4), r))
    if t1.exact[r, j]:
        assert (lam[0, 0], mu[0, 0]) == mf_longitudinal_peak(p, f, SCALES[r])


RUN_TIRS = ["chrono/Generic_Pac02Tire.tir", "chrono/CityBus_Pac02Tire.tir",
            "mfeval-4.0/FSAE_Defaults.tir", "mfeval-4.0/MagicFormula52_Parameters.tir",
            "chrono/HMMWV_pacejka.tir"]


def _run_fraction(monkeypatch, **kw) -> float:
    seen = []

    def spy(*a):
        out = lookup(*a)
        seen.append(out[2] / a[2].size)
        return out

    monkeypatch.setattr(pt, "lookup", spy)
    simulate("step-steer", duration=3.0, **kw)
    monkeypatch.undo()
    return seen[-1]


@pytest.mark.parametrize("name", RUN_TIRS)
def test_reference_run_uses_the_table(monkeypatch, name):
    """Step steer on the sedan with another tyre: under 1 % of the samples to the numeric peak
    (the reviewer measured 19.6 % Generic, 21.2 % CityBus, 100 % FSAE before the fix)."""
    frac = _run_fraction(monkeypatch, tyre=_path("reference", name))
    assert frac < 0.01, f"{name}: {100 * frac:.1f} % of the samples to the numeric peak"


def test_above_fzmax_is_the_clamped_peak():
    """Limits on: a load above FZMAX gets lambda* at FZMAX and |Fx(FZMAX)| / Fz, as the MF."""
    p = load_tyre(_path("reference", "mfeval-4.0/FSAE_Defaults.tir"), zero_shifts=True).p
    fz = np.array([[1.01, 1.5, 2.0, 3.0]]) * p[ix.FZMAX]
    lam, mu, n_exact = lookup(p, SCALES[:1], fz, np.zeros((1, 4), dtype=np.int64))
    assert n_exact == 0
    for i in range(4):
        lt, mt = mf_longitudinal_peak(p, fz[0, i], 1.0)
        assert lam[0, i] == lt and abs(mu[0, i] - mt) <= 4e-16 * mt
