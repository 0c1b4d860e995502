"""The evaluate table's baselines (studies/forces.py: fixed forgetting, LS, KF) run with the
compensations the file's own estimate had: on a production log the ESC's attitude
compensation and learnt offsets, else none (an unfair comparison otherwise)."""

from __future__ import annotations

import pandas as pd
import pytest

from contactpatch.studies import forces as study
from contactpatch.vehicle.params import load_vehicle


@pytest.mark.parametrize("noise, want", [("production", True), ("paper", False)])
def test_baselines_get_the_logs_compensations(monkeypatch, bench_run, noise, want):
    r = bench_run("brake-lane-change", noise=noise, seed=0)
    seen = []
    real = study.estimate_forces

    def spy(df, vehicle, cfg=None, **kw):
        seen.append((cfg.method, cfg.compensate_attitude, cfg.learn_offsets))
        return real(df, vehicle, cfg, **kw)

    monkeypatch.setattr(study, "estimate_forces", spy)
    meta = {**r.meta, "estimate": {"vehicle_believed": load_vehicle().to_dict()}}
    out, note = study.baseline_metrics(pd.DataFrame(r.table), meta)
    assert set(out) == {f"fixed {study.BASELINE_FACTOR:g}", "LS", "KF"}, note
    assert sorted(seen) == sorted([("fixed", want, want), ("ls", want, want),
                                   ("kf", want, want)]), seen
