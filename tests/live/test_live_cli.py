"""``contactpatch live`` and ``replay`` at the command line: clear messages and exit 2 for a
DBC that does not match the traffic and for an interface that does not open; the exit
summary; the Parquet file readable while written and after ``kill -9``."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
from _live_helpers import LOG, MAP, ROOT

from _cli import run_cli


def test_unmatched_dbc_stops_with_exit_2_and_names_the_messages(tmp_path):
    dbc = (ROOT / "examples" / "can" / "contactpatch_esc.dbc").read_text()
    other = tmp_path / "other.dbc"
    # every message id moved by 100 (0x1A0 -> 0x204 ...): nothing on the bus matches
    other.write_text(re.sub(r"BO_ (\d+)", lambda m: f"BO_ {int(m.group(1)) + 100}", dbc))
    code, out, err = run_cli(["live", "--dbc", other, "--channel-map", MAP, "--replay", LOG,
                              "--interface", "virtual", "--channel", "unmatched",
                              "--speed", "4", "--no-view"])
    assert code == 2, (out, err)
    assert "no frame of the mapped messages" in err and "ESC_WheelSpeeds (0x204)" in err
    assert "frames seen: 0x1A0" in err and "does the DBC match the bus" in err
    assert "Traceback" not in out + err


def test_interface_that_does_not_open_is_exit_2_without_traceback(tmp_path):
    code, out, err = run_cli(["live", "--channel-map", MAP, "--interface", "no_such_iface",
                              "--channel", "can0", "--duration", "1", "--no-view"])
    assert code == 2 and "cannot open CAN interface 'no_such_iface'" in err, (out, err)
    assert "Traceback" not in out + err


def test_live_replay_prints_the_exit_summary(tmp_path):
    out_file = tmp_path / "live.parquet"
    code, out, err = run_cli(["live", "--channel-map", MAP, "--replay", LOG, "--interface",
                              "virtual", "--channel", "summary", "--speed", "10", "--clock",
                              "bus", "--duration", "2", "--out", out_file, "--no-view"])
    assert code == 0, (out, err)
    assert "401 task steps at 200 Hz" in out and "latency frame arrival -> estimate" in out
    assert "ESC_WheelSpeeds: 201 frames" in out      # 0.00 s to 2.00 s
    assert pq.ParquetFile(out_file).metadata.num_row_groups == 3      # 200 + 200 + 1 rows


def test_parquet_readable_while_written_and_after_kill_9(tmp_path):
    out_file = tmp_path / "killed.parquet"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen(
        [sys.executable, "-c", "from contactpatch.cli import main; main()", "live",
         "--channel-map", str(MAP), "--replay", str(LOG), "--interface", "virtual",
         "--channel", "kill", "--out", str(out_file), "--no-view"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    reads = 0
    try:
        deadline = time.monotonic() + 90
        groups = 0
        while groups < 3 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
            if out_file.exists():       # no size guard: never a partial file
                groups = pq.ParquetFile(out_file).metadata.num_row_groups   # never fails
                reads += 1
        assert groups >= 3, proc.stderr.read() if proc.poll() is not None else "too slow"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    table = pq.read_table(out_file).to_pandas()
    n = pq.ParquetFile(out_file).metadata.num_row_groups
    assert n >= 3 and len(table) == 200 * n and reads > 0
    assert (table["t"].diff().dropna() > 0).all() and "est_vx" in table


def test_replay_command_plays_a_log_onto_a_virtual_bus():
    code, out, err = run_cli(["replay", LOG, "--interface", "virtual", "--channel", "rp",
                              "--speed", "20"])
    assert code == 0, (out, err)
    assert "replayed 2005 frames" in out


def test_live_command_announces_its_kernel_compile():
    """`live` compiles the speed, force and friction-peak kernels on a cold cache: the
    command must be in COMMAND_MODULES, or it starts silent for minutes (cli/_compile.py)."""
    from contactpatch.cli._compile import COMMAND_MODULES, command_of

    assert command_of(["live", "--replay", "x.asc"]) == "live"
    mods = set(COMMAND_MODULES["live"])
    assert {"estimators/_speed_kernels.py", "estimators/_forces_kernels.py",
            "estimators/_peak_kernels.py"} <= mods


def test_replay_of_an_mdf_file_of_signals_says_why_it_has_no_frames():
    code, out, err = run_cli(["replay", ROOT / "examples" / "logs" / "esc_brake_lane_change.mf4",
                              "--interface", "virtual", "--channel", "mdf"])
    assert code == 2 and "decoded signals" in err and "CAN_DataFrame" in err, (out, err)
    assert "Traceback" not in out + err


def test_ctrl_c_ends_live_with_exit_0_the_summary_and_a_closed_file(tmp_path):
    """SIGINT (Ctrl-C) mid-run: exit 0, the summary printed (interrupted), the file closed
    with the run's summary in its metadata."""
    from contactpatch.io.table import read_table

    out_file = tmp_path / "int.parquet"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen(
        [sys.executable, "-c", "from contactpatch.cli import main; main()", "live",
         "--channel-map", str(MAP), "--replay", str(LOG), "--interface", "virtual",
         "--channel", "sigint", "--out", str(out_file), "--no-view"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
            if out_file.exists() and pq.ParquetFile(out_file).metadata.num_row_groups >= 1:
                break
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, (out, err)
    assert "interrupted" in out and "Traceback" not in out + err
    df, meta = read_table(out_file)
    s = meta["live"]["summary"]
    assert s["interrupted"] is True and s["steps"] == len(df) >= 200


def test_replay_checks_its_speed_before_opening_the_bus():
    code, out, err = run_cli(["replay", LOG, "--interface", "no_such_iface", "--channel", "x",
                              "--speed", "0"])
    assert code == 2 and "--speed must be a positive" in err, (out, err)
    assert "cannot open CAN interface" not in err and "Traceback" not in out + err
