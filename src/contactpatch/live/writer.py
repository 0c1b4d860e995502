"""A Parquet file that is complete after every row group: what a kill leaves is readable.

Each block (a second of task steps) is encoded by pyarrow as a one-row-group Parquet file in
memory; its row group's bytes are placed in the output after the earlier ones and the file's
footer (Thrift ``FileMetaData``: schema, row groups with their byte offsets, key-value
metadata) is written again after it, listing every row group so far. Row group and footer go
to the file in one ``pwrite`` at the end of the row-group data (over the previous footer), so
the file ends with a valid footer before and after each block: a ``kill -9`` loses at most the
block being encoded (one second). The footer's Thrift compact encoding is read and written by
the small codec below (:func:`_read_struct`, :func:`_write_struct`); only byte offsets are
changed (shifted by where the row group now lies) and the row-group list is extended. At
:meth:`LiveParquetWriter.close` the contactpatch metadata (with the run's summary) replaces
the one written with the first block.
"""

from __future__ import annotations

import io
import json
import os
import queue
import threading
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from contactpatch.errors import InputError
from contactpatch.io.table import META_KEY, column_metadata

__all__ = ["LiveParquetWriter", "ROLL_GROUPS", "part_path"]

ROLL_GROUPS = 120
"""[row groups] A part file holds at most this many (two minutes of 1 s blocks), then the
output rolls to the next part: the footer rewritten after every block lists every row group
of its file (about 6 kB more per block here), so one file for a whole drive would make that
rewrite grow without bound (22 MB a second after an hour); with parts it stays under ~0.8 MB."""


def part_path(path: Path, part: int) -> Path:
    """The file of part ``part`` of the output ``path``: ``path`` itself for part 0, then
    ``<stem>.001.parquet``, ``<stem>.002.parquet``, ...

    Parameters
    ----------
    path : pathlib.Path
        The output named by ``--out``.
    part : int [-]
        Part number, from 0.

    Returns
    -------
    pathlib.Path
        The part's file.
    """
    path = Path(path)
    return path if part == 0 else path.with_name(f"{path.stem}.{part:03d}{path.suffix}")

_MAGIC = b"PAR1"
_KEY = META_KEY if isinstance(META_KEY, bytes) else META_KEY.encode()
# Thrift compact types
_TRUE, _FALSE, _BYTE, _I16, _I32, _I64, _DOUBLE, _BINARY, _LIST, _SET, _MAP, _STRUCT = range(
    1, 13)


def _varint(buf: bytes, pos: int) -> tuple[int, int]:
    shift = result = 0
    while True:
        b = buf[pos]
        pos += 1
        result |= (b & 0x7F) << shift
        if not b & 0x80:
            return result, pos
        shift += 7


def _zz(n: int) -> int:
    return (n >> 1) ^ -(n & 1)


def _enc_varint(n: int) -> bytes:
    out = bytearray()
    while True:
        if n < 0x80:
            out.append(n)
            return bytes(out)
        out.append((n & 0x7F) | 0x80)
        n >>= 7


def _enc_zz(n: int) -> bytes:
    return _enc_varint((n << 1) ^ (n >> 63))


def _read_value(buf: bytes, pos: int, t: int):
    if t in (_TRUE, _FALSE):        # inside a list: one byte
        return buf[pos] == 1, pos + 1
    if t == _BYTE:
        return buf[pos], pos + 1
    if t in (_I16, _I32, _I64):
        v, pos = _varint(buf, pos)
        return _zz(v), pos
    if t == _DOUBLE:
        return buf[pos:pos + 8], pos + 8
    if t == _BINARY:
        n, pos = _varint(buf, pos)
        return buf[pos:pos + n], pos + n
    if t in (_LIST, _SET):
        h = buf[pos]
        pos += 1
        n, et = h >> 4, h & 0x0F
        if n == 15:
            n, pos = _varint(buf, pos)
        items = []
        for _ in range(n):
            v, pos = _read_value(buf, pos, et)
            items.append(v)
        return (et, items), pos
    if t == _MAP:
        n, pos = _varint(buf, pos)
        if n == 0:
            return (0, 0, []), pos
        kv = buf[pos]
        pos += 1
        items = []
        for _ in range(n):
            k, pos = _read_value(buf, pos, kv >> 4)
            v, pos = _read_value(buf, pos, kv & 0x0F)
            items.append((k, v))
        return (kv >> 4, kv & 0x0F, items), pos
    if t == _STRUCT:
        return _read_struct(buf, pos)
    raise ValueError(f"thrift compact type {t} not handled")


