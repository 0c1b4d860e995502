"""Generate ``examples/logs/esc_brake_lane_change_production.asc``: the production-profile CAN log.

The same bench run as :mod:`make_sample_logs` (``brake-lane-change``, the sedan, Magic Formula
tyre) with the bench's production sensor profile (``noise="production"``: the ESC task rate
of 200 Hz, its quantisation, offsets, delays and the ESC's brake-torque estimate;
docs/sensors.md), written through the CAN writer of :mod:`make_sample_logs` (its
``write_can``: each message of ``examples/can/contactpatch_esc.dbc`` at its cycle time, scaled
and quantised as the DBC says). That writer samples a 1 kHz table, so the 200 Hz production
channels are held (previous value, as an ECU's transmit buffer holds them) onto a 1 kHz grid
first. A production ESC logs no reference speed (the profile's ``[log] vx_ref`` is false), so
the log has no ``ESC_VehicleSpeed`` frames. Decode it with
``examples/channel_maps/contactpatch_esc_production_can.toml`` (the ESC map without
``vx_ref``); it is the log that ``contactpatch live --replay`` is tested on (docs/live.md)::

    python examples/make_production_can_log.py [--seed 0]
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

import make_sample_logs as sample
import numpy as np
import pandas as pd

STEM = "esc_brake_lane_change_production"


def held_1khz(table: pd.DataFrame) -> pd.DataFrame:
    """The production table (200 Hz) held sample-and-hold onto a 1 kHz grid from t = 0."""
    t = table["t"].to_numpy(float)
    grid = np.arange(0.0, t[-1] + 1e-9, 1e-3)
    idx = np.clip(np.searchsorted(t, grid + 1e-9, side="right") - 1, 0, len(t) - 1)
    cols = {"t": grid}
    for c in table.columns:
        if c != "t" and pd.api.types.is_numeric_dtype(table[c].dtype):
            cols[c] = table[c].to_numpy(float)[idx]
    return pd.DataFrame(cols)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=sample.OUT)
    args = ap.parse_args()
    table, radius = sample.bench_log("production", args.seed)
    # the writer's messages without the reference speed the production ESC does not log
    sample.MESSAGES = {k: v for k, v in sample.MESSAGES.items() if k != "ESC_VehicleSpeed"}
    with tempfile.TemporaryDirectory() as tmp:
        paths = sample.write_can(held_1khz(table), radius, Path(tmp))
        asc = next(p for p in paths if p.suffix == ".asc")
        dest = args.out / f"{STEM}.asc"
        shutil.copyfile(asc, dest)
    print(f"wrote {dest} ({dest.stat().st_size / 1024:.0f} KiB), from a "
          f"{table['t'].iloc[-1]:.2f} s production-profile run (seed {args.seed})")


if __name__ == "__main__":
    main()
