"""Targets of the friction peak on production sensors (docs/friction_oe.md), checked on
representative st-friction cases: straight braking under the threshold ABS, production sensors,
estimated speed, method OE (the default of every log).

The campaign's figures (docs/friction_oe.md, "Third pass") are the measurement;
these tests re-run one case each so that a change of the estimator shows here. Targets not
met are strict xfails whose reason states the measured numbers.
"""

import numpy as np
import pandas.testing as pd_testing
import pytest

from contactpatch.studies.friction import friction_table
from contactpatch.studies.friction_calibration import calibration_table, wilson

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def dry_sim():
    from contactpatch.bench.simulate import simulate

    return simulate("straight-braking", road="asphalt_dry", noise="production", seed=0,
                    tyre_model="mf", speed_kph=90.0, abs="threshold")


@pytest.fixture(scope="module")
def dry_production(dry_sim):
    return friction_table(dry_sim.table, dry_sim.meta, methods=("oe", "rls"))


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
    """The trust rule on one case: a 'valid' OE estimate is never off by more than 3 sd, and
    every flagged lower bound ('no peak', 'implausible') lies at or below the truth (the
    threshold ABS runs past the peak: the largest slip seen, the old output, lay 7-29 %
    above it). Every row is one of the three kinds, so the check is never empty."""
    d = _oe(dry_production)
    v = d[d["valid"] == 1.0]
    assert ((v["lambda z"].abs() <= 3) & (v["mu z"].abs() <= 3)).all(), v
    lb = d[d["status"].isin(["no peak", "implausible"])]
    assert ((lb["lambda %"] <= 0) & (lb["mu %"] <= 0)).all(), lb[["wheel", "lambda %", "mu %"]]
    wide = d[d["status"] == "wide interval"]
    assert len(v) + len(lb) + len(wide) == len(d) == 4, d["status"]


def test_valid_oe_estimates_on_paper_noise_are_within_3_sd_and_exist():
    """The trust rule where 'valid' is given (paper noise, dry concrete, MF truth, 90 km/h,
    seed 0: measured RL, RR valid, lambda -0.2 / -1.8 %, |z| <= 0.35): the valid set is not
    empty and no valid estimate is off by more than 3 sd (lambda and mu)."""
    from contactpatch.bench.simulate import simulate

    sim = simulate("straight-braking", road="concrete_dry", noise="paper", seed=0,
                   tyre_model="mf", speed_kph=90.0, abs="threshold")
    d = _oe(friction_table(sim.table, sim.meta, methods=("oe",)))
    v = d[d["valid"] == 1.0]
    assert len(v) >= 1, d[["wheel", "status", "lambda %", "lambda z"]]
    assert ((v["lambda z"].abs() <= 3) & (v["mu z"].abs() <= 3)).all(), v


def test_the_speed_guards_rejected_samples_do_not_feed_the_friction_fit(dry_sim):
    """A sign flip and a 1e12 value in omega_fl at t = 2.5 s (the speed guard rejects both,
    qual_omega_fl != 0): the friction output is the same for both faults and for a missing
    sample (the value never enters the fit), the other wheels equal the clean run's, and
    where FL differs from the clean run it is not valid (flagged)."""
    from contactpatch.estimators.friction_peak import config_for_log, estimate_friction_peak
    from contactpatch.estimators.speed import config_for_log as speed_config
    from contactpatch.estimators.speed import estimate_speed
    from contactpatch.vehicle.params import load_vehicle

    veh = load_vehicle()
    df, meta = dry_sim.table, dry_sim.meta
    cfg = config_for_log(meta)

    def run(d):
        sp = estimate_speed(d, veh, speed_config(meta, veh))
        return estimate_friction_peak(d, veh, cfg, speed=sp.vx, omega_qual=sp.qual).to_frame(), sp

    clean, _ = run(df)
    k = int(np.searchsorted(df["t"].to_numpy(), 2.5))
    outs = []
    for val in (-df["omega_fl"].iloc[k], 1e12, np.nan):
        d = df.copy()
        d.loc[d.index[k], "omega_fl"] = val
        f, sp = run(d)
        assert sp.qual[k, 0] != 0, sp.qual[k]
        outs.append(f)
    for f in outs[1:]:
        pd_testing.assert_frame_equal(f, outs[0])
    f = outs[0]
    for w in ("fr", "rl", "rr"):
        cols = [c for c in f.columns if c.endswith(f"_{w}") or c.endswith(f"_{w}_sd")]
        pd_testing.assert_frame_equal(f[cols], clean[cols])
    diff = (f["est_slip_peak_fl"] != clean["est_slip_peak_fl"]).to_numpy()
    assert not np.isin(f["est_friction_valid_fl"].to_numpy()[diff], (2, 3)).any()


@pytest.mark.xfail(strict=True, reason=(
    "target: >= 80 % of events valid with median |lambda %| <= 3 and |mu %| <= 2 on dry "
    "asphalt, production, MF truth. Measured on this case (90 km/h, seed 0, the ABS-mode "
    "speed estimate: RMS 0.79 % under braking; relaxed slip widened by the kinematic fit's "
    "spread; the lower bound of 'no peak' from the window means): no wheel valid, all four "
    "'no peak'. FL, FR: the fit puts lambda* at 0.178 / 0.190 against 0.15 (+19 / +27 %, "
    "shape E at 0.89), the largest slip seen 0.156 is below 0.9 of it, so 'not reached'; "
    "output = the lower bound, lambda -45.4 / -42.7 %, mu -28.6 / -28.1 %; RL, RR lower bound "
    "lambda -61.9 / -85.8 %, mu -46.8 / -70.9 %. Over four grip surfaces (16 events, MF): 0 "
    "valid, 15 'no peak' (every bound below the truth), 1 'wide interval' (|z| 0.7) "
    "(docs/friction_oe.md, 'Third pass')."))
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


def test_the_oe_interval_is_not_narrower_than_the_events_cramer_rao_bound():
    """The floor of the interval is the event's Cramér-Rao bound (its mean estimated load and
    speed, not the static load at 25 m/s): on a Burckhardt-tyre log with the paper noise (the
    bound's own reading of it, studies/friction_bound.py), the sd of lambda* of every wheel's
    pooled OE event that carries an interval is at least the bound of that event's rows."""
    from contactpatch.bench.simulate import simulate
    from contactpatch.estimators.friction_peak import config_for_log, identify_log
    from contactpatch.studies.friction_bound import lambda_star_bound
    from contactpatch.vehicle.params import load_vehicle

    sim = simulate("straight-braking", road="asphalt_dry", noise="paper", seed=0,
                   tyre_model="burckhardt", speed_kph=90.0, abs="threshold")
    df, meta = sim.table, sim.meta
    res = identify_log(df, load_vehicle(), df["true_vx"].to_numpy(), config_for_log(meta))
    checked = 0
    for ev in res.events:
        if ev.track is None or ev.track.lam_star_sd[-1] >= 1.0:
            continue
        w = ("fl", "fr", "rl", "rr")[ev.wheel]
        step = int(res.samples.index[1] - res.samples.index[0])
        i0 = int(res.samples.index[ev.start]) - step + 1
        i1 = int(res.samples.index[ev.stop - 1]) + 1
        crb = lambda_star_bound(df, meta, w, event_rows=(i0, i1))
        assert ev.track.lam_star_sd[-1] >= crb["sd"], (w, ev.track.lam_star_sd[-1], crb)
        checked += 1
    assert checked >= 1
