"""``live --replay`` on the virtual bus against the offline ``estimate`` of the same log.

The bound (docs/live.md, "Live against offline"): the live task step at t holds the last
frame of each message (up to one cycle old: 10 ms for wheel speeds, yaw rate, ax, ay and
steering, 20 ms for brake pressures and drive torques), where the offline table interpolates
linearly between frames on its 200 Hz grid. So the live estimate at t must lie within the
range the offline estimate takes over [t - 25 ms, t] (the longest cycle plus one task step),
widened by 2 % of the channel's largest value for what the hold does to the filters (measured
worst 1.60 %, est_kappa_fr, and 1.59 %, est_fx_rl). Compared from 1 s on (the estimators'
start differs: live starts on the first frames, with the not-yet-received messages missing).

The slips have a tighter, derived bound. Live reports a wheel's slip at the step that first
used its newest frame (held until the next: engine ``_slip_at_frames``); on this log the
wheel-speed, yaw-rate and steering frames share their instants, on the task grid, so at that
step s both paths have the same omega, yaw rate and steer, and kappa = omega R c_s / v_w - 1
(v_w = (v - r y) / cos(steer), the wheel centre's speed) differs only through v_hat and the
radius scale c_s:
``kappa_live(s) - kappa_off(s) = (1 + kappa) ((v_off - v_live) / v + (c_live - c_off) / c)``.
The radius scales stay 1 here (they learn only in steady torque-free running; asserted), so
the live slip at t lies within the offline range over the window, widened by
``(1 + |kappa|) max|v_live - v_off| / min(v_off - |r| t/2)`` over the same window (plus 1e-12 for
rounding). Holding omega against the current v_hat instead (the defect this catches) adds
``a tau / v`` per step: 0.3 % slip (5 % of the largest slip) at 5 m/s^2, 5 ms and 11 m/s.
"""

from __future__ import annotations

import numpy as np
import pytest
from _live_helpers import LOG, live_run, offline, on_offline_grid
from numpy.lib.stride_tricks import sliding_window_view

from contactpatch.vehicle.params import load_vehicle


def live_grid(live, meta, off, off_meta, column):
    """The live column on the offline rows (log time)."""
    return on_offline_grid(live, meta, off, off_meta, column)[1]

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


def test_live_slip_differs_from_offline_only_through_the_speed_estimate(runs):
    live, meta, summary, off, off_meta = runs
    assert summary["radius_scale"] == [1.0] * 4
    _, v_live = on_offline_grid(live, meta, off, off_meta, "est_vx")
    v_off = off["est_vx"].to_numpy()
    dv = np.r_[np.full(WINDOW, np.nan),
               sliding_window_view(np.abs(v_live - v_off), WINDOW + 1).max(axis=1)]
    # the wheel centre's speed (v - r y) / cos(steer): d kappa = (1 + kappa) dv / (v - r y)
    half_track = max(load_vehicle().tf, load_vehicle().tr) / 2.0
    v_w = v_off - np.abs(live_grid(live, meta, off, off_meta, "yaw_rate")) * half_track
    v_min = np.r_[np.full(WINDOW, np.nan), sliding_window_view(v_w, WINDOW + 1).min(axis=1)]
    over = {}
    for w in ("fl", "fr", "rl", "rr"):
        col = f"est_kappa_{w}"
        t, a = on_offline_grid(live, meta, off, off_meta, col)
        o = off[col].to_numpy()
        lo = np.r_[np.full(WINDOW, np.nan), sliding_window_view(o, WINDOW + 1).min(axis=1)]
        hi = np.r_[np.full(WINDOW, np.nan), sliding_window_view(o, WINDOW + 1).max(axis=1)]
        m = (t > 1.0) & (t < t[-1] - 0.05)
        budget = (1.0 + np.abs(a[m])) * dv[m] / v_min[m] + 1e-12
        excess = np.maximum(lo[m] - a[m], a[m] - hi[m])
        over[w] = float((excess - budget).max())
    assert max(over.values()) <= 0.0, over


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


def test_live_friction_family_is_valid_only_with_an_identified_peak(runs):
    """``live_valid_friction`` once was hard-coded true: it must be 1 only on the steps where
    some wheel has a peak, valid (status 2) or held (3)."""
    live = runs[0]
    st = live[[f"est_friction_valid_{w}" for w in ("fl", "fr", "rl", "rr")]].to_numpy()
    has = np.isin(st, (2, 3)).any(axis=1)
    valid = live["live_valid_friction"].to_numpy() == 1
    assert not (valid & ~has).any()
    fresh = live["live_reason_speed"].to_numpy() == ""
    assert (valid == (has & fresh)).all()
    none = ~has & fresh & (live["live_reason_forces"].to_numpy() == "")
    reason = live["live_reason_friction"][none]
    assert none.any() and (reason == "no friction peak identified").all()


@pytest.mark.xfail(strict=True, reason="live friction runs FrictionPeakEstimator on its own "
                   "event samples, not the offline default `oe` pipeline (no streaming face): "
                   "measured, offline oe has no valid or held peak on any wheel of the sample "
                   "log, live claims status 2 on FR, RL, RR (mu* up to 1.97 on RL)")
def test_live_friction_peaks_agree_with_offline_oe_events(runs):
    from _live_helpers import offline_friction

    live = runs[0]
    off = offline_friction()
    for w in ("fl", "fr", "rl", "rr"):
        c = f"est_friction_valid_{w}"
        assert np.isin(live[c], (2, 3)).any() == np.isin(off[c], (2, 3)).any(), w
