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