def _read_struct(buf: bytes, pos: int) -> tuple[list, int]:
    """A Thrift compact struct as a list of [field id, type, value]."""
    fields, last = [], 0
    while True:
        b = buf[pos]
        pos += 1
        if b == 0:
            return fields, pos
        delta, t = b >> 4, b & 0x0F
        if delta:
            fid = last + delta
        else:
            v, pos = _varint(buf, pos)
            fid = _zz(v)
        if t in (_TRUE, _FALSE):
            value = t == _TRUE
        else:
            value, pos = _read_value(buf, pos, t)
        fields.append([fid, t, value])
        last = fid


def _write_value(out: bytearray, t: int, v) -> None:
    if t in (_TRUE, _FALSE):
        out.append(1 if v else 2)
    elif t == _BYTE:
        out.append(v & 0xFF)
    elif t in (_I16, _I32, _I64):
        out += _enc_zz(v)
    elif t == _DOUBLE:
        out += v
    elif t == _BINARY:
        out += _enc_varint(len(v)) + bytes(v)
    elif t in (_LIST, _SET):
        et, items = v
        n = len(items)
        out.append((n << 4 | et) if n < 15 else (0xF0 | et))
        if n >= 15:
            out += _enc_varint(n)
        for item in items:
            _write_value(out, et, item)
    elif t == _MAP:
        kt, vt, items = v
        out += _enc_varint(len(items))
        if items:
            out.append(kt << 4 | vt)
            for k, val in items:
                _write_value(out, kt, k)
                _write_value(out, vt, val)
    elif t == _STRUCT:
        _write_struct(out, v)
    else:
        raise ValueError(f"thrift compact type {t} not handled")


def _write_struct(out: bytearray, fields: list) -> None:
    last = 0
    for fid, t, v in fields:
        ht = (_TRUE if v else _FALSE) if t in (_TRUE, _FALSE) else t
        if 0 < fid - last <= 15:
            out.append((fid - last) << 4 | ht)
        else:
            out.append(ht)
            out += _enc_zz(fid)
        if t not in (_TRUE, _FALSE):
            _write_value(out, t, v)
        last = fid
    out.append(0)


def _field(fields: list, fid: int):
    return next((f for f in fields if f[0] == fid), None)


# byte offsets to shift: RowGroup.file_offset (5); ColumnChunk.file_offset (2),
# offset_index_offset (4), column_index_offset (6); ColumnMetaData.data_page_offset (9),
# index_page_offset (10), dictionary_page_offset (11), bloom_filter_offset (14)
def _shift_row_group(rg: list, shift: int, ordinal: int) -> None:
    for f in rg:
        if f[0] == 5:
            f[2] += shift
        elif f[0] == 7:
            f[2] = ordinal
        elif f[0] == 1:
            for chunk in f[2][1]:
                for g in chunk:
                    if g[0] in (2, 4, 6):
                        g[2] += shift
                    elif g[0] == 3:
                        for h in g[2]:
                            if h[0] in (9, 10, 11, 14):
                                h[2] += shift


