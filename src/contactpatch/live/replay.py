"""A CAN log played onto a bus with its original timing (or scaled), with optional faults.

:func:`read_frames` reads every frame of a .asc, .blf or .mf4 log with python-can's readers
(MDF through asammdf); :class:`Replayer` sends them from a thread so that frame ``i`` leaves at
``t0 + (ts_i - ts_0 + jitter_i) / speed`` on the ``time.perf_counter`` clock. Faults for tests
and studies of the online behaviour: ``drop`` windows (all frames of one identifier, or of
every identifier, within a time span of the log are not sent) and ``jitter_s`` (each frame
late by a uniform random delay in [0, jitter_s], seeded; the send order follows the delayed
times).
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np

from contactpatch.errors import InputError

__all__ = ["read_frames", "Replayer", "LOG_SUFFIXES"]

LOG_SUFFIXES = (".asc", ".blf", ".mf4")
"""Log formats ``replay`` and ``live --replay`` read."""


def read_frames(path: Path) -> list:
    """Every frame of a log, in file order.

    Parameters
    ----------
    path : pathlib.Path
        A .asc, .blf or .mf4 log.

    Returns
    -------
    list of can.Message
        The frames (timestamps [s] in the log's time base).

    Raises
    ------
    InputError
        A missing file, an unknown suffix, an unreadable log or one without frames.
    """
    import can

    path = Path(path)
    if not path.is_file():
        raise InputError("no such file", file=path)
    if path.suffix.lower() not in LOG_SUFFIXES:
        raise InputError(f"cannot replay '{path.suffix}' logs; known: {', '.join(LOG_SUFFIXES)}",
                         file=path)
    try:
        frames = list(can.LogReader(str(path)))
    except Exception as exc:
        raise InputError(f"not a readable {path.suffix} CAN log ({type(exc).__name__}: {exc})"
                         [:300], file=path) from None
    if not frames:
        raise InputError("no CAN frames in the log" + (
            " (an MDF file of decoded signals has none: replay needs one that logged the bus, "
            "with CAN_DataFrame groups)" if path.suffix.lower() == ".mf4" else ""), file=path)
    return frames


def _stamped(msg, timestamp: float):
    import can

    return can.Message(timestamp=float(timestamp), arbitration_id=msg.arbitration_id,
                       is_extended_id=msg.is_extended_id, is_remote_frame=msg.is_remote_frame,
                       is_error_frame=msg.is_error_frame, dlc=msg.dlc, data=msg.data,
                       is_fd=msg.is_fd, bitrate_switch=msg.bitrate_switch, channel=msg.channel)


class Replayer(threading.Thread):
    """Send a log's frames onto a bus in time (module docstring).

    Parameters
    ----------
    bus : can.BusABC
        The bus to send on.
    frames : list of can.Message
        The log's frames.
    speed : float [-]
        Time scale (2: twice as fast).
    loop : bool
        Start again at the end, until stopped.
    drop : list of (int or None, float [s], float [s]), optional
        Windows ``(identifier or None for all, start, end)`` in log time since its first frame
        whose frames are not sent.
    jitter_s : float [s]
        Largest random delay added to each frame (log time).
    seed : int [-]
        Seed of the jitter.
    t0 : float or None [s]
        ``time.perf_counter`` of the first frame (default: when the thread starts).
    """

    def __init__(self, bus, frames: list, speed: float = 1.0, loop: bool = False,
                 drop=None, jitter_s: float = 0.0, seed: int = 0, t0: float | None = None):
        super().__init__(name="contactpatch-replay", daemon=True)
        if not speed > 0:
            raise InputError(f"--speed must be positive, got {speed}", channel="speed")
        self.bus, self.speed, self.loop = bus, float(speed), loop
        ts = np.array([m.timestamp for m in frames], float)
        rel = ts - ts[0]
        keep = np.ones(len(frames), bool)
        ids = np.array([m.arbitration_id for m in frames])
        for ident, a, b in drop or ():
            keep &= ~(((ids == ident) if ident is not None else True) & (rel >= a) & (rel < b))
        if jitter_s > 0:
            rel = rel + np.random.default_rng(seed).uniform(0.0, jitter_s, rel.size)
        order = np.argsort(rel[keep], kind="stable")
        self.times = rel[keep][order]
        # each frame stamped with its (delayed) send time in the log's time base
        self.frames = [_stamped(frames[i], ts[0] + r)
                       for i, r in zip(np.flatnonzero(keep)[order], self.times, strict=True)]
        self.span = float(ts[-1] - ts[0])
        self.t0 = t0
        self.sent = 0
        self.dropped = int((~keep).sum())
        self.error: str | None = None
        self.done = threading.Event()
        self._stop_req = threading.Event()

    def stop(self) -> None:
        """Ask the thread to stop."""
        self._stop_req.set()

    def run(self) -> None:
        """Send the frames (the thread's body); a send error ends it with :attr:`error` set."""
        import can

        t0 = time.perf_counter() if self.t0 is None else self.t0
        # a lap is the log's span plus its usual step between distinct instants (frames that
        # share an instant make the median of all steps 0, which stamped a lap's first
        # frames at the previous lap's last instant)
        steps = np.diff(np.unique(self.times))
        period = self.span + (float(np.median(steps)) if steps.size else 0.0)
        lap = 0
        try:
            while not self._stop_req.is_set():
                base = t0 + lap * period / self.speed
                for m, rel in zip(self.frames, self.times, strict=True):
                    due = base + rel / self.speed
                    wait = due - time.perf_counter()
                    if wait > 0:
                        if self._stop_req.wait(wait):
                            return
                    if lap:
                        m = _stamped(m, m.timestamp + lap * period)
                    self.bus.send(m)
                    self.sent += 1
                if not self.loop:
                    return
                lap += 1
        except can.CanError as exc:
            self.error = f"bus error while sending: {exc}"
        finally:
            self.done.set()
