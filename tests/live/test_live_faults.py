"""Frame loss and jitter injected in the replay: estimates flagged, with the reason, and
recovered (docs/live.md, "Timeouts")."""

from __future__ import annotations

import numpy as np
from _live_helpers import WHEEL_ID, live_run

GAP = (2.0, 2.3)    # [s] of log time: no wheel-speed frame


def test_wheel_speed_loss_is_flagged_with_the_reason_and_recovers(tmp_path):
    live, _, summary = live_run(tmp_path, "loss", drop=[(WHEEL_ID, *GAP)])
    t = live["t"].to_numpy()
    bad = live["live_valid_speed"].to_numpy() == 0
    # the last frame before the gap is at 1.99 s; stale after 3 cycles (30 ms)
    inside = (t > 1.99 + 0.030 + 0.006) & (t < GAP[1])
    assert bad[inside].all()
    assert live["live_reason_speed"][inside].str.contains("stale ESC_WheelSpeeds").all()
    assert (live["live_valid_forces"].to_numpy()[inside] == 0).all()
    assert (live["est_speed_valid"].to_numpy()[inside] == 0).all()   # the estimator holds
    # recovered at the first frame after the gap, and valid from there to the end
    after = t >= GAP[1] + 0.005
    assert not bad[after].any()
    assert not bad[(t > 1.0) & (t < 1.99 + 0.030)].any()
    assert summary["stale_events"] == {"ESC_WheelSpeeds": 1}
    # the view's and summary's count of missing frames: the holes in the sequence
    assert summary["missing_frames"]["ESC_WheelSpeeds"] == summary["replay"]["dropped"] == 30
    assert sum(summary["missing_frames"].values()) == 30
    assert np.isfinite(live["est_vx"]).all()


def test_jitter_within_the_timeout_is_not_flagged(tmp_path):
    # every frame up to 8 ms late: ages stay below the 30 ms timeout of the 10 ms messages
    live, _, summary = live_run(tmp_path, "jitter", jitter_s=0.008, seed=3)
    t = live["t"].to_numpy()
    assert (live["live_valid_speed"].to_numpy()[t > 0.1] == 1).all()
    assert not summary["stale_events"]


def test_a_run_leaves_the_interpreter_as_it_found_it(tmp_path):
    """run_live freezes the collector and shortens the switch interval for the run only: a
    program that calls it (or a test session) must get both back."""
    import gc
    import sys

    from _live_helpers import LOG, decoder

    from contactpatch.live.engine import LiveConfig
    from contactpatch.live.session import run_live

    before = (gc.get_freeze_count(), sys.getswitchinterval())
    s = run_live(decoder(), "virtual", "test-restore", LiveConfig(speed=20.0, clock="bus"),
                 duration=0.5, replay=LOG)
    assert s["steps"] == 101
    assert (gc.get_freeze_count(), sys.getswitchinterval()) == before


def test_a_looped_replay_never_repeats_an_instant():
    """Each lap of ``--loop`` starts one usual step after the previous lap's last instant:
    the wheel-speed frames stay 10 ms apart across the seam (the sample log's frames share
    their instants, which once made the lap period the span alone)."""
    import can
    from _live_helpers import LOG, WHEEL_ID

    from contactpatch.live.replay import Replayer, read_frames

    frames = read_frames(LOG)
    rx = can.Bus(interface="virtual", channel="test-loop", preserve_timestamps=True)
    tx = can.Bus(interface="virtual", channel="test-loop", preserve_timestamps=True)
    player = Replayer(tx, frames, speed=50.0, loop=True)
    player.start()
    got = []
    while len(got) < 700:       # 1.4 laps of 501 wheel-speed frames
        m = rx.recv(timeout=2.0)
        assert m is not None
        if m.arbitration_id == WHEEL_ID:
            got.append(m.timestamp)
    player.stop()
    player.join(timeout=2.0)
    rx.shutdown()
    tx.shutdown()
    np.testing.assert_allclose(np.diff(got), 0.01, atol=1e-6)


