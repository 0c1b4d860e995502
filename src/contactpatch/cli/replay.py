"""``contactpatch replay``: a CAN log played onto a bus in real time (docs/live.md)."""

from __future__ import annotations

import time
from pathlib import Path

import typer

from contactpatch.cli._common import out
from contactpatch.errors import InputError

__all__ = ["COMMANDS"]


def _replay_cmd(
    log: Path = typer.Argument(..., help="CAN log (.asc, .blf, .mf4)."),
    interface: str = typer.Option("socketcan", "--interface", help="python-can interface "
                                  "(socketcan, pcan, vector, ...; virtual reaches only this "
                                  "process)."),
    channel: str = typer.Option(..., "--channel", help="Interface channel (vcan0, can0, ...)."),
    speed: float = typer.Option(1.0, "--speed", help="Time scale (2 = twice as fast)."),
    loop: bool = typer.Option(False, "--loop", help="Start again at the end, until Ctrl-C."),
) -> None:
    """Play a CAN log onto a bus with its original timing (or scaled)."""
    from contactpatch.live.replay import Replayer, read_frames
    from contactpatch.live.session import open_bus

    if not (speed > 0 and speed < float("inf")):    # before any bus is opened
        raise InputError(f"--speed must be a positive finite number, got {speed:g}",
                         channel="speed")
    frames = read_frames(log)
    bus = open_bus(interface, channel)
    player = Replayer(bus, frames, speed=speed, loop=loop)
    t = time.perf_counter()
    player.start()
    try:
        while not player.done.wait(0.2):
            pass
    except KeyboardInterrupt:
        player.stop()
        player.join(timeout=2.0)
    finally:
        bus.shutdown()
    out.print(f"replayed {player.sent} frames of {log} in {time.perf_counter() - t:.2f} s "
              f"(speed {speed:g}{', looped' if loop else ''})", markup=False)
    if player.error:
        raise InputError(player.error, channel="interface")


COMMANDS = {"replay": _replay_cmd}
"""The top-level commands of this module, registered by :mod:`contactpatch.cli`."""
