"""The issue's real-time targets for `live`, on a wall-clock replay (docs/live.md, "Figures").

Targets (four wheels, all families, 200 Hz task, normal scheduling): latency from frame arrival
to estimate p50 <= 1 ms and p99 <= 5 ms, no task overrun. Not met on this machine (2 cores
shared by several builders' jobs): strict xfails with the measured numbers, so that a run
that meets a target fails loudly and the xfail is removed (p50 excepted: met in some runs
and not others here, its xfail is not strict). The run: `live --replay` of the
production-profile sample log, looped, 10 s of wall clock at speed 1 (1.8 s of CPU).
"""

from __future__ import annotations

import pytest
from _live_helpers import LOG, decoder

pytestmark = pytest.mark.slow

RUN_S = 10.0
"""[s] Wall-clock length of the replay."""


@pytest.fixture(scope="module")
def summary():
    from contactpatch.live.engine import LiveConfig
    from contactpatch.live.session import run_live

    s = run_live(decoder(), "virtual", "test-targets", LiveConfig(compensate=True),
                 duration=RUN_S, replay=LOG, replay_options={"loop": True})
    assert s["steps"] >= 0.99 * RUN_S * 200 and s["latency_s"]["n"] > 3900
    return s


@pytest.mark.xfail(strict=False, reason=(
    "p50 latency target 1 ms met in some runs only, with normal scheduling on this loaded "
    "machine: 2.37 ms over a 10-min replay (load 9-11); three 10 s runs at load 6: 2.79, "
    "0.71, 2.23 ms (the phase lock waits for the 90th percentile of the wheel frames' "
    "lateness, which the load sets); 0.53 ms with --rt-priority 10. Not strict: a strict "
    "xfail would fail the runs that meet it"))
def test_latency_p50_at_most_1_ms(summary):
    assert summary["latency_s"]["p50"] <= 1e-3, summary["latency_s"]


@pytest.mark.xfail(strict=True, reason=(
    "p99 latency target 5 ms not met: measured 20.3 ms over a 10-min replay (9.99 ms with "
    "--rt-priority 10); three 10 s runs at load 6: 10.3, 5.97, 8.29 ms"))
def test_latency_p99_at_most_5_ms(summary):
    assert summary["latency_s"]["p99"] <= 5e-3, summary["latency_s"]


@pytest.mark.xfail(strict=True, reason=(
    "no-overrun target not met: 8104 of 120 001 steps over a 10-min replay (2057 with "
    "--rt-priority 10); 89, 5, 14 of 2001 in three 10 s runs; some are the force estimator's "
    "one-time wheel-filter choice at 0.5 s (scipy expm, 20-50 ms)"))
def test_no_task_overrun(summary):
    assert summary["overruns"] == 0, summary["overruns"]
