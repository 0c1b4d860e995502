"""Error frames are counted and the loop goes on; the terminal view draws an engine's state."""

from __future__ import annotations

import io
import threading

import can
import numpy as np
from _live_helpers import LOG, WHEEL_ID, decoder


def test_error_frames_are_counted_and_estimation_goes_on():
    from contactpatch.live.engine import LiveConfig, LiveEngine

    eng = LiveEngine(decoder(), config=LiveConfig(compensate=True))
    frames = list(can.LogReader(str(LOG)))[:60]
    t0 = frames[0].timestamp
    for k, m in enumerate(frames):
        eng.on_frame(m, m.timestamp - t0, 0.0)
        eng.on_frame(can.Message(is_error_frame=True, timestamp=m.timestamp), 0.0, 0.0)
        eng.step(k, 0.0)
    s = eng.summary()
    wheel = sum(m.arbitration_id == WHEEL_ID for m in frames)
    assert s["error_frames"] == 60 and s["frames"]["ESC_WheelSpeeds"] == wheel > 0
    assert eng.last_row["est_vx"] > 20.0        # ~27 m/s at the log's start


def test_live_view_renders_the_engine_state():
    from rich.console import Console

    from contactpatch.cli._live_view import LiveView
    from contactpatch.live.engine import LiveConfig, LiveEngine

    eng = LiveEngine(decoder(), config=LiveConfig(compensate=True))
    frames = list(can.LogReader(str(LOG)))[:40]
    for k, m in enumerate(frames):
        eng.on_frame(m, m.timestamp - frames[0].timestamp, 0.0)
        eng.step(k, 0.0)
    buf = io.StringIO()
    view = LiveView(Console(file=buf, width=100, force_terminal=False), threading.Event())
    view.engine = eng
    Console(file=buf, width=160).print(view._render())
    text = buf.getvalue()
    for needle in ("speed [km/h]", "slip kappa [%]", "Fx [kN]", "friction status",
                   "ESC_WheelSpeeds", "overruns", "lambda* (2 sd)", "mu* (2 sd)", "missing 0"):
        assert needle in text, text
    # no wheel has a peak yet: no fill value dressed as an interval ("0.00+-2.00")
    assert "+-" not in text, text
    # a wheel with a held peak shows its interval, lambda* and mu*
    from contactpatch.cli._live_view import peak_cells

    row = {**eng.last_row, "est_friction_valid_rl": 3, "est_slip_peak_rl": 0.12,
           "est_slip_peak_rl_sd": 0.01, "est_mu_peak_rl": 0.95, "est_mu_peak_rl_sd": 0.02}
    assert peak_cells(row, "est_slip_peak")[2] == "0.120+-0.020"
    assert peak_cells(row, "est_mu_peak") == ["-", "-", "0.950+-0.040", "-"]


def test_phase_lock_moves_the_task_instants_just_after_the_wheel_speed_arrivals():
    """Wheel-speed frames arriving 2.0 ms (+- 0.2 ms) after the task grid: the instants move
    to 2.0 ms + the 90th percentile of the lateness + phase_margin_s."""
    from contactpatch.live.engine import LiveConfig, LiveEngine

    eng = LiveEngine(decoder(), config=LiveConfig(compensate=True, phase_margin_s=3e-4))
    rng = np.random.default_rng(0)
    late = rng.uniform(-2e-4, 2e-4, 100)
    eng._lead_times = list(0.01 * np.arange(100) + 0.002 + late)
    eng._lock_phase()
    want = 0.002 + np.quantile(late, 0.9) + 3e-4
    assert abs(eng.offset - want) < 3e-5 and eng.phase_shifts == 1
    # arrivals spread over the whole period: no dominant phase, nothing moves
    eng._lead_times = list(rng.uniform(0, 1, 200))
    eng._lock_phase()
    assert eng.phase_shifts == 1


def test_an_oserror_from_recv_is_a_live_error_not_a_traceback():
    """An unplugged USB adapter makes some python-can backends raise a plain OSError from
    recv (not a can.CanError): it must stop the run as a LiveError (exit 2)."""
    import pytest

    from contactpatch.live.engine import LiveConfig, LiveEngine, LiveError

    class Unplugged:
        def recv(self, timeout=None):
            raise OSError(19, "No such device")

    for clock in ("wall", "bus"):
        eng = LiveEngine(decoder(), config=LiveConfig(compensate=True, clock=clock))
        with pytest.raises(LiveError, match="bus error.*No such device"):
            eng.run(Unplugged(), duration=0.1)


def test_timeout_factor_must_be_finite_and_at_least_one():
    """nan turned staleness off (every comparison false), 0 or -1 made everything stale."""
    import pytest

    from contactpatch.errors import InputError
    from contactpatch.live.engine import LiveConfig, LiveEngine

    for bad in (float("nan"), float("inf"), 0.0, -1.0, 0.5):
        with pytest.raises(InputError, match="--timeout-factor"):
            LiveEngine(decoder(), config=LiveConfig(timeout_factor=bad))


def test_no_nan_in_any_output_column_before_the_first_frames():
    """Row 0 once held NaN in every input column (no frame yet): inputs without a frame yet
    are 0, the reason column says why."""
    from contactpatch.live.engine import LiveConfig, LiveEngine

    blocks = []
    eng = LiveEngine(decoder(), config=LiveConfig(compensate=True), sink=blocks.append)
    frames = list(can.LogReader(str(LOG)))[:80]
    eng.step(0, 0.0)                # before any frame
    for k, m in enumerate(frames, start=1):
        eng.on_frame(m, m.timestamp - frames[0].timestamp, 0.0)
        eng.step(k, 0.0)
    eng.flush()
    b = blocks[0]
    num = [c for c in eng.names]
    assert all(np.isfinite(np.asarray(b[c], float)).all() for c in num), \
        [c for c in num if not np.isfinite(np.asarray(b[c], float)).all()]
    assert "no frame of" in b["live_reason_speed"][0]
