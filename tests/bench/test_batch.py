"""bench/batch.py: a list of cases on threads gives, bit for bit, the lone runs' results."""

from __future__ import annotations

import numpy as np

from contactpatch.bench.batch import run_batch, simulate_batch
from contactpatch.bench.integrate import run
from contactpatch.bench.simulate import simulate

CASES = [("step-steer", {"duration": 2.0, "amplitude": 0.02}),
         ("straight-braking", {"duration": 2.5}),
         ("step-steer", {"duration": 1.0, "amplitude": 0.04, "tyre_model": "burckhardt"}),
         "double-lane-change"]


def _same_raw(a, b):
    for f in ("t", "x", "u", "out", "abs_active", "wheel_surface", "u_grid", "theta_grid",
              "omega_grid"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f


def test_simulate_batch_equals_lone_runs():
    batch = simulate_batch(CASES, workers=2)
    assert len(batch) == len(CASES)
    for case, got in zip(CASES, batch, strict=True):
        name, kw = (case, {}) if isinstance(case, str) else case
        lone = simulate(name, **kw)
        assert list(got.table.columns) == list(lone.table.columns)
        assert np.array_equal(got.table.to_numpy(), lone.table.to_numpy())
        _same_raw(got.raw, lone.raw)


def test_run_batch_equals_lone_runs():
    from contactpatch.bench.manoeuvres import build

    base = simulate("step-steer", duration=2.0)
    cases = []
    for amp in (0.01, 0.02, 0.03):
        scn = build("step-steer", duration=2.0, amplitude=amp)
        cases.append({"x0": base.raw.x[0], "duration": 2.0, "rate_hz": 1000.0,
                      "plant_params": base.plant, "road": base.road,
                      "ctrl": _ctrl(scn), "tables": scn.tables()})
    got = run_batch(cases, workers=3)
    for c, g in zip(cases, got, strict=True):
        _same_raw(g, run(**c))
    assert not np.array_equal(got[0].x, got[2].x)       # the cases differ


def _ctrl(scn):
    from contactpatch.bench.simulate import _controls
    from contactpatch.vehicle.params import load_vehicle

    return _controls(scn, load_vehicle(), {})


def test_empty_batch():
    assert simulate_batch([]) == [] and run_batch([]) == []
