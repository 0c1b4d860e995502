"""``live --replay`` on the virtual bus against the offline ``estimate`` of the same log.

The bound (docs/live.md, "Live against offline"): the live task step at t holds the last
frame of each message (up to one cycle old: 10 ms for wheel speeds, yaw rate, ax, ay and
steering, 20 ms for brake pressures and drive torques), where the offline table interpolates
linearly between frames on its 200 Hz grid. So the live estimate at t must lie within the
range the offline estimate takes over [t - 25 ms, t] (the longest cycle plus one task step),
widened by 2 % of the channel's largest value for what the hold does to the filters (measured
worst 1.6 %, on est_fx_rl). Compared from 1 s on (the estimators' start differs: live starts on
the first frames, with the not-yet-received messages missing).
"""

from __future__ import annotations

import numpy as np
import pytest
from _live_helpers import LOG, live_run, offline, on_offline_grid
from numpy.lib.stride_tricks import sliding_window_view

WINDOW = 5          # steps of 5 ms: 25 ms
TOL = 0.02          # of the channel's largest |value|
COLUMNS = ["est_vx", *(f"est_kappa_{w}" for w in ("fl", "fr", "rl", "rr")),
           *(f"est_fx_{w}" for w in ("fl", "fr", "rl", "rr")), "est_fy_front", "est_fy_rear",
           *(f"est_fz_{w}" for w in ("fl", "fr"))]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    assert LOG.is_file(), "examples/make_production_can_log.py makes the sample log"
    live, meta, summary = live_run(tmp_path_factory.mktemp("live"), "vs-offline")
    off, off_meta = offline()
    return live, meta, summary, off, off_meta


def test_live_replay_matches_offline_estimate_within_the_sampling_bound(runs):
    live, meta, summary, off, off_meta = runs
    assert summary["frames"]["ESC_WheelSpeeds"] == 501 and not summary["stale_events"]
    worst = {}
    for col in COLUMNS:
        t, a = on_offline_grid(live, meta, off, off_meta, col)
        o = off[col].to_numpy()
        lo = np.r_[np.full(WINDOW, np.nan), sliding_window_view(o, WINDOW + 1).min(axis=1)]
        hi = np.r_[np.full(WINDOW, np.nan), sliding_window_view(o, WINDOW + 1).max(axis=1)]
        m = (t > 1.0) & (t < t[-1] - 0.05)
        scale = np.abs(o[m]).max()
        excess = np.maximum(lo[m] - a[m], a[m] - hi[m]).max() / scale
        worst[col] = round(100 * float(excess), 3)
    assert max(worst.values()) <= 100 * TOL, worst
    # the hold is not a free pass: the speed agrees to 0.1 % of its largest value
    assert worst["est_vx"] <= 0.1, worst


def test_live_output_never_nan_and_flags_are_codes(runs):
    live = runs[0]
    est = [c for c in live.columns if c.startswith("est_")]
    assert np.isfinite(live[est].to_numpy(float)).all()
    for w in ("fl", "fr", "rl", "rr"):
        assert set(np.unique(live[f"est_friction_valid_{w}"])) <= {0, 1, 2, 3, 4, 5}
    assert np.all(np.diff(live["t"]) > 0)


def test_live_metadata_carries_latency_and_summary(runs):
    live, meta = runs[0], runs[1]
    s = meta["live"]["summary"]
    assert s["latency_s"]["n"] == 2005 and 0 < s["latency_s"]["p50"] <= s["latency_s"]["p99"]
    assert s["steps"] == len(live) and meta["sample_rate_hz"] == 200.0
    assert meta["live"]["replay"]["sha256"] and meta["live"]["dbc"][0]["sha256"]