def test_after_a_whole_bus_silence_no_estimate_comes_back_valid_and_wrong(tmp_path):
    """Every message lost for 1 s (2-3 s) while the car brakes (it brakes from 1.1 s to the
    log's end, all wheels slipping 3-6 %): the held speed is 4.5 m/s out of date and the
    wheels cannot tell the true speed, so the speed, slip and friction must stay not valid
    (the old code flagged them valid from 3.02 s with est_vx 2.3 % of its largest value from
    offline, est_kappa_fl 45 %); the forces, whose wheel dynamics re-acquire at once, are
    valid again within 1 s, and wherever valid after the silence back within their pre-fault
    band against the offline estimate."""
    from _live_helpers import offline, on_offline_grid

    live, meta, summary = live_run(tmp_path, "silence", drop=[(None, 2.0, 3.0)])
    off, off_meta = offline()
    t = live["t"].to_numpy() + meta["live"]["replay"]["t0_log_s"]
    after = t >= 3.0
    for f in ("speed", "friction"):
        assert (live[f"live_valid_{f}"].to_numpy()[after] == 0).all(), f
    assert live["live_reason_speed"][t > 3.3].str.contains("not observable").all()
    ok = live["live_valid_forces"].to_numpy() == 1
    assert ok[after & (t <= 3.0 + 0.3)].any() and ok[t > 3.3].all()
    for col in ("est_fx_fl", "est_fx_fr", "est_fx_rl", "est_fx_rr", "est_fy_front",
                "est_fy_rear"):
        tg, a = on_offline_grid(live, meta, off, off_meta, col)
        o = off[col].to_numpy()
        ok_g = np.interp(tg, t, ok.astype(float)) == 1.0
        err = np.abs(a - o)
        pre = err[(tg > 1.0) & (tg < 2.0)].max()
        post = ok_g & (tg >= 3.0) & (tg < tg[-1] - 0.05)
        assert post.sum() > 300 and err[post].max() <= pre, (col, err[post].max(), pre)
    # the reason the speed must not come back: its error after the silence (not a free pass)
    tg, v = on_offline_grid(live, meta, off, off_meta, "est_vx")
    e = np.abs(v - off["est_vx"].to_numpy())
    assert e[tg > 3.2].min() > 10 * e[(tg > 1.0) & (tg < 2.0)].max()


def test_after_a_silence_in_free_rolling_the_speed_is_valid_again_and_right(tmp_path):
    """Every message lost 0.3-0.6 s, before the braking (from 1.1 s): the speed stays not
    valid until the wheels have rolled free for SETTLE_S after the frames return, is valid
    again within 1 s of the silence's end, and then agrees with offline within the band it
    had before the silence (the estimator keeps its calibration: a restarted one was 0.46 m/s
    off in the braking that followed)."""
    from _live_helpers import offline, on_offline_grid

    from contactpatch.live.engine import SETTLE_S

    live, meta, summary = live_run(tmp_path, "free", drop=[(None, 0.3, 0.6)])
    off, off_meta = offline()
    t = live["t"].to_numpy() + meta["live"]["replay"]["t0_log_s"]
    v = live["live_valid_speed"].to_numpy() == 1
    assert not v[(t >= 0.3 + 0.03) & (t < 0.6 + SETTLE_S)].any()
    back = t[(t > 0.6) & v][0]
    assert back <= 0.6 + 1.0 and v[t >= back].all() and summary["speed_reacquired"] == 1
    tg, a = on_offline_grid(live, meta, off, off_meta, "est_vx")
    err = np.abs(a - off["est_vx"].to_numpy())
    pre = err[(tg > 0.1) & (tg < 0.3)].max()
    assert err[(tg >= back) & (tg < tg[-1] - 0.05)].max() <= pre, pre
