"""The receive-and-step loops of :class:`~contactpatch.live.engine.LiveEngine` (its module
docstring describes them): the wall-clock loop with its phase lock, and the bus-clock loop of
a replay."""

from __future__ import annotations

import math
import time

import numpy as np

from contactpatch.errors import InputError

__all__ = ["LiveError", "LoopMixin"]


class LiveError(InputError):
    """A bus or traffic problem that stops ``live`` (exit 2 at the command line)."""


class LoopMixin:
    """The loops; the engine supplies ``step``, ``on_frame``, ``flush``, ``summary``."""

    # -- the loop -----------------------------------------------------------------------------
    def run(self, bus, duration: float | None = None, stop=None,
            t0: float | None = None) -> dict:
        """Receive and estimate until ``duration`` [s of bus time], ``stop`` is set, or an error.

        Parameters
        ----------
        bus : can.BusABC
            An open bus.
        duration : float or None [s]
            Bus time to run (None: until stopped).
        stop : threading.Event or None
            Set to stop (e.g. the replay's end, Ctrl-C).
        t0 : float or None [s]
            ``time.perf_counter`` of bus time 0 (a replay's first frame); default now.

        Returns
        -------
        dict
            :meth:`summary`.

        Raises
        ------
        LiveError
            A bus error, or no mapped frame within ``no_match_s``.
        """
        import can

        c = self.config
        if c.clock == "bus":
            return self._run_bus_clock(bus, duration, stop)
        t0 = time.perf_counter() if t0 is None else t0
        wall0 = time.time() - (time.perf_counter() - t0)
        self.t_start_wall = wall0
        k = 0
        next_tick = t0
        n_steps = None if duration is None else int(math.floor(duration * c.rate_hz + 1e-9)) + 1
        try:
            while True:
                now = time.perf_counter()
                if now >= next_tick:
                    late = now - next_tick
                    self.max_late_s = max(self.max_late_s, late)
                    self.step(k, now)
                    k += 1
                    if k % self._n_rows == 0 and c.phase_lock:
                        self._lock_phase()
                    next_tick = t0 + (k * self.dt + self.offset) / c.speed
                    if time.perf_counter() > next_tick:
                        self.overruns += 1
                    if n_steps is not None and k >= n_steps or stop is not None and \
                            stop.is_set():
                        break
                    if k * self.dt > c.no_match_s and not self.frames.any():
                        raise LiveError(self._no_match_text())
                    continue
                try:
                    msg = bus.recv(timeout=next_tick - now)
                except (can.CanError, OSError) as exc:   # an unplugged adapter: OSError
                    raise LiveError(f"bus error: {exc}", channel="interface") from None
                if msg is None:
                    continue
                arrival_wall = msg.timestamp if 0.0 <= time.time() - msg.timestamp < 1.0 \
                    else time.time()
                arrival = t0 + (arrival_wall - wall0)
                self.on_frame(msg, (arrival - t0) * c.speed, arrival)
        except KeyboardInterrupt:
            self.interrupted = True     # Ctrl-C: a normal end, the summary follows
        finally:
            self.flush()
        return self.summary()

    def _run_bus_clock(self, bus, duration: float | None, stop) -> dict:
        """The loop of ``clock="bus"``: step ``k`` runs as soon as a frame stamped after
        ``t_k`` arrives (every frame up to ``t_k`` is in), so the steps see exactly the frames
        of their instant whatever the load of the machine."""
        import can

        c = self.config
        k = 0
        ts0 = None
        n_steps = None if duration is None else int(math.floor(duration * c.rate_hz + 1e-9)) + 1
        started = time.perf_counter()
        try:
            while n_steps is None or k < n_steps:
                try:
                    msg = bus.recv(timeout=0.05)
                except (can.CanError, OSError) as exc:   # an unplugged adapter: OSError
                    raise LiveError(f"bus error: {exc}", channel="interface") from None
                now = time.perf_counter()
                if msg is None:
                    if stop is not None and stop.is_set():
                        break
                    if ts0 is None and now - started > c.no_match_s / c.speed:
                        raise LiveError(self._no_match_text())
                    continue
                if ts0 is None:
                    ts0 = msg.timestamp
                t_bus = msg.timestamp - ts0
                while k * self.dt < t_bus - 1e-9 and (n_steps is None or k < n_steps):
                    self.step(k, time.perf_counter())
                    k += 1
                    if k * self.dt > c.no_match_s and not self.frames.any():
                        raise LiveError(self._no_match_text())
                if n_steps is not None and k >= n_steps:
                    break               # a frame after the last instant
                self.on_frame(msg, t_bus, now)
            if n_steps is None:   # the frames after the last instant
                self.step(k, time.perf_counter())
        except KeyboardInterrupt:
            self.interrupted = True
        finally:
            self.flush()
        return self.summary()

    def _lock_phase(self) -> None:
        """Move the task instants to ``phase_margin_s`` after the usual arrival of the lead
        message (the wheel speeds), from the last second's arrivals (module docstring)."""
        times = np.asarray(self._lead_times)
        self._lead_times = []
        if times.size < 10:
            return
        ang = 2.0 * np.pi * np.mod(times, self.dt) / self.dt
        z = np.exp(1j * ang).mean()
        if abs(z) < 0.5:            # no dominant phase: arrivals spread over the period
            return
        phase = (np.angle(z) % (2.0 * np.pi)) * self.dt / (2.0 * np.pi)
        # late arrivals (jitter of the sender and of this process): wait for 90 % of them
        dev = (np.mod(times, self.dt) - phase + 0.5 * self.dt) % self.dt - 0.5 * self.dt
        margin = min(max(float(np.quantile(dev, 0.9)), 0.0)
                     + self.config.phase_margin_s * self.config.speed, 0.5 * self.dt)
        target = phase + margin
        shift = (target - self.offset + 0.5 * self.dt) % self.dt - 0.5 * self.dt
        self.offset += shift
        self.phase_shifts += 1

    def _no_match_text(self) -> str:
        want = ", ".join(f"{m.name} (0x{m.frame_id:X})" for m in self.decoder.messages)
        seen = ", ".join(f"0x{i:X} x{n}" for i, n in self.frames_unmapped.most_common(8))
        got = f"frames seen: {seen}" if seen else "no frame at all"
        return (f"no frame of the mapped messages {want} within {self.config.no_match_s:g} s "
                f"({got}): does the DBC match the bus, and is it the right channel?")

    def summary(self) -> dict:
        """Rates, gaps, overruns and latencies so far.

        Returns
        -------
        dict
            ``steps``, ``duration_s`` [s bus time], ``rates_hz`` per message [Hz],
            ``frames``, ``unmapped_frames``, ``error_frames``, ``stale_events`` and
            ``stale_steps`` per message, ``overruns``, ``max_late_s`` [s],
            ``latency_s`` (``p50``, ``p99``, ``max``; frame arrival to estimate),
            ``compute_s`` (the same of one step's computation), ``timeouts_s``,
            ``missing_frames`` per message (holes in its sequence: each gap between two
            frames counts its whole cycles less one), ``speed_reacquired`` (silences after which the
            speed was valid again, on free wheels),
            ``radius_scale`` (the speed estimator's wheel-radius calibration, FL FR RL RR [-];
            empty without the speed family).
        """
        dur = self.steps * self.dt
        lat = np.concatenate(self.latencies) if self.latencies else np.zeros(0)
        comp = np.asarray(self.compute)

        def pct(a):
            if a.size == 0:
                return {"p50": None, "p99": None, "max": None, "n": 0}
            return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)),
                    "max": float(a.max()), "n": int(a.size)}
        return {
            "steps": self.steps, "rate_hz": self.config.rate_hz, "duration_s": dur,
            "speed": self.config.speed, "clock": self.config.clock, "what": self.what,
            "interrupted": self.interrupted,
            "frames": {m: int(n) for m, n in zip(self.messages, self.frames, strict=True)},
            "rates_hz": {m: (float(n) / dur if dur > 0 else 0.0)
                         for m, n in zip(self.messages, self.frames, strict=True)},
            "unmapped_frames": int(sum(self.frames_unmapped.values())),
            "error_frames": self.error_frames,
            "missing_frames": {m: int(n) for m, n in zip(self.messages, self.missing,
                                                         strict=True)},
            "stale_events": dict(self.stale_events), "stale_steps": dict(self.gaps),
            "overruns": self.overruns, "max_late_s": self.max_late_s,
            "phase_offset_s": self.offset, "phase_shifts": self.phase_shifts,
            "speed_reacquired": self.reacquired,
            "latency_s": pct(lat), "compute_s": pct(comp),
            "timeouts_s": dict(zip(self.messages, map(float, self.timeouts()), strict=True)),
            "radius_scale": ([] if self._speed is None else
                             (self._speed.radius / self.vehicle.rw).tolist()),
        }
