"""The parameter sds the force estimate uses after an identification (runner/forces.py): the
identification's own sd of each accepted value, capped at its acceptance bound; the belief's sd
for a value kept."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from contactpatch.estimators.forces import PARAM_SD, PARAM_SD_IDENTIFIED
from contactpatch.runner.forces import _identified_sd
from contactpatch.vehicle.params import load_vehicle


def test_sigma_p_after_identification_is_the_identifications_covariance():
    car = load_vehicle()
    believed = car.perturbed(1.10, 1.07, 1.07)
    # m and Lf accepted (changed), Iz kept (the belief's value)
    ident = SimpleNamespace(vehicle=car.perturbed(1.01, 1.07, 0.99),
                            sd={"m": 0.008 * car.m * 1.01, "iz": 0.01 * car.iz,
                                "lf": 0.5 * car.lf})
    got = _identified_sd(PARAM_SD, ident, believed)
    assert got["m"] == pytest.approx(0.008)                  # ident.sd / value
    assert got["iz"] == PARAM_SD["iz"]                       # Iz unchanged: the belief's sd
    assert got["lf"] == PARAM_SD_IDENTIFIED["lf"]            # 50 % capped at the bound
    assert {k: got[k] for k in PARAM_SD if k not in ("m", "iz", "lf")} == {
        k: PARAM_SD[k] for k in PARAM_SD if k not in ("m", "iz", "lf")}
    ident.sd = {"m": math.nan}
    assert _identified_sd(PARAM_SD, ident, believed)["m"] == PARAM_SD_IDENTIFIED["m"]
    assert _identified_sd({"m": 0.001}, ident, believed)["m"] == 0.001   # never above belief
