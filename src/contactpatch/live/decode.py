"""Frame-by-frame decoding of live CAN traffic with a DBC and the offline path's channel map.

A :class:`LiveDecoder` is built once from the DBC files and a channel map (the same map that
``contactpatch estimate`` reads a .blf/.asc log with, unchanged). For each mapped message it
keeps the bit layout of the mapped signals and the affine map from the raw bit field to the
contract column in SI::

    x_si = ((raw * dbc_scale + dbc_offset) * scale + offset) * factor

(``scale``, ``offset`` from the channel map, ``factor`` from
:func:`contactpatch.io.channel_map.conversion`: unit, sign, SAE flip, wheel radius, steering
ratio), the same numbers as the offline decoder (:mod:`contactpatch.io.can_reader`) and loader.
A steering-wheel angle with a ``[vehicle] steering_ratio`` also gives ``steer_angle`` (divided by
the ratio), as the loader derives it.

Bits are cut out of one Python integer per frame (Intel: the bytes read little-endian; Motorola:
big-endian, the DBC start bit the MSB), signed two's complement or IEEE float, with
multiplexing: about a microsecond per signal, against tens for ``cantools`` ``decode``; a test
checks the two agree on every frame of the sample log. CAN FD frames longer than 8 bytes go
through ``cantools``. Frames match messages by identifier and extended flag, or by parameter
group number for J1939 databases (as :func:`contactpatch.io.can_reader.frames_of`).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

from contactpatch.errors import InputError
from contactpatch.io import can_reader
from contactpatch.io.channel_map import ChannelMap, conversion, load_channel_map

__all__ = ["LiveDecoder", "MessageDecoder", "SignalLayout"]


@dataclass(frozen=True)
class SignalLayout:
    """Where a mapped signal sits in its frame and how it becomes an SI value.

    Parameters
    ----------
    column : str
        Contract column (e.g. ``omega_fl``).
    shift : int [bit]
        Right shift of the frame integer (little- or big-endian) to the signal's LSB.
    length : int [bit]
        Bit length.
    little : bool
        Intel byte order (the frame read as a little-endian integer), else Motorola.
    signed : bool
        Two's complement.
    is_float : bool
        IEEE float (32 or 64 bits).
    gain : float [SI unit per raw count]
        ``dbc_scale * scale * factor``.
    bias : float [SI unit]
        ``(dbc_offset * scale + offset) * factor``.
    end_byte : int [bytes]
        Shortest frame that carries the signal.
    mux : tuple or None
        ``(shift, length, little, ids)`` of the multiplexer when the signal is multiplexed.
    """

    column: str
    shift: int
    length: int
    little: bool
    signed: bool
    is_float: bool
    gain: float
    bias: float
    end_byte: int
    mux: tuple | None = None


def _shift(signal) -> int:
    """The right shift to the LSB (cantools bit numbering, as can_reader._raw_bits)."""
    if signal.byte_order == "little_endian":
        return int(signal.start)
    msb = 8 * (7 - signal.start // 8) + signal.start % 8
    return msb - signal.length + 1


@dataclass
class MessageDecoder:
    """The mapped signals of one DBC message.

    Parameters
    ----------
    name : str
        Message name.
    frame_id : int
        Identifier in the DBC.
    extended : bool
        29-bit identifier.
    cycle_s : float or None [s]
        ``GenMsgCycleTime`` of the DBC, if given.
    signals : list of SignalLayout
        The mapped signals.
    message : cantools.database.Message
        For frames longer than 8 bytes (CAN FD).
    """

    name: str
    frame_id: int
    extended: bool
    cycle_s: float | None
    signals: list[SignalLayout] = field(default_factory=list)
    message: object = None
    _fd: dict = field(default_factory=dict)

    def decode(self, data: bytes) -> list[tuple[str, float]]:
        """The mapped columns a frame carries, in SI.

        Parameters
        ----------
        data : bytes
            The frame's data bytes.

        Returns
        -------
        list of (str, float [SI])
            (column, value) of each signal present (long enough frame, matching multiplexer).
        """
        n = len(data)
        if n > 8:
            return self._decode_fd(data)
        padded = bytes(data).ljust(8, b"\0")
        lw = int.from_bytes(padded, "little")
        bw = int.from_bytes(padded, "big")
        out = []
        for s in self.signals:
            if n < s.end_byte:
                continue
            if s.mux is not None:
                m_shift, m_len, m_little, ids = s.mux
                if ((lw if m_little else bw) >> m_shift) & ((1 << m_len) - 1) not in ids:
                    continue
            raw = ((lw if s.little else bw) >> s.shift) & ((1 << s.length) - 1)
            if s.is_float:
                val = struct.unpack("<f", raw.to_bytes(4, "little"))[0] if s.length == 32 \
                    else struct.unpack("<d", raw.to_bytes(8, "little"))[0]
            elif s.signed and raw >> (s.length - 1):
                val = raw - (1 << s.length)
            else:
                val = raw
            out.append((s.column, val * s.gain + s.bias))
        return out

    def _decode_fd(self, data: bytes) -> list[tuple[str, float]]:
        try:
            decoded = self.message.decode(bytes(data), decode_choices=False, scaling=True,
                                          allowed_truncated=True)
        except Exception:
            return []
        out = []
        for column, (sig_name, scale, offset, factor) in self._fd.items():
            if sig_name in decoded:
                out.append((column, (float(decoded[sig_name]) * scale + offset) * factor))
        return out


class LiveDecoder:
    """Decoding of live frames into contract columns (module docstring).

    Parameters
    ----------
    dbc : list of pathlib.Path or None
        DBC files; None: the channel map's ``[can] dbc``.
    channel_map : pathlib.Path or ChannelMap
        The offline path's channel map (``[channels.*]`` with DBC signal sources).

    Raises
    ------
    InputError
        A DBC that is not readable, a mapped signal not in it, or a unit that does not fit.
    """

    def __init__(self, dbc: list[Path] | None, channel_map: Path | ChannelMap):
        cmap = channel_map if isinstance(channel_map, ChannelMap) else \
            load_channel_map(channel_map)
        where = cmap.path or Path("channel map")
        if dbc:
            for p in dbc:
                if not Path(p).is_file():
                    raise InputError("no such DBC file", file=p, channel="dbc")
            paths = [Path(p) for p in dbc]
        elif cmap.can.dbc:
            paths = cmap.dbc_paths(where)
        else:
            raise InputError("live decoding needs a DBC: give --dbc or [can] dbc in the map",
                             file=where, channel="dbc")
        self.cmap = cmap
        self.dbc_paths = paths
        db, self.dbc_dropped = can_reader.load_dbc(paths)
        self.db = db
        self._by_id: dict[tuple[int, bool], MessageDecoder] = {}
        self._by_pgn: dict[int, MessageDecoder] = {}
        self.source: dict[str, str] = {}
        self.message_of: dict[str, str] = {}
        for column, spec in cmap.channels.items():
            message, signal = can_reader.find_signal(db, spec.source, spec.message,
                                                     cmap.can.messages, where)
            dec = self._decoder(message)
            self._add(dec, message, signal, column, spec, where)
        self.derive_steer = ("steering_wheel_angle" in cmap.channels
                             and "steer_angle" not in cmap.channels
                             and cmap.vehicle.steering_ratio is not None)
        if self.derive_steer:
            self.message_of["steer_angle"] = self.message_of["steering_wheel_angle"]
        self.columns = list(cmap.channels) + (["steer_angle"] if self.derive_steer else [])

    @property
    def messages(self) -> list[MessageDecoder]:
        """The decoders of the mapped messages."""
        return list({id(d): d for d in [*self._by_id.values(), *self._by_pgn.values()]}
                    .values())

    def _decoder(self, message) -> MessageDecoder:
        j1939 = can_reader.is_j1939(self.db, message)
        key = int(can_reader.pgn(message.frame_id)) if j1939 else \
            (int(message.frame_id), bool(message.is_extended_frame))
        table = self._by_pgn if j1939 else self._by_id
        if key not in table:
            cycle = message.cycle_time
            table[key] = MessageDecoder(message.name, int(message.frame_id),
                                        bool(message.is_extended_frame),
                                        None if not cycle else cycle / 1000.0, message=message)
        return table[key]

    def _add(self, dec: MessageDecoder, message, signal, column: str, spec, where) -> None:
        unit = spec.unit if spec.unit is not None else (signal.unit or None)
        factor, _ = conversion(column, unit, self.cmap, where=where)
        scale, offset = float(spec.scale), float(spec.offset)
        mux = None
        if signal.multiplexer_ids:
            m = message.get_signal_by_name(signal.multiplexer_signal)
            mux = (_shift(m), int(m.length), m.byte_order == "little_endian",
                   frozenset(signal.multiplexer_ids))
        dec.signals.append(SignalLayout(
            column=column, shift=_shift(signal), length=int(signal.length),
            little=signal.byte_order == "little_endian", signed=bool(signal.is_signed),
            is_float=bool(signal.is_float), gain=float(signal.scale) * scale * factor,
            bias=(float(signal.offset) * scale + offset) * factor,
            end_byte=can_reader._end_byte(signal), mux=mux))
        dec._fd[column] = (signal.name, scale, offset, factor)
        self.source[column] = f"{message.name}.{signal.name}"
        self.message_of[column] = message.name

    def lookup(self, arbitration_id: int, is_extended: bool) -> MessageDecoder | None:
        """The decoder of a frame, or None for a frame the map does not use.

        Parameters
        ----------
        arbitration_id : int [-]
            The frame's identifier.
        is_extended : bool
            29-bit identifier.

        Returns
        -------
        MessageDecoder or None
            Matched by identifier and flag, or by PGN (J1939, with the map's source address).
        """
        dec = self._by_id.get((arbitration_id, is_extended))
        if dec is not None or not self._by_pgn or not is_extended:
            return dec
        sa = self.cmap.can.source_address
        if sa is not None and (arbitration_id & 0xFF) != sa:
            return None
        return self._by_pgn.get(int(can_reader.pgn(arbitration_id)))

    def decode(self, arbitration_id: int, is_extended: bool, data: bytes
               ) -> tuple[MessageDecoder | None, list[tuple[str, float]]]:
        """A frame decoded into (column, SI value) pairs.

        Parameters
        ----------
        arbitration_id : int [-]
            The frame's identifier.
        is_extended : bool
            29-bit identifier.
        data : bytes
            Its data bytes.

        Returns
        -------
        tuple of (MessageDecoder or None, list of (str, float [SI]))
            The message matched (None: not mapped) and its columns; with a steering ratio,
            ``steer_angle`` [rad] beside ``steering_wheel_angle`` [rad].
        """
        dec = self.lookup(arbitration_id, is_extended)
        if dec is None:
            return None, []
        values = dec.decode(data)
        if self.derive_steer:
            for column, v in values:
                if column == "steering_wheel_angle":
                    values.append(("steer_angle", v / self.cmap.vehicle.steering_ratio))
                    break
        return dec, values
