"""One ``live`` run: the bus opened, the replay thread, the estimators, the Parquet output.

:func:`run_live` is what ``contactpatch live`` calls (and the tests): it opens the interface
with python-can, and with ``replay`` a second handle on the same virtual channel from which a
:class:`~contactpatch.live.replay.Replayer` thread plays the log (python-can's ``virtual``
interface connects buses inside one process only: no network traffic); it runs the
:class:`~contactpatch.live.engine.LiveEngine` and writes its blocks to a
:class:`~contactpatch.live.writer.LiveParquetWriter`; the summary (rates, gaps, overruns,
latency p50/p99) goes into the output's metadata and is returned.
"""

from __future__ import annotations

import gc
import hashlib
import os
import sys
import threading
import time
from pathlib import Path

from contactpatch.errors import InputError
from contactpatch.live.decode import LiveDecoder
from contactpatch.live.engine import LiveConfig, LiveEngine, LiveError

__all__ = ["open_bus", "run_live", "SWITCH_INTERVAL_S"]

SWITCH_INTERVAL_S = 0.0005
"""[s] Interpreter switch interval during a run (Python's default 5 ms would let another
thread hold the task loop up by a whole task period)."""


def open_bus(interface: str, channel: str, **kwargs):
    """A python-can bus, or a :class:`~contactpatch.live.engine.LiveError` saying why not.

    Parameters
    ----------
    interface : str
        python-can interface name (``virtual``, ``socketcan``, ``pcan``, ``vector``, ...).
    channel : str
        Its channel (``can0``, ``vcan0``, ``PCAN_USBBUS1``, any name for ``virtual``).
    **kwargs
        Passed to ``can.Bus``.

    Returns
    -------
    can.BusABC
        The open bus.

    Raises
    ------
    LiveError
        An unknown interface, or one that does not open (unplugged, no such device).
    """
    import can

    if interface == "virtual":
        kwargs.setdefault("preserve_timestamps", False)
    try:
        return can.Bus(interface=interface, channel=channel, **kwargs)
    except (can.CanError, OSError, ValueError, ImportError, NotImplementedError) as exc:
        raise LiveError(f"cannot open CAN interface {interface!r} channel {channel!r}: "
                        f"{type(exc).__name__}: {exc}"[:400], channel="interface") from None


def _realtime(priority: int):
    """Switch this thread to SCHED_FIFO at ``priority``; the previous (policy, param), or None
    for 0."""
    if not priority:
        return None
    if not 1 <= priority <= 99 or not hasattr(os, "sched_setscheduler"):
        raise LiveError(f"--rt-priority: 1 to 99 on Linux, got {priority}",
                        channel="rt-priority")
    before = (os.sched_getscheduler(0), os.sched_getparam(0))
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except PermissionError:
        raise LiveError("--rt-priority needs root or the CAP_SYS_NICE capability (e.g. "
                        "`sudo setcap cap_sys_nice+ep $(readlink -f $(which python))`)",
                        channel="rt-priority") from None
    return before