class LiveParquetWriter:
    """Parquet written a block at a time, readable after every block (module docstring).

    Blocks handed to :meth:`put` are encoded and written by a background thread (pyarrow
    encodes without the interpreter lock), so the task loop never waits for the disk;
    :meth:`write` does the same work in the caller's thread.

    Parameters
    ----------
    path : pathlib.Path
        The output file (replaced).
    meta : dict
        contactpatch metadata written with the first block (``columns`` completed).
    roll_groups : int [row groups]
        Roll to the next part file (:func:`part_path`) after this many row groups.
    """

    def __init__(self, path: Path, meta: dict, roll_groups: int = ROLL_GROUPS):
        self._queue: queue.Queue | None = None
        self._thread: threading.Thread | None = None
        self.error: BaseException | None = None
        self.reported = False           # the error was raised by put()
        self.base = self.path = Path(path)
        self.parts = [self.path]
        self.roll_groups = max(int(roll_groups), 1)
        self.meta = dict(meta)
        self._head: list | None = None  # FileMetaData fields without rows and row groups
        self._schema = None
        self.blocks = 0
        if self.path.exists() and not self.path.is_file():
            raise InputError("the output is not a regular file", file=self.path)
        try:
            self._open()
        except OSError as exc:
            raise InputError(f"cannot create the output: {exc}", file=self.path) from None

    def _open(self) -> None:
        # written under a temporary name in the same folder, renamed over the final name once
        # it holds a footer (:meth:`_placed`): the final name is never a partial file
        self._tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        self._fd = os.open(self._tmp, os.O_RDWR | os.O_CREAT | os.O_TRUNC, 0o644)
        os.pwrite(self._fd, _MAGIC, 0)
        self._end = len(_MAGIC)         # end of the row-group data
        self._groups: list[bytes] = []  # serialised RowGroup structs
        self._rows = 0

    def _roll(self) -> None:
        """Close this part (complete, with its footer) and continue in the next."""
        os.fsync(self._fd)
        os.close(self._fd)
        self.path = part_path(self.base, len(self.parts))
        self.parts.append(self.path)
        self._open()
        self._rewrite_footer()          # the new part is a valid empty table at once

    def _meta_bytes(self, meta: dict, names) -> bytes:
        meta = dict(meta)
        meta["columns"] = column_metadata(names, meta.get("columns"))
        return json.dumps(meta, default=str).encode()

    def put(self, block: dict) -> None:
        """Queue one block for the background thread (started on the first call).

        Parameters
        ----------
        block : dict of str to array_like [SI, per column]
            Columns of equal length.
        """
        if self.error is not None:      # the background write failed: stop the run
            if not self.reported:
                self.reported = True
                raise InputError(f"writing the output failed: {self.error}", file=self.path)
            return
        if self._queue is None:
            self._queue = queue.Queue()
            self._thread = threading.Thread(target=self._drain, daemon=True,
                                            name="live-parquet")
            self._thread.start()
        self._queue.put(block)

    def _drain(self) -> None:
        if hasattr(os, "sched_setscheduler"):   # never above the task loop (a real-time run)
            try:
                os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
            except OSError:
                pass
        while True:
            block = self._queue.get()
            if block is None:
                return
            try:
                self.write(block)
            except BaseException as exc:  # reported by close()
                self.error = exc
                return

    def write(self, block: dict) -> None:
        """Append one block as a row group and rewrite the footer.

        Parameters
        ----------
        block : dict of str to array_like [SI, per column]
            Columns of equal length.
        """
        table = pa.table(block)
        if len(self._groups) >= self.roll_groups and table.num_rows:
            self._roll()
        if self._schema is None:
            table = table.replace_schema_metadata(
                {META_KEY: self._meta_bytes(self.meta, table.column_names)})
            self._schema = table.schema
        else:
            table = table.cast(self._schema)
        buf = io.BytesIO()
        pq.write_table(table, buf, row_group_size=max(table.num_rows, 1),
                       write_statistics=False)
        raw = buf.getvalue()
        flen = int.from_bytes(raw[-8:-4], "little")
        meta, _ = _read_struct(raw, len(raw) - 8 - flen)
        rg_bytes = raw[len(_MAGIC):len(raw) - 8 - flen]
        # a block of no rows (the schema before the first second) adds no row group
        groups = [rg for rg in _field(meta, 4)[2][1] if _field(rg, 3)[2] > 0]
        if not groups:
            rg_bytes = b""
        for rg in groups:
            _shift_row_group(rg, self._end - len(_MAGIC), len(self._groups))
            enc = bytearray()
            _write_struct(enc, rg)
            self._groups.append(bytes(enc))
        if self._head is None:
            self._head = [f for f in meta if f[0] not in (3, 4)]
        self._rows += table.num_rows
        footer = self._footer()
        os.pwrite(self._fd, rg_bytes + footer, self._end)
        self._end += len(rg_bytes)
        os.ftruncate(self._fd, self._end + len(footer))
        self._placed()
        self.blocks += 1

    def _placed(self) -> None:
        """The file under its temporary name is complete: give it the final name."""
        if self._tmp is not None:
            os.replace(self._tmp, self.path)
            self._tmp = None

    def _footer(self) -> bytes:
        out = bytearray()
        last = 0
        for fid, t, v in [*[f for f in self._head if f[0] < 3], [3, _I64, self._rows],
                          [4, _LIST, None], *[f for f in self._head if f[0] > 4]]:
            if fid == 4:
                out.append((fid - last) << 4 | _LIST)
                n = len(self._groups)
                out.append((n << 4 | _STRUCT) if n < 15 else (0xF0 | _STRUCT))
                if n >= 15:
                    out += _enc_varint(n)
                for g in self._groups:
                    out += g
            else:
                one = bytearray()
                _write_struct(one, [[fid - last, t, v]])
                out += one[:-1]        # the field without the struct's stop byte
            last = fid
        out.append(0)
        return bytes(out) + len(out).to_bytes(4, "little") + _MAGIC

    def set_meta(self, meta: dict) -> None:
        """Replace the contactpatch metadata in the footer (e.g. with the run's summary).

        Parameters
        ----------
        meta : dict
            The metadata (``columns`` completed from the schema).
        """
        if self._head is None:
            return
        value = self._meta_bytes(meta, self._schema.names)
        # the Arrow schema stored beside (ARROW:schema) carries a copy, which readers prefer:
        # take both entries from an empty table of the new schema
        schema = self._schema.with_metadata({**(self._schema.metadata or {}), _KEY: value})
        buf = io.BytesIO()
        pq.write_table(schema.empty_table(), buf)
        fresh = pq.read_metadata(io.BytesIO(buf.getvalue())).metadata
        kv = _field(self._head, 5)
        if kv is not None:
            for entry in kv[2][1]:
                key = _field(entry, 1)[2]
                if key in fresh:
                    _field(entry, 2)[2] = fresh[key]
        self._rewrite_footer()

    def _rewrite_footer(self) -> None:
        footer = self._footer()
        os.pwrite(self._fd, footer, self._end)
        os.ftruncate(self._fd, self._end + len(footer))
        self._placed()

    def close(self, meta: dict | None = None) -> None:
        """Write the final metadata (if given) and close the file.

        Parameters
        ----------
        meta : dict, optional
            The final contactpatch metadata.
        """
        if self._queue is not None:
            self._queue.put(None)
            self._thread.join()
        if meta is not None:
            if len(self.parts) > 1 and isinstance(meta.get("live"), dict):
                meta = {**meta, "live": {**meta["live"],
                                         "parts": [p.name for p in self.parts]}}
            self.set_meta(meta)
        os.fsync(self._fd)
        os.close(self._fd)
        if self._tmp is not None:       # nothing was ever complete: leave no file
            os.unlink(self._tmp)
            self._tmp = None
        if self.error is not None:
            raise InputError(f"writing the output failed: {self.error}", file=self.path)
