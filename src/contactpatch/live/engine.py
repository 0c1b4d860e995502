"""The online loop: frames from a bus, estimators at a fixed task rate on the latest values.

One thread does everything, so nothing is locked: it waits on ``bus.recv`` until the next
task instant, decodes each frame as it arrives (:mod:`contactpatch.live.decode`) into the
latest value of its columns and the arrival time of its message, and at each task instant
``t_k = k / rate_hz`` (bus time; wall time divided by ``speed`` for a scaled replay) runs the
estimators once on the latest values:

* **age and timeout.** Each message's age is ``t_k`` minus the arrival of its last frame. A
  message older than its timeout, ``timeout_factor`` times its cycle (the DBC's
  ``GenMsgCycleTime``, else the median period seen, else :data:`DEFAULT_TIMEOUT_S`), and at
  least two task periods, is stale: its columns go to the estimators as missing (NaN), which
  they hold and flag, and every family that reads it is not valid with the reason
  (``live_reason_<family>``, e.g. ``stale ESC_WheelSpeeds (0.214 s > 0.030 s)``) until a
  frame arrives again.
* **latency.** For every frame, from its arrival (the bus's receive timestamp) to the end of
  the task step that first uses it: p50 and p99 in the summary and the output metadata. It
  includes the wait for the next task instant (up to one period, by design of a fixed-rate
  task) and the step's own computation (``live_compute_s``), reported apart.
* **phase.** With ``phase_lock`` (the default) the task instants keep their period but move,
  once a second, to ``phase_margin_s`` after the usual arrival phase of the lead message (the
  one carrying the wheel speeds; circular mean of the last second's arrivals, used when they
  cluster), plus the 90th percentile of their lateness against that phase: a fresh
  wheel-speed frame is used within a fraction of a millisecond instead of waiting up to one
  period. Between two steps where the phase moves, the interval differs
  from ``1/rate_hz`` by less than half a period (the ``t`` column shows it).
* **overruns.** A step that ends after the next task instant is an overrun; the loop then
  runs the missed steps back to back (the estimators' sample time stays ``1/rate_hz``).
* **bus clock.** With ``clock="bus"`` (a replay whose frames keep their log timestamps) the
  task instants follow the frames' timestamps instead of the computer's clock: step ``k``
  runs when the first frame stamped after ``t_k`` arrives. The steps then see exactly the
  frames up to their instant, independently of the machine's load and of the replay speed;
  the latency still counts from the wall-clock arrival.
* **no matching traffic.** No mapped frame within ``no_match_s`` of the start is an error
  (:class:`LiveError`, exit 2 at the command line) naming the identifiers seen.

Families: speed (:class:`~contactpatch.estimators.speed.SpeedEstimator`), forces
(:class:`~contactpatch.estimators.forces.ForceEstimator`), friction
(:mod:`contactpatch.live.friction`, which needs the other two); their ``step`` faces, unchanged.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import Counter
from dataclasses import dataclass

import numpy as np

from contactpatch.conventions import WHEELS, wheel_channels
from contactpatch.errors import InputError
from contactpatch.estimators.forces import DEFAULT_CONFIG as FORCE_DEFAULT
from contactpatch.estimators.forces import REQUIRED as FORCE_REQUIRED
from contactpatch.estimators.forces import ForceEstimator
from contactpatch.estimators.speed import SpeedEstimator
from contactpatch.estimators.speed import config_for_log as speed_config_for_log
from contactpatch.live.decode import LiveDecoder
from contactpatch.live.friction import OnlineFriction
from contactpatch.live.loop import LiveError, LoopMixin
from contactpatch.vehicle.params import VehicleParams, load_vehicle

__all__ = ["LiveConfig", "LiveEngine", "LiveError", "FAMILIES", "DEFAULT_TIMEOUT_S"]

FAMILIES = ("speed", "forces", "friction")
"""Estimator families of ``live --what``."""

WARM_S = 1.2
"""[s] Synthetic run before the start (:meth:`LiveEngine._warm`)."""

DEFAULT_TIMEOUT_S = 0.1
"""[s] Timeout of a message whose cycle is neither in the DBC nor measured yet."""

SETTLE_S = 0.25
"""[s] After a silence of the accelerometer's message every family stays not valid this long
once it is back; the speed (and slip, friction) until the wheels have rolled free this long
(docs/live.md, "After a silence")."""

FREE_TORQUE_NM = 50.0
"""[N m] Brake and drive torque below which a wheel rolls free (the friction events'
``brake_on``): its speed is then the vehicle's."""

