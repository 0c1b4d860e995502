"""``contactpatch replay`` and ``contactpatch live`` as two processes on a SocketCAN ``vcan``
interface (the kernel's virtual CAN: no network traffic). Skipped where the machine has none."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from _live_helpers import LOG, MAP

VCAN = os.environ.get("CONTACTPATCH_VCAN", "vcan0")


def _has_vcan() -> bool:
    return sys.platform.startswith("linux") and Path(f"/sys/class/net/{VCAN}").exists()


@pytest.mark.skipif(not _has_vcan(), reason=f"no SocketCAN interface {VCAN} on this machine "
                    "(create one: `ip link add dev vcan0 type vcan && ip link set up vcan0`)")
def test_replay_and_live_as_two_processes_on_vcan(tmp_path):
    out_file = tmp_path / "vcan.parquet"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    cli = [sys.executable, "-c", "from contactpatch.cli import main; main()"]
    live = subprocess.Popen([*cli, "live", "--channel-map", str(MAP), "--interface",
                             "socketcan", "--channel", VCAN, "--duration", "8", "--out",
                             str(out_file), "--no-view"], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    rp = subprocess.Popen([*cli, "replay", str(LOG), "--interface", "socketcan", "--channel",
                           VCAN, "--loop"], env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True)
    try:
        out, err = live.communicate(timeout=120)
    finally:
        rp.kill()
        rp.wait()
    assert live.returncode == 0, err
    assert "ESC_WheelSpeeds:" in out and "wrote" in out
    import pyarrow.parquet as pq

    table = pq.read_table(out_file).to_pandas()
    assert (table["live_valid_speed"] == 1).mean() > 0.5
