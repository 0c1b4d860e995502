"""Targets of the friction peak on production sensors (docs/friction_oe.md), checked on
representative st-friction cases: straight braking under the threshold ABS, production sensors,
estimated speed, method OE (the default of every log).

The campaign's figures (48 cases, docs/friction_oe.md "Campaign figures") are the measurement;
these tests re-run one case each so that a change of the estimator shows here. Targets not
met are strict xfails whose reason states the measured numbers.
"""

import numpy as np
import pytest

from contactpatch.studies.friction import friction_table
from contactpatch.studies.friction_calibration import calibration_table, wilson

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def dry_production():
    from contactpatch.bench.simulate import simulate

    sim = simulate("straight-braking", road="asphalt_dry", noise="production", seed=0,
                   tyre_model="mf", speed_kph=90.0, abs="threshold")
    return friction_table(sim.table, sim.meta, methods=("oe", "rls"))


def _oe(data):
    return data[(data["method"] == "OE") & (data["v"] == "estimated")]


def test_oe_rows_carry_interval_and_validity_beside_lambda_star(dry_production):
    """Every OE row has lambda*_hat with its sd, its z and its validity (the report's and the
    demo's friction table shows them beside lambda*); the seed's RLS rows are still there in
    the Tables 8.4/8.5 layout; nothing is NaN in the estimate columns."""
    d = _oe(dry_production)
    assert len(d) == 4, d
    for col in ("lambda*_hat", "lambda sd %", "lambda z", "mu*_hat", "mu sd %", "valid",
                "status"):
        assert col in d.columns, col
    assert np.isfinite(d[["lambda*_hat", "lambda sd %", "mu*_hat", "mu sd %"]]).all().all()
    assert (dry_production["method"] == "RLS").sum() >= 4


def test_no_valid_oe_estimate_beyond_3_sd_on_dry_production(dry_production):
    """The trust rule on one case: a 'valid' OE estimate is never off by more than 3 sd."""
    d = _oe(dry_production)
    v = d[d["valid"] == 1.0]
    assert ((v["lambda z"].abs() <= 3) & (v["mu z"].abs() <= 3)).all(), v


@pytest.mark.xfail(strict=True, reason=(
    "target: >= 80 % of events valid with median |lambda %| <= 3 and |mu %| <= 2 on dry "
    "asphalt, production, MF truth. Measured on this case after the second pass (relaxed "
    "slip widened by the kinematic fit's spread; 90 km/h, seed 0, estimated speed): no wheel "
    "valid; FL, FR 'wide interval' (lambda* -11.5 / -10.4 %, sd 18.6 / 10.2 %; mu* +7.7 / "
    "+7.1 %), RL, RR 'no peak' (lower bound +28.3 / +25.8 %). Over four grip surfaces (16 "
    "events, MF): median |lambda %| 18.8 (first pass 24.8), |mu %| 7.4 (5.7), 0 of 16 valid "
    "(docs/friction_oe.md, 'Second pass')."))
def test_target_valid_share_and_accuracy_on_dry_production(dry_production):
    d = _oe(dry_production)
    assert d["valid"].mean() >= 0.8, d[["wheel", "status", "lambda %", "mu %"]]
    assert d["lambda %"].abs().median() <= 3 and d["mu %"].abs().median() <= 2


def test_calibration_table_counts_and_wilson_interval():
    """The campaign summary on hand-made events: the counts and the Wilson interval (95 %)
    against the closed form at 19/20."""
    import pandas as pd

    ev = pd.DataFrame({"road": ["asphalt_dry"] * 4 + ["snow"] * 2, "noise": "production",
                       "tyre_model": "mf", "lambda %": [1, -2, 3, 10, 5, 50],
                       "mu %": [1, 1, -1, 2, 3, 20], "lambda z": [0.5, -1, 2.5, 0.1, 1, 9],
                       "mu z": [0.1, 0.1, 0.2, 3.5, 0.2, 1], "valid": [1, 1, 1, 1, 0, 0.0]})
    t = calibration_table(ev).set_index("surfaces")
    g = t.loc["grip"]
    assert g["events"] == 4 and g["valid"] == 4
    assert g["coverage 95 %"] == 0.5 and g["valid beyond 3 sd"] == 0.25
    assert t.loc["low", "valid share"] == 0.0
    lo, hi = wilson(19, 20)
    assert abs(lo - 0.7639) < 1e-3 and abs(hi - 0.9911) < 1e-3, (lo, hi)
