"""bench/_peak_table.py: the truth peak from the table is within 1e-6 relative of the numeric
peak (``mf_longitudinal_peak``) on every reference .tir, at loads over and beyond the grid and
on several friction scales.

Reference files: tests/data/tir (always present) and ../shared/reference/tir (SOURCES.md; a
file that is absent is skipped, saying so; ``CONTACTPATCH_REFERENCE_DIR`` points elsewhere).
Tolerance: 1e-6 is the table's stated accuracy. The numeric peak's lambda* is itself only
reproducible to about 4e-7 relative (the curve is flat at its peak: changing the load by
1 part in 1e13 moves the golden section's lambda* by that much), so the cubic's own error
(below 1e-9) is not what the test sees: it sees that noise, and an interval where the cubic
is not good (a kink) must have been left to the numeric peak.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from _io_helpers import DATA, REF
from contactpatch.bench._peak_table import (
    FZ_HI_REL,
    N_NODES,
    peak_table,
    peaks_from_table,
)
from contactpatch.tyre import _mf_params as ix
from contactpatch.tyre.magic_formula import load_tyre, mf_longitudinal_peak

REFERENCE = Path(os.environ.get("CONTACTPATCH_REFERENCE_DIR", REF))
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
    lam, mu = peaks_from_table(p, SCALES, fz, rows)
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
    assert peak_table(p.copy(), SCALES.copy()) is t1           # memoised on the values
    assert t1.lam.shape == (SCALES.size, N_NODES)
    # the interpolated nodes are the numeric peak itself
    lt, mt = mf_longitudinal_peak(p, t1.fz_lo + 5 * t1.dfz, SCALES[1])
    assert (t1.lam[1, 5], t1.mu[1, 5]) == (lt, mt)
    # an interval flagged exact is answered by the numeric peak, bit for bit
    r, j = np.argwhere(t1.exact)[0] if t1.exact.any() else (0, 3)
    f = t1.fz_lo + (j + 0.3) * t1.dfz
    lam, mu = peaks_from_table(p, SCALES, np.full((1, 4), f), np.full((1, 4), r))
    if t1.exact[r, j]:
        assert (lam[0, 0], mu[0, 0]) == mf_longitudinal_peak(p, f, SCALES[r])