def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def run_live(decoder: LiveDecoder, interface: str, channel: str, config: LiveConfig,
             vehicle=None, out: Path | None = None, duration: float | None = None,
             replay: Path | None = None, replay_options: dict | None = None,
             stop: threading.Event | None = None, on_engine=None,
             rt_priority: int = 0) -> dict:
    """Run the online estimators until the duration, the replay's end or ``stop``.

    Parameters
    ----------
    decoder : LiveDecoder
        DBC and channel map.
    interface, channel : str
        The bus (with ``replay``: ``virtual`` and any channel name).
    config : LiveConfig
        Task rate, families, time scale of a replay (``config.speed``).
    vehicle : VehicleParams, optional
        The believed vehicle.
    out : pathlib.Path, optional
        Parquet output (a row group a second).
    duration : float or None [s]
        Bus time to run (None: until the replay ends or ``stop``).
    replay : pathlib.Path, optional
        A log played onto the bus from a thread of this process.
    replay_options : dict, optional
        ``drop``, ``jitter_s``, ``seed``, ``loop`` of the :class:`Replayer`.
    stop : threading.Event, optional
        Set to stop (Ctrl-C).
    on_engine : callable, optional
        ``on_engine(engine)`` once the engine exists (the terminal view).
    rt_priority : int [-]
        1-99: run the task loop (and a replay thread) under the real-time ``SCHED_FIFO``
        policy at this priority (Linux; root or ``CAP_SYS_NICE``), so that other processes
        do not delay the task instants; the Parquet writer thread stays at normal priority.
        0 (default): normal scheduling.

    Returns
    -------
    dict
        The engine's summary plus ``replay`` (frames sent, dropped) when replaying.

    Raises
    ------
    LiveError
        Bus errors, no matching traffic.
    """
    from contactpatch import __version__
    from contactpatch.live.replay import Replayer, read_frames
    from contactpatch.live.writer import LiveParquetWriter
    from contactpatch.vehicle.params import load_vehicle

    vehicle = vehicle or load_vehicle()
    frames = read_frames(replay) if replay is not None else None
    if replay is not None and interface != "virtual":
        raise LiveError("--replay plays the log inside this process: use --interface virtual "
                        "(to feed another process, run `contactpatch replay` on a shared bus)",
                        channel="interface")
    meta = {"sample_rate_hz": config.rate_hz, "live": {
        "interface": interface, "channel": channel, "what": list(config.what),
        "timeout_factor": config.timeout_factor, "speed": config.speed, "clock": config.clock,
        "dbc": [{"file": str(p), "sha256": _sha256(p)} for p in decoder.dbc_paths],
        "channel_map": decoder.cmap.record(), "sources": decoder.source,
        "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())},
        "vehicle": vehicle.to_dict(), "contactpatch_version": __version__}
    if replay is not None:
        meta["live"]["replay"] = {"file": str(replay), "sha256": _sha256(replay),
                                  "t0_log_s": float(frames[0].timestamp),
                                  **{k: v for k, v in (replay_options or {}).items()}}
    engine = LiveEngine(decoder, vehicle, config)
    if on_engine is not None:
        on_engine(engine)
    keep_stamps = {"preserve_timestamps": True} if config.clock == "bus" else {}
    if config.clock == "bus" and frames is None:
        raise LiveError("--clock bus follows a replay's timestamps: give --replay",
                        channel="clock")
    bus = open_bus(interface, channel, **keep_stamps)
    writer = None
    if out is not None:
        # only once the bus is open (an interface that does not open leaves an earlier file
        # alone), and valid from the start: the schema with no rows before the first second
        try:
            writer = LiveParquetWriter(out, meta)
            writer.write(engine.empty_block())
        except BaseException:
            bus.shutdown()
            raise
        engine.sink = writer.put
    player = None
    failure = None
    # what is loaded by now stays: the collector's full passes skip it (they stalled the loop
    # by up to 0.37 s, once a few seconds, with numba, pandas and pyarrow loaded)
    frozen = gc.get_freeze_count()
    gc.freeze()
    policy = _realtime(rt_priority)
    switch = sys.getswitchinterval()
    # the replay (and view) threads hand the interpreter back to the task loop within 0.5 ms
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    try:
        stop = stop or threading.Event()
        if frames is not None:
            tx = open_bus(interface, channel, **keep_stamps)
            opts = dict(replay_options or {})
            t0 = time.perf_counter() + 0.02
            player = Replayer(tx, frames, speed=config.speed, t0=t0, **opts)
            player.start()
            watcher = threading.Thread(target=lambda: (player.done.wait(), stop.set()),
                                       daemon=True)
            watcher.start()
            summary = engine.run(bus, duration, stop, t0=t0)
        else:
            summary = engine.run(bus, duration, stop)
    except InputError as exc:       # the summary so far goes with the error (the CLI prints it)
        summary = None
        failure = exc
        exc.summary = engine.summary()
        raise
    finally:
        if player is not None:
            player.stop()
            player.join(timeout=2.0)
            player.bus.shutdown()
        bus.shutdown()
        sys.setswitchinterval(switch)
        if frozen == 0:         # a library call leaves the collector as it found it
            gc.unfreeze()
        if policy is not None:
            os.sched_setscheduler(0, *policy)
        if writer is not None:
            final = dict(meta)
            final["live"] = {**meta["live"], "summary": summary or engine.summary()}
            try:
                writer.close(final)
            except InputError:
                if failure is None or not writer.reported:
                    raise
    if writer is not None and len(writer.parts) > 1:
        summary["parts"] = [str(p) for p in writer.parts]
    if player is not None:
        summary["replay"] = {"sent": player.sent, "dropped": player.dropped,
                             "error": player.error}
        if player.error:
            raise LiveError(player.error, channel="interface")
    return summary
