"""Coverage of the force estimate's 2-sigma band (``_sd`` with the parameter term), per sensor
profile on a small fixed set: the brake lane change (S2) and the drive cycle, seed 0, with the
right parameters and with [K]'s m +10 %, Iz +7 %, Lf +7 %; through the runner (what
``contactpatch estimate`` does with the log's profile). Target: 90-99 % of the samples after
the settle time per force kind (docs/forces.md). The cases out of the band are strict xfails
with the measured share."""

from __future__ import annotations

from functools import cache

import pandas as pd
import pytest

from contactpatch.bench.simulate import simulate
from contactpatch.evaluate.forces import force_coverage
from contactpatch.runner import EstimateOptions
from contactpatch.runner.forces import run
from contactpatch.vehicle.params import load_vehicle

RIGHT, WRONG = (1.0, 1.0, 1.0), (1.10, 1.07, 1.07)

# measured share [%] of every case out of 90-99 % (seed 0; the reason in docs/forces.md)
OUT_OF_BAND = {
    ("paper", "brake-lane-change", RIGHT, "fy_axle"): 99.8,
    ("paper", "brake-lane-change", RIGHT, "fy_wheel"): 99.2,
    ("paper", "drive-cycle", RIGHT, "fy_axle"): 100.0,
    ("paper", "drive-cycle", RIGHT, "fy_wheel"): 100.0,
    ("paper", "drive-cycle", WRONG, "fy_axle"): 89.96,
    ("production", "brake-lane-change", RIGHT, "fy_axle"): 99.5,
    ("production", "brake-lane-change", WRONG, "fy_axle"): 88.3,
    ("production", "drive-cycle", RIGHT, "fx"): 80.5,
    ("production", "drive-cycle", RIGHT, "fy_axle"): 99.6,
    ("production", "drive-cycle", RIGHT, "fy_wheel"): 99.7,
    ("production", "drive-cycle", WRONG, "fx"): 77.6,
}


@cache
def _coverage(noise, manoeuvre, scale):
    r = simulate(manoeuvre, noise=noise, seed=0)
    frame = run(r.table, r.meta, EstimateOptions(vehicle=load_vehicle().perturbed(*scale)))
    truth = r.table[["t"] + [c for c in r.table if c.startswith("true_f")]]
    cov = force_coverage(pd.concat([truth, frame], axis=1))
    return {kind: 100.0 * c["share"] for kind, c in cov.items()}


CASES = [(n, m, s, k) for n in ("paper", "production")
         for m in ("brake-lane-change", "drive-cycle") for s in (RIGHT, WRONG)
         for k in ("fx", "fy_axle", "fy_wheel")]


def _param(case):
    if case not in OUT_OF_BAND:
        return pytest.param(*case, id="-".join(map(str, case)))
    return pytest.param(*case, id="-".join(map(str, case)), marks=pytest.mark.xfail(
        strict=True, reason=f"measured {OUT_OF_BAND[case]:.4g} % inside 2 sd, target 90-99 %"))


@pytest.mark.parametrize("noise, manoeuvre, scale, kind", [_param(c) for c in CASES])
def test_two_sigma_band_covers_the_truth_for_90_to_99_percent(noise, manoeuvre, scale, kind):
    share = _coverage(noise, manoeuvre, scale)[kind]
    assert 90.0 <= share <= 99.0, (noise, manoeuvre, scale, kind, round(share, 2))
