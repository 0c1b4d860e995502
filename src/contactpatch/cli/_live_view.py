"""The terminal view of ``contactpatch live``: a rich Live table refreshed at most 10 times a
second, from its own thread (it reads the engine's last row and counters; it never runs in the
task loop). Shown only on a terminal."""

from __future__ import annotations

import threading

__all__ = ["LiveView"]

REFRESH_HZ = 10.0
"""[Hz] Largest refresh rate of the view."""


def peak_cells(row: dict, stem: str) -> list[str]:
    """Per wheel ``value+-2sd`` of a friction-peak column, only where a peak is identified
    (status 2 valid or 3 held); "-" otherwise (the fill value is no estimate).

    Parameters
    ----------
    row : dict
        The engine's last row.
    stem : str
        ``est_slip_peak`` (lambda* [-]) or ``est_mu_peak`` (mu* [-]).

    Returns
    -------
    list of str
        FL FR RL RR cells.
    """
    cells = []
    for w in ("fl", "fr", "rl", "rr"):
        st = row.get(f"est_friction_valid_{w}", 0)
        cells.append(f"{row[f'{stem}_{w}']:.3f}+-{2 * row[f'{stem}_{w}_sd']:.3f}"
                     if st in (2, 3) and f"{stem}_{w}" in row else "-")
    return cells


class LiveView:
    """Speed, slip per wheel, forces, friction-peak status, input rates, stale messages.

    Parameters
    ----------
    console : rich.console.Console
        Where to draw.
    stop : threading.Event
        Set when the run ends.
    """

    def __init__(self, console, stop: threading.Event):
        self.console, self.stop = console, stop
        self.engine = None
        self._live = None
        self._thread = None

    def attach(self, engine) -> None:
        """Start drawing ``engine`` (called once it exists).

        Parameters
        ----------
        engine : contactpatch.live.engine.LiveEngine
            The running engine.
        """
        from rich.live import Live

        self.engine = engine
        self._live = Live(self._render(), console=self.console, auto_refresh=False,
                          transient=False)
        self._live.start()
        self._thread = threading.Thread(target=self._loop, daemon=True, name="live-view")
        self._thread.start()

    def _loop(self) -> None:
        while not self.stop.wait(1.0 / REFRESH_HZ):
            self._live.update(self._render(), refresh=True)

    def _render(self):
        from rich.table import Table
        from rich.text import Text

        e = self.engine
        row = dict(e.last_row) if e is not None else {}
        t = Table(title=f"contactpatch live  t = {row.get('t', 0.0):.2f} s", expand=False)
        t.add_column("")

        def add(*cells):        # plain text: "[km/h]" is a unit, not rich markup
            t.add_row(*(Text(str(c)) for c in cells))
        for w in ("FL", "FR", "RL", "RR"):
            t.add_column(w, justify="right")

        def wheels(stem, fmt):
            return [fmt(row[f"{stem}_{w}"]) if f"{stem}_{w}" in row else "-"
                    for w in ("fl", "fr", "rl", "rr")]
        if "est_vx" in row:
            add("speed [km/h]", f"{3.6 * row['est_vx']:.1f}", "", "", "")
            add("slip kappa [%]", *wheels("est_kappa", lambda v: f"{100 * v:.1f}"))
        if "est_fx_fl" in row:
            add("Fx [kN]", *wheels("est_fx", lambda v: f"{v / 1000:.2f}"))
            add("Fy [kN]", *wheels("est_fy", lambda v: f"{v / 1000:.2f}"))
            add("Fz [kN]", *wheels("est_fz", lambda v: f"{v / 1000:.2f}"))
        if "est_mu_peak_fl" in row:
            names = {0: "none", 1: "init", 2: "valid", 3: "held", 4: "no peak", 5: "implaus."}
            add("friction status", *wheels("est_friction_valid",
                                                 lambda v: names.get(int(v), str(v))))
            add("lambda* (2 sd)", *peak_cells(row, "est_slip_peak"))
            add("mu* (2 sd)", *peak_cells(row, "est_mu_peak"))
        if e is not None:
            dur = max(e.steps * e.dt, 1e-9)
            for name, n in zip(e.messages, e.frames, strict=True):
                age = row.get(f"age_{name}", 0.0)
                tmo = e._tmo[e.messages.index(name)] if e._tmo is not None else float("nan")
                flag = "  LATE" if age > tmo else ""
                add(f"{name}", f"{n / dur:.0f} Hz", f"age {1000 * age:.0f} ms{flag}",
                    f"missing {int(e.missing[e.messages.index(name)])}", "")
            for f in e.what:
                reason = row.get(f"live_reason_{f}", "")
                if reason:
                    add(f"{f} not valid", reason[:60], "", "", "")
            add("overruns", str(e.overruns), "", "", "")
        return t

    def close(self) -> None:
        """Stop drawing."""
        self.stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        if self._live is not None:
            self._live.stop()