_SPEED_IN = (*wheel_channels("omega"), "ax", "yaw_rate", "steer_angle",
             *wheel_channels("brake_torque"), *wheel_channels("drive_torque"))
_FAMILY_NEEDS = {"speed": _SPEED_IN, "forces": tuple(FORCE_REQUIRED),
                 "friction": (*_SPEED_IN, *FORCE_REQUIRED)}


@dataclass(frozen=True)
class LiveConfig:
    """Settings of the online loop.

    Parameters
    ----------
    rate_hz : float [Hz]
        Task rate (the estimators' sample rate).
    what : tuple of str
        Families to run (friction adds speed and forces, whose outputs it uses).
    timeout_factor : float [-]
        A message is stale after this many cycles without a frame.
    no_match_s : float [s]
        No mapped frame within this time of the start: :class:`LiveError`.
    speed : float [-]
        Time scale of a replayed bus (bus time = wall time x speed); 1 on a real bus.
    compensate : bool
        The ESC's compensations in the estimators (production-profile sensors).
    phase_lock : bool
        Move the task instants to just after the lead message's arrivals (module docstring).
    phase_margin_s : float [s of wall time]
        How long after the lead message's usual arrival a task step starts.
    clock : {"wall", "bus"}
        What sets the task instants: the computer's clock (a live bus), or the frames' own
        timestamps (a replay whose frames carry their log times: module docstring).
    """

    rate_hz: float = 200.0
    what: tuple = FAMILIES
    timeout_factor: float = 3.0
    no_match_s: float = 2.0
    speed: float = 1.0
    compensate: bool = False
    phase_lock: bool = True
    phase_margin_s: float = 3e-4
    clock: str = "wall"


