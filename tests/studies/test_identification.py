"""The force target of identification from ordinary driving (axle-Fy e_max <= 5 % in >= 90 % of
the drive-cycle cases with identification): met noise-free from the update on, not met over
the whole log (the beliefs are wrong until the update at 70 s) nor with production sensors
(where the estimator is above 5 % with the true parameters). Truth: bench drive-cycle, MF, sedan.
"""

from __future__ import annotations

import pandas as pd
import pytest

from contactpatch.bench.simulate import simulate
from contactpatch.studies.identification import drive_cycle_case, summary

WRONG = {"m": 10.0, "iz": 7.0, "lf": 7.0}   # the paper's robustness beliefs [%]


@pytest.fixture(scope="module")
def clean_case():
    return drive_cycle_case("none", 0, WRONG, run=simulate("drive-cycle"))


@pytest.mark.slow
def test_noise_free_from_the_update_on_axle_fy_is_within_5_percent(clean_case):
    row = clean_case
    assert row["t_update"] == pytest.approx(60.0)
    assert row["m_accepted"] and row["iz_accepted"] and row["lf_accepted"]
    assert abs(row["m_id"]) <= 3 and abs(row["iz_id"]) <= 8 and abs(row["lf_id"]) <= 3
    assert row["fy_axle_after"] <= 5.0 and row["fy_axle_true"] <= 5.0
    assert row["fy_axle_after"] < row["fy_axle_all"]           # the update helps


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "measured: over the whole log the beliefs are wrong until the update at 60 s; axle-Fy "
    "e_max 12.1 % here (m +10 %, Iz +7 %, Lf +7 %; 1.57 % from the update on); campaign "
    "drive-cycle-ident, noise none, with identification: 5 of 20 cases (25 %) <= 5 % over the "
    "whole log, median 6.8 %, max 11.5 % (from the update on, study: 20 of 20, max 1.57 %)"))
def test_noise_free_whole_log_axle_fy_is_within_5_percent(clean_case):
    assert clean_case["fy_axle_all"] <= 5.0


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "measured: production sensors: no update in 20 of 20 cases (m kept: the brake-torque "
    "estimate's gain sd 11 % floors its sd; Lf kept: sd 0.06-0.5 m); campaign "
    "drive-cycle-ident: axle-Fy e_max <= 5 % in 0 of 20 cases, median 16.1 %, max 23.1 %; "
    "with the true parameters median 13.9 %, max 18.2 % (the force estimator's floor on "
    "production logs)"))
def test_production_axle_fy_is_within_5_percent():
    row = drive_cycle_case("production", 1, WRONG)
    assert row["fy_axle_all"] <= 5.0


def test_summary_counts_shares_and_wrong_acceptances():
    rows = [{"noise": "none", "t_update": 70.0, "m_accepted": True, "m_id": 4.0,
             "iz_accepted": True, "iz_id": 1.0, "lf_accepted": False, "lf_id": 9.0,
             "fy_axle_all": 8.0, "fy_axle_after": 2.0, "fy_axle_true": 2.0},
            {"noise": "none", "t_update": float("nan"), "m_accepted": False, "m_id": 9.0,
             "iz_accepted": False, "iz_id": 1.0, "lf_accepted": False, "lf_id": 0.0,
             "fy_axle_all": 6.0, "fy_axle_after": float("nan"), "fy_axle_true": 4.0}]
    s = summary(pd.DataFrame(rows)).loc["none"]
    assert s["cases"] == 2 and s["updated"] == 0.5
    assert s["m_wrong"] == 1 and s["iz_wrong"] == 0 and s["lf_wrong"] == 0
    assert s["fy_all_ok"] == 0.0 and s["fy_after_ok"] == 0.5 and s["fy_true_ok"] == 1.0
