"""``contactpatch live``: estimation live from a CAN bus (docs/live.md)."""

from __future__ import annotations

import sys
import threading
from pathlib import Path

import typer

from contactpatch.cli._common import err, out
from contactpatch.errors import InputError

__all__ = ["COMMANDS", "format_summary"]


def format_summary(s: dict) -> list[str]:
    """The exit summary as lines: rates, gaps, overruns, latency.

    Parameters
    ----------
    s : dict
        :meth:`contactpatch.live.engine.LiveEngine.summary`.

    Returns
    -------
    list of str
        Lines to print.
    """
    def ms(x):
        return "-" if x is None else f"{1000.0 * x:.2f} ms"
    lat, comp = s["latency_s"], s["compute_s"]
    lines = [f"{s['steps']} task steps at {s['rate_hz']:g} Hz ({s['duration_s']:.2f} s of bus "
             f"time{', interrupted' if s.get('interrupted') else ''}); "
             + ("overruns n/a (bus clock: the frames set the instants)"
                if s.get("clock") == "bus" else
                f"overruns {s['overruns']}, latest start {ms(s['max_late_s'])} late"),
             f"latency frame arrival -> estimate: p50 {ms(lat['p50'])}, p99 {ms(lat['p99'])}, "
             f"max {ms(lat['max'])} ({lat['n']} frames); step computation p50 "
             f"{ms(comp['p50'])}, p99 {ms(comp['p99'])}"]
    for m, rate in s["rates_hz"].items():
        gaps = s["stale_events"].get(m, 0)
        lines.append(f"  {m}: {s['frames'][m]} frames ({s['missing_frames'][m]} missing), "
                     f"{rate:.1f} Hz, timeout "
                     f"{1000 * s['timeouts_s'][m]:.0f} ms, {gaps} gap(s)"
                     + (f" ({s['stale_steps'][m]} steps stale)" if gaps else ""))
    if s["unmapped_frames"] or s["error_frames"]:
        lines.append(f"  {s['unmapped_frames']} frames of unmapped ids, "
                     f"{s['error_frames']} error frames")
    if "replay" in s:
        r = s["replay"]
        lines.append(f"  replay: {r['sent']} frames sent, {r['dropped']} dropped on purpose")
    return lines


def _live_cmd(
    dbc: list[Path] = typer.Option(None, "--dbc", help="DBC file(s) (default: the channel "
                                   "map's [can] dbc)."),
    channel_map: Path = typer.Option(..., "--channel-map", help="Channel-map TOML (the one "
                                     "`estimate` reads the bus's logs with)."),
    interface: str = typer.Option(None, "--interface", help="python-can interface: "
                                  "socketcan, virtual, pcan, vector, kvaser, ... (default "
                                  "socketcan; virtual with --replay)."),
    channel: str = typer.Option(..., "--channel", help="Interface channel (can0, vcan0, "
                                "PCAN_USBBUS1; any name for virtual)."),
    vehicle: str = typer.Option(None, "--vehicle", help="Vehicle TOML or built-in name."),
    what: str = typer.Option("speed,forces,friction", "--what",
                             help="Comma list of: speed, forces, friction."),
    out_file: Path = typer.Option(None, "--out", help="Parquet output, a row group a second "
                                  "(readable after a kill)."),
    duration: float = typer.Option(None, "--duration", help="Stop after this bus time [s]."),
    replay: Path = typer.Option(None, "--replay", help="Play this log (.asc, .blf, .mf4) onto "
                                "the virtual bus from a thread of this process."),
    speed: float = typer.Option(1.0, "--speed", help="With --replay: time scale (2 = twice "
                                "as fast; bus time runs at this scale)."),
    rate: float = typer.Option(200.0, "--rate", help="Task rate [Hz]."),
    timeout_factor: float = typer.Option(3.0, "--timeout-factor", help="A message is stale "
                                         "after this many cycle times without a frame."),
    clock: str = typer.Option("wall", "--clock", help="What sets the task instants: wall "
                              "(the computer's clock) or bus (a --replay's frame timestamps, "
                              "independent of the machine's load)."),
    production: bool = typer.Option(True, "--production/--no-production", help="The ESC's "
                                    "compensations of a production sensor chain (default on)."),
    rt_priority: int = typer.Option(0, "--rt-priority", help="1-99: real-time scheduling "
                                    "(SCHED_FIFO) of the task loop, so that other processes "
                                    "do not delay it (Linux, root or CAP_SYS_NICE); 0 off."),
    view: bool = typer.Option(True, "--view/--no-view", help="Terminal view (only on a "
                              "terminal, <= 10 Hz)."),
    force: bool = typer.Option(False, "--force/--no-force",
                               help="Overwrite an existing output."),
) -> None:
    """Estimate speed, slip, forces and the friction peak live from a CAN bus."""
    from contactpatch.io.atomic import check_writable
    from contactpatch.live.decode import LiveDecoder
    from contactpatch.live.engine import FAMILIES, LiveConfig
    from contactpatch.live.session import run_live
    from contactpatch.vehicle.params import load_vehicle

    families = tuple(x.strip() for x in what.split(",") if x.strip())
    bad = [f for f in families if f not in FAMILIES]
    if bad or not families:
        raise InputError(f"--what: choose from {', '.join(FAMILIES)}, got {what!r}",
                         channel="what")
    if duration is not None and not duration > 0:
        raise InputError(f"--duration must be positive, got {duration:g}", channel="duration")
    if not 0 < rate <= 5000:
        raise InputError(f"--rate must be in (0, 5000] Hz, got {rate:g}", channel="rate")
    if not speed > 0:
        raise InputError(f"--speed must be positive, got {speed:g}", channel="speed")
    if speed != 1.0 and replay is None:
        raise InputError("--speed scales a --replay; a live bus runs in real time",
                         channel="speed")
    if interface is None:
        interface = "virtual" if replay is not None else "socketcan"
    if out_file is not None:
        check_writable(out_file, force, inputs=(channel_map, replay), suffixes=(".parquet",))
    decoder = LiveDecoder(dbc or None, channel_map)
    config = LiveConfig(rate_hz=rate, what=families, timeout_factor=timeout_factor,
                        speed=speed, compensate=production, clock=clock)
    stop = threading.Event()
    holder: dict = {}
    viewer = None
    if view and sys.stdout.isatty():
        from contactpatch.cli._live_view import LiveView

        viewer = LiveView(out, stop)
        holder["on_engine"] = viewer.attach
    try:
        summary = run_live(decoder, interface, channel, config, load_vehicle(vehicle),
                           out_file, duration, replay, stop=stop, rt_priority=rt_priority,
                           **holder)
    except InputError as exc:       # a bus or write error mid-run: the summary so far first
        if getattr(exc, "summary", None):
            for line in format_summary(exc.summary):
                out.print(line, markup=False)
        raise
    except KeyboardInterrupt:       # outside the task loop (which ends cleanly on Ctrl-C)
        err.print("interrupted", markup=False)
        raise typer.Exit(130) from None
    finally:
        if viewer is not None:
            viewer.close()
    for line in format_summary(summary):
        out.print(line)
    if out_file is not None:
        parts = summary.get("parts", [])
        out.print(f"wrote {out_file}" + (f" and {len(parts) - 1} more part file(s), the last "
                                         f"{parts[-1]}" if parts else ""), markup=False)
    if summary["steps"] and not any(summary["frames"].values()):
        err.print("no mapped frame was received", markup=False)
        raise typer.Exit(2)


COMMANDS = {"live": _live_cmd}
"""The top-level commands of this module, registered by :mod:`contactpatch.cli`."""
