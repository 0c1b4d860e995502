"""The live frame decoder against the offline vectorised decoder, and the kill-safe Parquet
writer's footer codec."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from _live_helpers import LOG, MAP, decoder


def test_live_decoder_equals_the_offline_decoder_on_every_frame():
    """Every frame of the sample log decoded one by one equals the offline path (vectorised
    bit cutting of contactpatch.io.can_reader, then the loader's scale/offset/unit factor)."""
    import can

    from contactpatch.io import can_frames, can_reader
    from contactpatch.io.channel_map import conversion, load_channel_map

    cmap = load_channel_map(MAP)
    db, _ = can_reader.load_dbc(cmap.dbc_paths(LOG))
    frames = can_frames.read_log_frames(LOG)
    requests = [(c, s.source, s.message) for c, s in cmap.channels.items()]
    offline = can_reader.decode_channels(db, frames, requests, cmap.can, LOG)
    dec = decoder()
    got: dict[str, list] = {c: [] for c in dec.columns}
    for m in can.LogReader(str(LOG)):
        for col, v in dec.decode(m.arbitration_id, m.is_extended_id, m.data)[1]:
            got[col].append(v)
    for col, ch in offline.items():
        spec = cmap.channels[col]
        factor, _ = conversion(col, spec.unit or ch.unit, cmap)
        want = (ch.values * spec.scale + spec.offset) * factor
        np.testing.assert_allclose(got[col], want, rtol=1e-12, atol=1e-12, err_msg=col)
    ratio = cmap.vehicle.steering_ratio
    np.testing.assert_allclose(got["steer_angle"], np.asarray(got["steering_wheel_angle"])
                               / ratio, rtol=1e-12)


def test_motorola_signed_and_multiplexed_signals_match_cantools():
    import cantools

    from contactpatch.io.channel_map import ChannelMap
    from contactpatch.live.decode import LiveDecoder

    dbc = """VERSION ""
BS_:
BU_: A
BO_ 256 M: 8 A
 SG_ Mux M : 0|2@1+ (1,0) [0|3] "" A
 SG_ YawA m0 : 15|16@0- (0.01,0) [-300|300] "deg/s" A
 SG_ AxB m1 : 15|12@0- (0.01,-1) [-20|20] "m/s^2" A
 SG_ Fl : 32|32@1- (1,0) [0|1] "" A
"""
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "m.dbc"
        p.write_text(dbc)
        cmap = ChannelMap.model_validate({"can": {"dbc": [str(p)]}, "channels": {
            "yaw_rate": {"source": "M.YawA", "unit": "deg/s"},
            "ax": {"source": "M.AxB", "unit": "m/s^2", "scale": 2.0, "offset": 0.5}}})
        dec = LiveDecoder([p], cmap)
        db = cantools.database.load_file(str(p))
    rng = np.random.default_rng(1)
    for _ in range(300):
        data = bytes(rng.integers(0, 256, 8, dtype=np.uint8))
        got = dict(dec.decode(256, False, data)[1])
        if data[0] & 3 > 1:         # a multiplexer value the DBC does not define
            assert got == {}
            continue
        ref = db.decode_message(256, data, decode_choices=False)
        if ref["Mux"] == 0:
            assert set(got) == {"yaw_rate"}
            np.testing.assert_allclose(got["yaw_rate"], np.deg2rad(ref["YawA"]), rtol=1e-12)
        elif ref["Mux"] == 1:
            assert set(got) == {"ax"}
            np.testing.assert_allclose(got["ax"], ref["AxB"] * 2.0 + 0.5, rtol=1e-12)


def test_writer_footer_is_valid_after_every_block_and_takes_the_final_metadata(tmp_path):
    from contactpatch.io.table import read_table
    from contactpatch.live import writer as w

    path = tmp_path / "blocks.parquet"
    lw = w.LiveParquetWriter(path, {"first": 1})
    rng = np.random.default_rng(0)
    for k in range(20):     # more than 15 row groups: the long form of a Thrift list header
        lw.write({"t": k + np.arange(200) / 200.0, "x": rng.standard_normal(200),
                  "flag": (np.arange(200) % 2).astype(np.int8),
                  "reason": ["" if i % 3 else "stale M (0.031 s > 0.030 s)" for i in range(200)]})
        f = pq.ParquetFile(path)
        assert f.metadata.num_row_groups == k + 1 and f.metadata.num_rows == 200 * (k + 1)
    lw.close({"first": 2, "summary": {"steps": 4000}})
    df, meta = read_table(path)
    assert meta["first"] == 2 and meta["summary"] == {"steps": 4000}
    assert len(df) == 4000 and (np.diff(df["t"]) > 0).all() and df["flag"].dtype == np.int8
    marked = (np.arange(4000) % 200) % 3 == 0
    assert (df["reason"][marked] == "stale M (0.031 s > 0.030 s)").all()
    assert (df["reason"][~marked] == "").all()
    # the codec round-trips a footer pyarrow wrote, byte for byte
    buf = io.BytesIO()
    pq.write_table(pa.table({"a": [1.0, 2.0], "s": ["x", "y"]}), buf)
    raw = buf.getvalue()
    n = int.from_bytes(raw[-8:-4], "little")
    fields, end = w._read_struct(raw, len(raw) - 8 - n)
    out = bytearray()
    w._write_struct(out, fields)
    assert end == len(raw) - 8 and bytes(out) == raw[len(raw) - 8 - n:len(raw) - 8]


def test_output_is_a_valid_table_before_the_first_second(tmp_path):
    """The engine's empty block makes the file readable (its columns, no rows) from the
    start: a kill in the first second leaves a table, not a 4-byte 'PAR1'."""
    from contactpatch.io.table import read_table
    from contactpatch.live.engine import LiveConfig, LiveEngine
    from contactpatch.live.writer import LiveParquetWriter

    eng = LiveEngine(decoder(), config=LiveConfig(compensate=True))
    path = tmp_path / "early.parquet"
    lw = LiveParquetWriter(path, {"live": {}})
    lw.write(eng.empty_block())
    df, _ = read_table(path)
    assert len(df) == 0 and len(df.columns) == len(eng.names) + len(eng.what)
    eng.sink = lw.write
    for k in range(250):
        eng.step(k, 0.0)
    f = pq.ParquetFile(path)
    assert f.metadata.num_row_groups == 1 and f.metadata.num_rows == 200
    lw.close()
    df, _ = read_table(path)
    assert df["live_reason_speed"].str.startswith("no frame of ESC_WheelSpeeds").all()


def test_interface_that_does_not_open_leaves_an_earlier_output_alone(tmp_path):
    from contactpatch.live.engine import LiveConfig
    from contactpatch.live.loop import LiveError
    from contactpatch.live.session import run_live

    out = tmp_path / "earlier.parquet"
    out.write_bytes(b"an earlier run")
    with pytest.raises(LiveError, match="cannot open CAN interface"):
        run_live(decoder(), "no_such_iface", "can0", LiveConfig(), out=out, duration=1.0)
    assert out.read_bytes() == b"an earlier run"


def test_writer_rolls_to_part_files_so_the_footer_rewrite_stays_bounded(tmp_path):
    """The footer rewritten after each block lists every row group of its file: in one file
    it grew with the run (~6 kB a block, n^2 bytes written in all). After ``roll_groups``
    groups the output continues in ``<stem>.001.parquet``, ...: each part is complete and
    readable, the footer stays bounded, and the parts together hold every row in order."""
    from contactpatch.io.table import read_table
    from contactpatch.live import writer as w

    path = tmp_path / "run.parquet"
    lw = w.LiveParquetWriter(path, {"live": {"x": 1}}, roll_groups=3)
    sizes = []
    for k in range(8):
        lw.write({"t": k + np.arange(200) / 200.0, "x": np.full(200, float(k))})
        raw = lw.path.read_bytes()
        sizes.append(int.from_bytes(raw[-8:-4], "little"))
        assert pq.ParquetFile(lw.path).metadata.num_rows == 200 * (k % 3 + 1)
    lw.close({"live": {"summary": {"steps": 1600}}})
    parts = [w.part_path(path, i) for i in range(3)]
    assert lw.parts == parts and parts[2].name == "run.002.parquet"
    assert [pq.ParquetFile(p).metadata.num_row_groups for p in parts] == [3, 3, 2]
    assert max(sizes) == max(sizes[:3])     # bounded by a full part's footer
    t = np.concatenate([read_table(p)[0]["t"].to_numpy() for p in parts])
    np.testing.assert_array_equal(t, np.concatenate([k + np.arange(200) / 200.0
                                                     for k in range(8)]))
    meta = read_table(parts[-1])[1]
    assert meta["live"]["summary"] == {"steps": 1600}
    assert meta["live"]["parts"] == [p.name for p in parts]


def test_the_final_name_is_never_a_partial_file(tmp_path):
    """The file is built under a temporary name and renamed once it holds a footer: until
    then an earlier output keeps its name and content; a writer closed before any block
    leaves no file; a device is refused rather than replaced."""
    from contactpatch.errors import InputError
    from contactpatch.live.writer import LiveParquetWriter

    path = tmp_path / "keep.parquet"
    path.write_bytes(b"earlier")
    lw = LiveParquetWriter(path, {"live": {}})
    assert path.read_bytes() == b"earlier"          # the 4-byte 'PAR1' is elsewhere
    lw.write({"t": np.zeros(0)})
    assert pq.ParquetFile(path).metadata.num_rows == 0
    lw.close()
    assert [p.name for p in tmp_path.iterdir()] == ["keep.parquet"]
    other = tmp_path / "never.parquet"
    LiveParquetWriter(other, {}).close()
    assert list(tmp_path.iterdir()) == [path]
    with pytest.raises(InputError, match="not a regular file"):
        LiveParquetWriter(Path("/dev/null"), {})


def test_a_write_failing_mid_run_stops_it_naming_the_file_with_the_summary(tmp_path,
                                                                          monkeypatch):
    """A full disk in the background writer (OSError 28 on the second block): the run
    stops at the next block with an InputError naming the file (exit 2), not a traceback
    at the end, and the summary so far goes with it."""
    from _live_helpers import LOG

    from contactpatch.errors import InputError
    from contactpatch.live import writer as w
    from contactpatch.live.engine import LiveConfig
    from contactpatch.live.session import run_live

    real, calls = w.LiveParquetWriter.write, []

    def failing(self, block):
        calls.append(1)
        if len(calls) >= 3:         # the empty block, one second, then the disk is full
            raise OSError(28, "No space left on device")
        return real(self, block)
    monkeypatch.setattr(w.LiveParquetWriter, "write", failing)
    out = tmp_path / "full.parquet"
    with pytest.raises(InputError, match="No space left") as info:
        run_live(decoder(), "virtual", "test-full", LiveConfig(speed=10.0, clock="bus"),
                 out=out, replay=LOG)
    assert str(out) in str(info.value)
    assert 400 <= info.value.summary["steps"] < 1001     # stopped early, at a block
    assert pq.ParquetFile(out).metadata.num_rows == 200  # what was written stays readable