class LiveEngine(LoopMixin):
    """Estimators on live frames (module docstring).

    Parameters
    ----------
    decoder : LiveDecoder
        DBC and channel map.
    vehicle : VehicleParams, optional
        The parameters the estimators believe (default sedan).
    config : LiveConfig, optional
        Loop settings.
    sink : callable, optional
        ``sink(block)`` with a dict of column -> array, every second of task steps and at the
        end (:mod:`contactpatch.live.writer`).

    Raises
    ------
    InputError
        When a family asked for lacks a channel it needs in the channel map.
    """

    def __init__(self, decoder: LiveDecoder, vehicle: VehicleParams | None = None,
                 config: LiveConfig | None = None, sink=None):
        self.config = c = config or LiveConfig()
        if c.clock not in ("wall", "bus"):
            raise InputError(f"--clock: wall or bus, got {c.clock!r}", channel="clock")
        if not (math.isfinite(c.timeout_factor) and c.timeout_factor >= 1.0):
            raise InputError("--timeout-factor must be a finite number of cycles >= 1, got "
                             f"{c.timeout_factor}", channel="timeout-factor")
        if not (c.rate_hz > 0 and math.isfinite(c.rate_hz)):
            raise InputError(f"--rate must be a positive number of Hz, got {c.rate_hz}",
                             channel="rate")
        what = set(c.what)
        unknown = what - set(FAMILIES)
        if unknown:
            raise InputError(f"--what: unknown family {sorted(unknown)[0]!r}; choose from "
                             f"{', '.join(FAMILIES)}", channel="what")
        if "friction" in what:
            what |= {"speed", "forces"}
        self.what = [f for f in FAMILIES if f in what]
        self.decoder = decoder
        self.vehicle = vehicle or load_vehicle()
        self.dt = 1.0 / c.rate_hz
        self.sink = sink
        self.columns = list(decoder.columns)
        self._col = {name: j for j, name in enumerate(self.columns)}
        for fam in self.what:
            need = ("omega_fl", "omega_fr", "omega_rl", "omega_rr") if fam == "speed" else \
                _FAMILY_NEEDS[fam]
            missing = [x for x in need if x not in self._col]
            if missing and fam != "friction":
                raise InputError(f"--what {fam} needs channel(s) {', '.join(missing)}, which "
                                 "the channel map does not give", file=decoder.cmap.path,
                                 channel=missing[0])
        self.messages = [m.name for m in decoder.messages]
        self._msg_index = {name: i for i, name in enumerate(self.messages)}
        self._msg_of_col = np.array([self._msg_index[decoder.message_of[col]]
                                     for col in self.columns])
        cyc = [m.cycle_s for m in decoder.messages]
        self._cycle = np.array([np.nan if x is None else x for x in cyc])
        self._family_msgs = {f: sorted({self._msg_of_col[self._col[x]]
                                        for x in _FAMILY_NEEDS[f] if x in self._col})
                             for f in self.what}
        self.values = np.full(len(self.columns), np.nan)
        self._tmo = None
        self.offset = 0.0               # phase of the task instants [s of bus time]
        self._lead = self._msg_index[decoder.message_of["omega_fl"]] \
            if "omega_fl" in self._col else 0
        self._lead_times: list[float] = []
        self._last = np.full(len(self.messages), -np.inf)   # bus time of the last frame
        self._periods = [[] for _ in self.messages]
        self.frames = np.zeros(len(self.messages), np.int64)
        self.missing = np.zeros(len(self.messages), np.int64)
        self.frames_unmapped: Counter = Counter()
        self.error_frames = 0
        self.overruns = 0
        self.max_late_s = 0.0
        self.steps = 0
        self.interrupted = False
        self.phase_shifts = 0
        self.latencies: list[np.ndarray] = []
        self.compute: list[float] = []
        self._pending: list[float] = []
        self._make_estimators()
        self._layout()
        self._last_reason: dict = {}
        self.gaps: Counter = Counter()      # message -> steps stale
        self._stale_prev = np.zeros(len(self.messages), bool)
        self.stale_events: Counter = Counter()
        self.reacquired = 0
        self._settle_until, self._blind, self._free_steps = -1, False, 0
        self._seen_prev = np.zeros(len(self.messages), bool)
        # the message whose silence leaves the speed unobservable: the accelerometer's (the
        # estimator dead-reckons through a wheel-speed gap with it), else the wheel speeds'
        self._dr_msgs = [self._msg_of_col[self._col["ax"]]] if "ax" in self._col else \
            sorted(set(self._wheel_msgs_of()))
        self._warm()

    def _warm(self) -> None:
        """WARM_S of steps on synthetic inputs (a noisy steady run), then fresh estimators:
        the kernels, and the once-only work of the first seconds (the force estimator's
        choice of its wheel filter), are loaded before the clock starts, not in a task
        step."""
        rng = np.random.default_rng(0)
        base = np.zeros(len(self.columns))
        for name, j in self._col.items():
            base[j] = 25.0 / self.vehicle.rw if name.startswith("omega_") else 0.0
        self._last[:] = 0.0
        sink, self.sink = self.sink, None
        for k in range(int(WARM_S * self.config.rate_hz)):
            self.values[:] = base + 0.05 * rng.standard_normal(base.size)
            self._last[:] = k * self.dt
            self.step(k, time.perf_counter())
        if self._friction is not None:    # its kernel runs only in braking: load it now
            self._friction.warm()
        self.values[:] = np.nan
        self._last[:] = -np.inf
        self.latencies, self._pending = [], []
        self.sink = sink
        self._make_estimators()
        self._r, self.steps, self.compute = 0, 0, []
        self._reasons = {f: [] for f in self.what}
        self.gaps.clear()
        self.missing[:] = 0
        self.stale_events.clear()
        self._stale_prev[:] = False
        self.reacquired, self._settle_until, self._blind, self._free_steps = 0, -1, False, 0
        self._seen_prev[:] = False

    # -- estimators ---------------------------------------------------------------------------
    def _make_estimators(self) -> None:
        c = self.config
        self._speed = self._force = self._friction = None
        if "speed" in self.what:
            # the offline tuning for the same sensors (production: the ABS mode, docs/speed_abs.md)
            self._speed = SpeedEstimator(self.vehicle, speed_config_for_log(
                None, self.vehicle, c.compensate), dt=self.dt, has_ax="ax" in self._col)
        if "forces" in self.what:
            cfg = dataclasses.replace(FORCE_DEFAULT, compensate_attitude=True,
                                      learn_offsets=True) if c.compensate else FORCE_DEFAULT
            self._force = ForceEstimator(self.vehicle, cfg, dt=self.dt)
        if "friction" in self.what:
            self._friction = OnlineFriction()
        self._wheel_msgs = np.array([self._msg_index[self.decoder.message_of[f"omega_{w}"]]
                                     if f"omega_{w}" in self._col else self._lead
                                     for w in WHEELS])
        self._wheel_frames_seen = np.full(4, -1, np.int64)
        self._kappa_held, self._kappa_sd_held = np.zeros(4), np.zeros(4)

    def _slip_at_frames(self, sp, stale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per wheel, the slip of the step that first used its newest wheel-speed frame.

        A wheel's slip ``omega R / v - 1`` is known at its frames only: a step between two
        frames holds omega while v_hat moves on, which makes a spurious slip of
        ``-a tau / v`` (a = dv/dt, tau = the frame's age; braking at 8 m/s^2, a 10 ms cycle
        and 10 m/s: +0.8 %, a saw-tooth at the task rate against the frame rate). So the
        slip and its sd are taken at the step that first used a new frame of the wheel's
        message and held until the next (or while the message is stale or before its first
        frame: then the estimator's own, flagged, values).
        """
        n = self.frames[self._wheel_msgs]
        fresh = (n != self._wheel_frames_seen) | stale[self._wheel_msgs] | (n == 0)
        self._wheel_frames_seen = n
        self._kappa_held[fresh] = sp.kappa[fresh]
        self._kappa_sd_held[fresh] = sp.kappa_sd[fresh]
        return self._kappa_held, self._kappa_sd_held

    def _wheel_msgs_of(self) -> list:
        return [self._msg_index[self.decoder.message_of[f"omega_{w}"]] for w in WHEELS
                if f"omega_{w}" in self._col]

    def _after_silence(self, k: int, stale: np.ndarray, seen: np.ndarray) -> None:
        """After a silence of the dead-reckoning input (docs/live.md, "After a silence"): the
        held speed is out of date by what the car did meanwhile, and under braking the wheels
        (all slipping) cannot tell it: it would come back valid and wrong. So every family
        settles for SETTLE_S once the frames are back, and the speed stays not valid
        ("blind") until the wheels have rolled free (brake and drive torques below
        FREE_TORQUE_NM) for SETTLE_S: the estimator, which kept its state and its learnt
        calibration, has then re-acquired the speed from them (a fresh estimator would lose
        that calibration: measured 0.46 m/s off offline in the braking that followed)."""
        back = self._stale_prev & ~stale & self._seen_prev    # not the first frame
        self._seen_prev = seen
        if back[self._dr_msgs].any():
            self._blind, self._free_steps = self._speed is not None, 0
            self._settle_until = k + int(round(SETTLE_S / self.dt))
        if not self._blind:
            return
        v = self.values
        tq = [v[self._col[c]] for c in (*wheel_channels("brake_torque"),
                                        *wheel_channels("drive_torque")) if c in self._col]
        # a message never seen (a torque the bus does not carry) does not hold it up
        free = not (stale & seen).any() and all(abs(x) < FREE_TORQUE_NM for x in tq
                                                if math.isfinite(x))
        self._free_steps = self._free_steps + 1 if free else 0
        if self._free_steps >= int(round(SETTLE_S / self.dt)):
            self._blind = False
            self.reacquired += 1
            self._settle_until = k + int(round(SETTLE_S / self.dt))

    # -- timeouts -----------------------------------------------------------------------------
    def timeouts(self) -> np.ndarray:
        """Per message, the age beyond which it is stale [s] (module docstring).

        Returns
        -------
        numpy.ndarray, shape (n_messages,) [s]
            ``max(timeout_factor * cycle, 2 / rate_hz)``.
        """
        out = np.empty(len(self.messages))
        for i, cyc in enumerate(self._cycle):
            if not np.isfinite(cyc):
                p = self._periods[i]
                cyc = float(np.median(p)) if len(p) >= 5 else DEFAULT_TIMEOUT_S / \
                    self.config.timeout_factor
            out[i] = max(self.config.timeout_factor * cyc, 2.0 * self.dt)
        return out

    # -- frames -------------------------------------------------------------------------------
    def on_frame(self, msg, t_bus: float, arrival: float) -> None:
        """Take one received frame.

        Parameters
        ----------
        msg : can.Message
            The frame.
        t_bus : float [s]
            Its arrival in bus time (since the start).
        arrival : float [s]
            Its arrival on the ``time.perf_counter`` clock (for the latency).
        """
        if msg.is_error_frame:
            self.error_frames += 1
            return
        if msg.is_remote_frame:
            return
        dec, vals = self.decoder.decode(msg.arbitration_id, msg.is_extended_id, msg.data)
        if dec is None:
            if len(self.frames_unmapped) < 64 or msg.arbitration_id in self.frames_unmapped:
                self.frames_unmapped[msg.arbitration_id] += 1
            return
        i = self._msg_index[dec.name]
        if self.frames[i]:
            gap = t_bus - self._last[i]
            if len(self._periods[i]) < 50:
                self._periods[i].append(gap)
            cyc = self._cycle[i] if self._cycle[i] > 0 else self._tmo[i] / \
                self.config.timeout_factor if self._tmo is not None else 0.0
            if cyc > 0:
                self.missing[i] += max(int(round(gap / cyc)) - 1, 0)
        self.frames[i] += 1
        self._last[i] = t_bus
        if i == self._lead and len(self._lead_times) < 400:
            self._lead_times.append(t_bus)
        col = self._col
        for name, v in vals:
            self.values[col[name]] = v
        self._pending.append(arrival)

    # -- output layout ------------------------------------------------------------------------
    def _layout(self) -> None:
        """Column names of the output and their slots in the block of one second."""
        w4 = list(WHEELS)
        names = ["t", *self.columns, *(f"age_{m}" for m in self.messages)]
        self._slot: dict[str, int] = {}

        def group(key, cols):
            self._slot[key] = len(names)
            names.extend(cols)
        if "speed" in self.what:
            group("speed", ["est_vx", "est_vx_sd", *(f"est_kappa_{w}" for w in w4),
                            *(f"est_kappa_{w}_sd" for w in w4), "est_speed_valid",
                            *(f"qual_omega_{w}" for w in w4)])
        if "forces" in self.what:
            group("forces", [*(f"est_fx_{w}" for w in w4), *(f"est_fx_{w}_sd" for w in w4),
                             *(f"est_fy_{w}" for w in w4), *(f"est_fz_{w}" for w in w4),
                             "est_fy_front", "est_fy_rear", "est_fy_front_sd",
                             "est_fy_rear_sd", "est_forces_valid"])
        if "friction" in self.what:
            group("friction", [*(f"est_slip_peak_{w}" for w in w4),
                               *(f"est_mu_peak_{w}" for w in w4),
                               *(f"est_slip_peak_{w}_sd" for w in w4),
                               *(f"est_mu_peak_{w}_sd" for w in w4),
                               *(f"est_friction_valid_{w}" for w in w4)])
        group("valid", [f"live_valid_{f}" for f in self.what])
        group("compute", ["live_compute_s"])
        self.names = names
        self._ints = {j for j, n in enumerate(names) if n.startswith(
            ("qual_", "live_valid_")) or n.endswith("_valid") or "friction_valid" in n}
        self._n_rows = max(int(round(self.config.rate_hz)), 1)
        self._block = np.zeros((self._n_rows, len(names)))
        self._reasons = {f: [] for f in self.what}
        self._r = 0
        n_in = len(self.columns)
        self._pad = np.zeros(n_in + 1)          # inputs, and a 0 for an unmapped channel
        col = self._col

        def idx(names_):
            return np.array([col.get(n, n_in) for n in names_])
        self._ix_speed = idx([*wheel_channels("omega"), "ax", "yaw_rate", "steer_angle",
                              *wheel_channels("brake_torque"), *wheel_channels("drive_torque")])
        self._ix_force = idx(FORCE_REQUIRED)
        self._ix_brake = idx(wheel_channels("brake_torque"))

    @property
    def last_row(self) -> dict:
        """The last task step's output as a dict (for the terminal view)."""
        r = (self._r - 1) % self._n_rows
        if self.steps == 0:
            return {}
        row = dict(zip(self.names, self._block[r].tolist(), strict=True))
        for f in self.what:
            rs = self._reasons[f]
            row[f"live_reason_{f}"] = rs[-1] if rs else self._last_reason.get(f, "")
        return row

    # -- one task step ------------------------------------------------------------------------
    def step(self, k: int, started: float) -> None:
        """Run the estimators once at task instant ``k`` (module docstring).

        Parameters
        ----------
        k : int [-]
            Step number; its time is ``k / rate_hz`` [s] of bus time.
        started : float [s]
            ``time.perf_counter`` when the step started (for its computation time).
        """
        t = k * self.dt + self.offset
        ages = t - self._last
        if k % 200 == 0 or self._tmo is None:
            self._tmo = self.timeouts()
        stale = ages > self._tmo
        seen = self.frames > 0
        if stale.any():
            self.gaps.update(self.messages[i] for i in np.flatnonzero(stale & seen))
            for i in np.flatnonzero(stale & ~self._stale_prev & seen):
                self.stale_events[self.messages[i]] += 1
        self._after_silence(k, stale, seen)
        self._stale_prev = stale
        x = self._pad
        n_in = len(self.columns)
        x[:n_in] = self.values
        x[:n_in][stale[self._msg_of_col]] = np.nan
        row = self._block[self._r]
        row[0] = t
        row[1:1 + n_in] = np.where(seen[self._msg_of_col], self.values, 0.0)  # never NaN
        row[1 + n_in:1 + n_in + len(ages)] = np.where(seen, ages, t)
        reasons = {f: self._reason(f, stale, ages) for f in self.what}
        sp = fo = fr = None
        if self._speed is not None:
            u = x[self._ix_speed]
            sp = self._speed.step(u[0:4], u[4], u[5], u[6], u[7:11], u[11:15])
            j = self._slot["speed"]
            row[j], row[j + 1] = sp.vx, sp.vx_sd
            kappa, kappa_sd = self._slip_at_frames(sp, stale)
            row[j + 2:j + 6], row[j + 6:j + 10] = kappa, kappa_sd
            row[j + 10] = sp.valid
            row[j + 11:j + 15] = sp.qual
        if self._force is not None:
            fo = self._force.step(dict(zip(FORCE_REQUIRED, x[self._ix_force].tolist(),
                                           strict=True)))
            j = self._slot["forces"]
            row[j:j + 4], row[j + 4:j + 8] = fo.fx, fo.fx_sd
            row[j + 8:j + 12], row[j + 12:j + 16] = fo.fy, fo.fz
            row[j + 16:j + 18], row[j + 18:j + 20] = fo.fy_axle, fo.fy_axle_sd
            row[j + 20] = fo.valid
        if self._friction is not None:
            ok = not reasons["friction"] and sp.valid and fo.valid
            fr = self._friction.step(-kappa, -fo.fx / np.maximum(fo.fz, 1.0),
                                     x[self._ix_brake], sp.vx, ok)
            j = self._slot["friction"]
            row[j:j + 20] = fr.T.ravel()
        # friction: valid only with an identified peak on some wheel (valid 2 or held 3)
        est_ok = {"speed": sp is not None and sp.valid, "forces": fo is not None and fo.valid,
                  "friction": fr is not None and bool(np.isin(fr[:, 4], (2, 3)).any())}
        j = self._slot["valid"]
        for i, f in enumerate(self.what):
            if not reasons[f] and not est_ok[f]:
                reasons[f] = "no friction peak identified" if f == "friction" else \
                    "estimator: input missing or starting"
            if not reasons[f] and self._blind and f != "forces":
                reasons[f] = "speed not observable since a silence: waiting for free wheels"
            if not reasons[f] and k < self._settle_until:
                reasons[f] = "settling after a silence"
            row[j + i] = not reasons[f]
            self._reasons[f].append(reasons[f])
        done = time.perf_counter()
        if self._pending:
            self.latencies.append(done - np.asarray(self._pending))
            self._pending = []
        row[self._slot["compute"]] = done - started
        self.compute.append(done - started)
        self.steps += 1
        self._r += 1
        if self._r == self._n_rows:
            self.flush()

    def _reason(self, family: str, stale: np.ndarray, ages: np.ndarray) -> str:
        tmo = self._tmo
        parts = []
        for i in self._family_msgs[family]:
            if stale[i]:
                name = self.messages[i]
                parts.append(f"no frame of {name} yet" if not self.frames[i] else
                             f"stale {name} ({ages[i]:.3f} s > {tmo[i]:.3f} s)")
        return "; ".join(parts)

    def empty_block(self) -> dict:
        """A block of no rows with the output's columns and types (the writer's first, so
        that the file is a valid Parquet table before the first second of steps).

        Returns
        -------
        dict
            Column -> empty array (int8 for flags, float64, a pyarrow string array for the
            reasons).
        """
        import pyarrow as pa

        block = {name: np.zeros(0, np.int8 if j in self._ints else float)
                 for j, name in enumerate(self.names)}
        for f in self.what:
            block[f"live_reason_{f}"] = pa.array([], pa.string())
        return block

    def flush(self) -> None:
        """Hand the buffered task steps to the sink as one block (a Parquet row group)."""
        n = self._r
        if n == 0:
            return
        b = self._block[:n]
        block = {name: (b[:, j].astype(np.int8) if j in self._ints else b[:, j].copy())
                 for j, name in enumerate(self.names)}
        for f in self.what:
            block[f"live_reason_{f}"] = self._reasons[f]
            self._last_reason[f] = self._reasons[f][-1] if self._reasons[f] else ""
            self._reasons[f] = []
        self._r = 0
        if self.sink is not None:
            self.sink(block)
