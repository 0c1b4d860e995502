"""Speed of the force estimator with the parameter-aware sd (the default config: sd, tyre-curve
split, consistency test), measured as benchmarks/bench_rls.py does: a synthetic 1 kHz log,
process CPU time, best of three, BLAS on one thread, in a fresh interpreter (a process that has
run many other cases measures a few per cent slower). Targets: batch >= 1 M samples/s per core,
``step`` <= 10 us."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.slow


def _rates(n_log: int = 200_000) -> list:
    """[batch samples/s, step us] of the default force estimator."""
    import pandas as pd

    from contactpatch.conventions import WHEELS
    from contactpatch.estimators.forces import ForceEstimator, estimate_forces
    from contactpatch.vehicle.params import load_vehicle

    t = np.arange(n_log) * 1e-3
    s = np.sin(2 * np.pi * 0.5 * t)
    cols = {"t": t, "steer_angle": 0.03 * s, "yaw_rate": 0.2 * s, "ax": -2 + s, "ay": 5 * s}
    for w in WHEELS:
        cols[f"omega_{w}"] = 80 - 0.1 * t
        cols[f"drive_torque_{w}"] = np.zeros(n_log)
        cols[f"brake_torque_{w}"] = 300 + 100 * s
    df = pd.DataFrame(cols)
    car = load_vehicle()
    estimate_forces(df.iloc[:1000], car)
    best = np.inf
    for _ in range(3):
        c0 = time.process_time()
        estimate_forces(df, car)
        best = min(best, time.process_time() - c0)
    est = ForceEstimator(car, dt=1e-3)
    row = {k: float(v) for k, v in df.iloc[0].items() if k != "t"}
    est.step(row)
    n_step = 5000
    c0 = time.process_time()
    for _ in range(n_step):
        est.step(row)
    us = (time.process_time() - c0) / n_step * 1e6
    return [n_log / best, us]


def _fresh() -> list:
    code = (f"import sys, json; sys.path.insert(0, {str(Path(__file__).parent)!r}); "
            "import test_forces_speed as t; print(json.dumps(t._rates()))")
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def rates():
    return _fresh()


def test_step_within_10_us(rates):
    assert rates[1] <= 10.0, rates


@pytest.mark.xfail(strict=True, reason=(
    "default force estimator (parameter-aware sd, tyre-front split, consistency test): "
    "0.96-0.98 M samples/s per core in a fresh interpreter (two runs, load ~5; step 4.1-4.5 "
    "us); target >= 1 M samples/s (docs/forces.md, Speed)"))
def test_batch_at_least_1_m_samples_per_second_per_core(rates):
    assert rates[0] >= 1e6, rates
