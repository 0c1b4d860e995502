"""Shared inputs of the live tests: the production-profile sample log, its map, and runs."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
LOG = ROOT / "examples" / "logs" / "esc_brake_lane_change_production.asc"
MAP = ROOT / "examples" / "channel_maps" / "contactpatch_esc_production_can.toml"
WHEEL_ID = 0x1A0
"""ESC_WheelSpeeds in examples/can/contactpatch_esc.dbc."""


@cache
def decoder():
    from contactpatch.live.decode import LiveDecoder

    return LiveDecoder(None, MAP)


def live_run(tmp: Path, name: str, speed: float = 10.0, clock: str = "bus", **replay_options):
    """(table, metadata, summary) of ``live --replay LOG`` on the virtual bus."""
    from contactpatch.io.table import read_table
    from contactpatch.live.engine import LiveConfig
    from contactpatch.live.session import run_live

    out = tmp / f"{name}.parquet"
    summary = run_live(decoder(), "virtual", f"test-{name}", LiveConfig(
        speed=speed, compensate=True, clock=clock), out=out, replay=LOG,
        replay_options=replay_options or None)
    df, meta = read_table(out)
    return df, meta, summary


@cache
def offline():
    """The offline ``estimate`` of the same log at the task rate (200 Hz), as the CLI runs it."""
    from contactpatch.io.loaders import load_log
    from contactpatch.runner import EstimateOptions, run_estimators
    from contactpatch.vehicle.params import load_vehicle

    df, meta = load_log(LOG, MAP, rate_hz=200.0)
    est = run_estimators(df, meta, ["forces", "speed"], EstimateOptions(
        vehicle=load_vehicle(), compensate=True))
    return est, meta


def on_offline_grid(live, live_meta, off, off_meta, column: str) -> tuple[np.ndarray, np.ndarray]:
    """(log time [s], live values interpolated there) on the offline table's rows."""
    t_live = live["t"].to_numpy() + live_meta["live"]["replay"]["t0_log_s"]
    t_off = off["t"].to_numpy() + off_meta["source"]["t0_s"]
    return t_off, np.interp(t_off, t_live, live[column].to_numpy())


@cache
def offline_friction():
    """The offline ``estimate --what friction`` of the log (its default method, ``oe``)."""
    from contactpatch.io.loaders import load_log
    from contactpatch.runner import EstimateOptions, run_estimators
    from contactpatch.vehicle.params import load_vehicle

    df, meta = load_log(LOG, MAP, rate_hz=200.0)
    return run_estimators(df, meta, ["forces", "speed", "friction"], EstimateOptions(
        vehicle=load_vehicle(), compensate=True))
