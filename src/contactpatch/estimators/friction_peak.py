"""Friction-peak identification during braking: lambda* and mu* per wheel ([ST] §8.3,
docs/methods.md §E).

Friction model (Burckhardt 1993; Kiencke & Nielsen 2005), reported in this form::

    mu(lam) = th1*(1 - exp(-th2*lam)) - th3*lam,   lam* = ln(th1*th2/th3)/th2,
    mu* = mu(lam*)                                  (lam: braking slip [-], positive braking)

Methods (``FrictionPeakConfig.method``):

* ``"rls"`` (the default): the Burckhardt curve with a free slip offset,
  ``mu = a + b*exp(-th2*lam) - th3*lam`` (``lam* = ln(-th2*b/th3)/th2``, ``mu* = mu(lam*)``),
  linear in [a, b, th3] for fixed th2: a bank of 3-parameter RLS filters, one per th2 on a log
  grid, each carrying its exact recursive least-squares cost; the estimate is the filter of
  least cost refined by a parabola through the costs of its neighbours in log(th2) (variable
  projection done recursively). The offset absorbs a slip offset from a speed error exactly.
* ``"rls_burckhardt"``: the same bank on the plain Burckhardt model, regressors
  [1 - exp(-th2*lam), -lam] for [th1, th3] (docs/methods.md §E).
* ``"rls_rational"``: lam/mu = t0 + t1 lam + t2 lam^2 regressed as
  lam = t0 mu + t1 mu lam + t2 mu lam^2 (lam* = sqrt(t0/t2), mu* = 1/(t1 + 2 sqrt(t0 t2))).
* ``"rml_ml"``: ML initialisation (batch Levenberg-Marquardt on the first ``n_init`` samples,
  multi-started on the th2 grid), then recursive ML (Gauss-Newton RPEM) with projection onto
  th1 in [0.02, 2], th2 in [3, 400], th3 in [0, 1] ([ST] §8.3).

Per sample: lam*, mu*, their standard deviations (delta method on the parameter covariance scaled
by the residual variance) and a status (``STATUS``): 1 initialising (the first ``n_init`` samples),
2 valid, 4 no peak (the fitted curve has no peak inside (0, 1), or it lies beyond 3 x the largest
slip seen), 5 implausible (mu* outside [mu_seen/3, min(3 mu_seen, 2)]). A no-peak or implausible
estimate outputs a flagged lower bound with sd 1, never its extrapolation. On the log's rows
(:meth:`FrictionPeakResult.to_frame`): 0 no estimate yet (the fill 0 with sd ``FILL_SD`` = 1), 3
held (the final estimate of the last completed event, which was valid); a hold keeps the status of
what it holds. The est columns never contain NaN. Measurements behind these choices:
docs/notes/friction_peak.md.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pandas as pd

from contactpatch.conventions import WHEELS, wheel_channels
from contactpatch.errors import InputError
from contactpatch.estimators import _peak_kernels as _k
from contactpatch.estimators._friction_config import (
    _CODES,
    METHODS,
    OE_NOISE,
    STATUS,
    FrictionPeakConfig,
    FrictionPeakSample,
    OEConfig,
    PeakTrack,
    _check_config,
    _grid,
    _noise,
    min_event_samples,
)
from contactpatch.estimators._friction_filters import without_rejected
from contactpatch.estimators._friction_hold import FILL, FILL_SD, hold_tracks
from contactpatch.estimators._layout import plain
from contactpatch.estimators._peak_kernels import Out, Status
from contactpatch.estimators.friction_samples import (
    FrictionSampleConfig,
    FrictionSamples,
    compute_samples,
    sensor_lowpass_hz,
)
from contactpatch.io.columns import channel_matrix
from contactpatch.vehicle.params import VehicleParams, load_vehicle

__all__ = ["FILL", "FILL_SD", "METHODS", "STATUS", "EventResult", "FrictionPeakConfig",
           "FrictionPeakEstimator", "FrictionPeakResult", "FrictionPeakSample",
           "FrictionPeakEventState", "FrictionPeakState", "PeakTrack", "config_for_log",
           "estimate_friction_peak", "identify", "identify_log", "min_event_samples"]

_OUT = plain(Out)

def identify(lam, mu, config: FrictionPeakConfig | None = None) -> PeakTrack:
    """lambda*, mu* after each sample of one braking event (batch face).

    Parameters
    ----------
    lam : array_like, shape (n,) [-]
        Braking slip, positive braking; samples at 200 Hz in time order.
    mu : array_like, shape (n,) [-]
        Friction -Fx/Fz, positive braking.
    config : FrictionPeakConfig, optional
        Settings; default :class:`FrictionPeakConfig`.

    Returns
    -------
    PeakTrack
        The running estimates.

    Raises
    ------
    InputError
        lam and mu not 1-D of one length, or not finite.
    """
    config = _check_config(config)
    lam = np.ascontiguousarray(np.asarray(lam, dtype=float))
    mu = np.ascontiguousarray(np.asarray(mu, dtype=float))
    if lam.shape != mu.shape or lam.ndim != 1:
        raise InputError(f"lam and mu must be 1-D of one length, got {lam.shape}, {mu.shape}")
    if not (np.all(np.isfinite(lam)) and np.all(np.isfinite(mu))):
        raise InputError("friction samples contain NaN/inf", channel="lam/mu")
    if config.method == "oe":
        from contactpatch.estimators.friction_oe import identify_oe

        return identify_oe(lam, mu, None, config.oe, nmax=config.samples.pool_samples)
    grid = _grid(config)
    state = _k.new_state(len(grid), config.n_init)
    out = np.zeros((len(lam), _OUT.SIZE))
    _k.process(_CODES[config.method], grid, config.forgetting, config.n_init, config.p0,
               _noise(config), *state, lam, mu, out)
    return PeakTrack(out[:, _OUT.LAM].copy(), out[:, _OUT.MU].copy(),
                     out[:, _OUT.LAM_SD].copy(), out[:, _OUT.MU_SD].copy(),
                     out[:, _OUT.STATUS].astype(np.int8))


@dataclass(frozen=True)
class FrictionPeakEventState:
    """The identification's state inside one braking event (the stream's zi/zf).

    Taken from :attr:`FrictionPeakEstimator.state` and given back as ``state=`` (or assigned),
    the stream continues bit for bit as if it had not been interrupted.

    Parameters
    ----------
    arrays : tuple of numpy.ndarray [per slot, see :mod:`._peak_kernels`]
        The kernel's state arrays (th, pm, cost, buf, misc, acc; "oe": buf, par, misc, last).
    n_grid : int [-]
        Size of the lambda* grid (method "oe": of the event buffer) the state belongs to.
    """

    arrays: tuple
    n_grid: int

    def __post_init__(self) -> None:
        copies = []
        for a in self.arrays:
            c = np.array(a, dtype=float)
            c.setflags(write=False)
            copies.append(c)
        object.__setattr__(self, "arrays", tuple(copies))


class FrictionPeakEstimator:
    """Streaming face of :func:`identify`: :meth:`step` per 200 Hz sample of a braking event.

    Call :meth:`reset` at the start of every braking event. Same kernel as the batch face, so
    the numbers are identical.

    Parameters
    ----------
    vehicle : VehicleParams, optional
        Accepted for the common estimator shape; the event-level identification works on
        (lambda, mu) samples and does not use it.
    config : FrictionPeakConfig, optional
        Settings; default :class:`FrictionPeakConfig`.
    state : FrictionPeakEventState, optional
        Continue an event from a state taken from :attr:`state` (default: a new event).
    fz, speed : float, optional [N], [m/s]
        Method "oe": the event's mean load and speed (the floor, ``friction_oe.noise_floor``);
        default the mean static wheel load and 25 m/s.
    """

    def __init__(self, vehicle: VehicleParams | None = None,
                 config: FrictionPeakConfig | None = None,
                 state: FrictionPeakEventState | None = None,
                 fz: float | None = None, speed: float | None = None) -> None:
        if isinstance(vehicle, FrictionPeakConfig):
            raise TypeError("FrictionPeakEstimator(vehicle, config): pass the config as config=")
        self._config = _check_config(config)
        self._grid = _grid(self._config)
        self._noise = _noise(self._config)
        self._out = np.zeros((1, _OUT.SIZE))
        self._oe = self._config.method == "oe"
        if self._oe:    # the (lam, mu) face of the wheel-dynamics fit (friction_oe.py)
            from contactpatch.estimators import _peak_oe
            from contactpatch.estimators.friction_oe import _packed, noise_floor

            vp = load_vehicle() if vehicle is None else vehicle
            fz = vp.m * 9.80665 / 4.0 if fz is None else float(fz)
            floor = noise_floor(self._config.oe, vp.jw, vp.rw, fz, 1.0 / self._config.samples
                                .rate_hz, 25.0 if speed is None else float(speed))
            self._oe_k = _peak_oe
            self._oe_cfg = _packed(self._config.oe, floor)
            self._out = np.zeros((1, int(_peak_oe.OutOE.SIZE)))
            self._zero = np.zeros(1)
        self.reset()
        if state is not None:
            self.state = state

    @property
    def config(self) -> FrictionPeakConfig:
        """The settings."""
        return self._config

    @property
    def state(self) -> FrictionPeakEventState:
        """The state inside the current event (a copy); assigning one replaces it (copied)."""
        return FrictionPeakEventState(self._state, self._size())

    @state.setter
    def state(self, st: FrictionPeakEventState) -> None:
        if not isinstance(st, FrictionPeakEventState):
            raise TypeError(f"state must be a FrictionPeakEventState, not {type(st).__name__}")
        fresh = self._fresh()
        if st.n_grid != self._size() or any(
                a.shape != b.shape for a, b in zip(st.arrays, fresh, strict=True)):
            raise ValueError("state belongs to another configuration (grid or n_init differ)")
        self._state = tuple(np.array(a, dtype=float) for a in st.arrays)

    def _size(self) -> int:
        return self._config.samples.pool_samples if self._oe else len(self._grid)

    def _fresh(self):
        if self._oe:
            return self._oe_k.new_state(self._config.samples.pool_samples)
        return _k.new_state(len(self._grid), self._config.n_init)

    def reset(self) -> None:
        """Forget the current event."""
        self._state = self._fresh()

    def step(self, lam: float, mu: float) -> FrictionPeakSample:
        """One sample of the event.

        Parameters
        ----------
        lam : float [-]
            Braking slip, positive braking.
        mu : float [-]
            Friction -Fx/Fz, positive braking.

        Returns
        -------
        FrictionPeakSample
            The estimate after this sample.
        """
        c = self._config
        if self._oe:
            self._oe_k.process(self._oe_cfg, *self._state, np.array([float(lam)]),
                               np.array([float(mu)]), self._zero, self._out)
        else:
            _k.process(_CODES[c.method], self._grid, c.forgetting, c.n_init, c.p0, self._noise,
                       *self._state, np.array([float(lam)]), np.array([float(mu)]), self._out)
        r = self._out[0]
        return FrictionPeakSample(float(r[_OUT.LAM]), float(r[_OUT.MU]), float(r[_OUT.LAM_SD]),
                                  float(r[_OUT.MU_SD]), int(r[_OUT.STATUS]))


# ---------------------------------------------------------------------------------------------
# A whole log
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class EventResult:
    """One braking event of one wheel with its track.

    Parameters
    ----------
    wheel : int [-]
        0..3, FL FR RL RR.
    start, stop : int [samples]
        Decimated sample indices, ``start .. stop-1``.
    t0 : float [s]
        Event start time.
    abs_sample : int [samples]
        1-based sample count at which the slip first reaches ``abs_threshold`` (0 if never).
    reason : str
        Why the event ended (friction_samples.BrakingEvent).
    track : PeakTrack or None
        The running estimates (None when the event is too short: flagged, empty).
    """

    wheel: int
    start: int
    stop: int
    t0: float
    abs_sample: int
    reason: str
    track: PeakTrack | None

    @property
    def n(self) -> int:
        """Number of samples."""
        return self.stop - self.start


@dataclass(frozen=True, repr=False)
class FrictionPeakState:
    """The estimates held at the end of a log, per wheel; pass as ``state=`` to the next log.

    Parameters
    ----------
    values : numpy.ndarray, shape (4, 4) [-]
        Per wheel (FL FR RL RR): lambda*, mu*, sd lambda*, sd mu*.
    flags : numpy.ndarray of int8, shape (4,) [-]
        What each holds: 0 nothing, 3 a valid estimate, 4 no peak, 5 implausible.
    """

    values: np.ndarray
    flags: np.ndarray

    def __post_init__(self) -> None:
        v = np.array(self.values, dtype=float).reshape(4, 4)
        f = np.array(self.flags, dtype=np.int8).reshape(4)
        v.setflags(write=False)
        f.setflags(write=False)
        object.__setattr__(self, "values", v)
        object.__setattr__(self, "flags", f)

    def __repr__(self) -> str:
        return "FrictionPeakState(" + ", ".join(
            f"{w}: {STATUS.get(int(f), '?')} lam*={v[0]:.4g} mu*={v[1]:.4g}"
            for w, v, f in zip(WHEELS, self.values, self.flags, strict=True)) + ")"


@dataclass(frozen=True)
class FrictionPeakResult:
    """Friction samples, braking events and lambda*/mu* tracks of one log.

    Parameters
    ----------
    samples : FrictionSamples
        The decimated (lambda, mu) samples and the braking events.
    events : tuple of EventResult
        Every event with its track.
    config : FrictionPeakConfig
        The settings used.
    n_rows : int [rows], optional
        Number of rows of the input log (default: the samples' last row + 1).
    initial : FrictionPeakState, optional
        Estimates held from a previous log (shown until this log gives one).
    """

    samples: FrictionSamples
    events: tuple[EventResult, ...]
    config: FrictionPeakConfig
    n_rows: int | None = None
    initial: FrictionPeakState | None = None

    def _rows(self) -> int:
        if self.n_rows is not None:
            return int(self.n_rows)
        return int(self.samples.index[-1]) + 1 if len(self.samples.index) else 0

    @cached_property
    def _held(self):
        init = self.initial
        return hold_tracks(self.samples, self.events, self._rows(),
                           None if init is None else (init.values, init.flags))

    def to_frame(self) -> pd.DataFrame:
        """The est_ columns on the log's rows (each 200 Hz value held until the next).

        Returns
        -------
        pandas.DataFrame
            ``est_slip_peak_<w>``, ``est_mu_peak_<w>`` [-] with ``_sd``, and
            ``est_friction_valid_<w>`` (int8, ``STATUS``).
        """
        held, hflag = self._held[:2]
        n_rows = held.shape[0]
        names = [f"est_{stem}_{w}{sd}" for w in WHEELS
                 for stem, sd in (("slip_peak", ""), ("mu_peak", ""), ("slip_peak", "_sd"),
                                  ("mu_peak", "_sd"))]
        # one constructor call from a dict (inserting columns one by one costs ~0.3 ms each)
        flat = held.reshape(n_rows, 16)
        flags = hflag.astype(np.int8)
        bad = ~np.isfinite(flat).reshape(n_rows, 4, 4).all(axis=2)
        if bad.any():   # the contract: never NaN; a non-finite estimate is no estimate, flagged
            flat = flat.copy()
            for w in range(4):
                rows = bad[:, w]
                flat[rows, 4 * w:4 * w + 2] = FILL
                flat[rows, 4 * w + 2:4 * w + 4] = FILL_SD
                flags[rows, w] = Status.NONE
        cols = {name: flat[:, j] for j, name in enumerate(names)}
        for w, name in enumerate(WHEELS):
            cols[f"est_friction_valid_{name}"] = flags[:, w]
        return pd.DataFrame(cols)

    @property
    def state(self) -> FrictionPeakState:
        """The estimates held at the end of the log (what its last rows show)."""
        last, last_flag = self._held[2:]
        return FrictionPeakState(last, last_flag)


def identify_log(df: pd.DataFrame, vehicle: VehicleParams, speed: np.ndarray,
                 config: FrictionPeakConfig | None = None, radius: np.ndarray | None = None,
                 state: FrictionPeakState | None = None,
                 omega_qual: np.ndarray | None = None) -> FrictionPeakResult:
    """Friction samples, braking events and lambda*/mu* tracks of every wheel of one log.

    Parameters
    ----------
    df : pandas.DataFrame
        Log table: ``t`` [s], ``omega_<w>`` [rad/s], ``brake_torque_<w>`` [N m] required;
        ``drive_torque_<w>`` [N m], ``yaw_rate`` [rad/s], ``ax``, ``ay`` [m/s^2] (ISO 8855)
        optional (without ``ax`` the speed's derivative stands in, ``ay`` = 0).
    vehicle : VehicleParams
        The vehicle the estimator believes.
    speed : numpy.ndarray, shape (n,) [m/s]
        Vehicle speed, ISO 8855 x, from the chosen source.
    config : FrictionPeakConfig, optional
        Settings; default :class:`FrictionPeakConfig`.
    radius : numpy.ndarray, shape (4,), optional [m]
        Rolling radius per wheel; default ``vehicle.rw``.
    state : FrictionPeakState, optional
        Estimates held from a previous log (``result.state``).
    omega_qual : numpy.ndarray of int, shape (n, 4), optional [-]
        The speed guard's wheel-speed codes (``qual_omega_<w>``, 0 used; default the log's
        columns if any): a rejected sample is missing (bridged, never fitted).

    Returns
    -------
    FrictionPeakResult
        Samples, events, tracks; ``.to_frame()`` gives the est_ columns.

    Raises
    ------
    InputError
        A required channel is missing, or ``speed`` has not one value per row. Non-finite
        samples are not errors: they are missing, held over, and no estimate is updated from
        them (an event reaching one ends, reason "dropout").
    """
    config = _check_config(config)
    need = ["t", *wheel_channels("omega"), *wheel_channels("brake_torque")]
    missing = [c for c in need if c not in df.columns]
    if missing:
        raise InputError(f"friction estimator needs channel(s) {', '.join(missing)}",
                         channel=missing[0])
    names = ["t", "ax", "ay", "yaw_rate", *wheel_channels("omega"),
             *wheel_channels("brake_torque"), *wheel_channels("drive_torque")]
    a = channel_matrix(df, names, missing="zeros")
    t = a[:, 0]
    omega, brake, drive = without_rejected(df, a[:, 4:8], omega_qual), a[:, 8:12], a[:, 12:16]
    speed = np.asarray(speed, dtype=float)
    ax = a[:, 1] if "ax" in df else (np.gradient(speed, t) if len(t) > 1 else a[:, 1])
    ay, yaw = a[:, 2], a[:, 3]
    if speed.shape != t.shape:
        raise InputError(f"speed must have one value per row ({len(t)}), got {speed.shape}",
                         channel="speed")
    oe = config.method == "oe"
    # kinematic slip by default; on production logs the relaxed slip, widened by the kinematic
    # fit's disagreement (docs/friction_oe.md, "Slip")
    scfg = dataclasses.replace(config.samples, pool=True,
                               relaxation=config.oe.relaxed_slip) if oe else config.samples
    s = compute_samples(t, omega, brake, drive, speed, ax, ay, yaw, vehicle,
                        radius=radius, config=scfg)
    if oe:
        alt = None
        if config.oe.relaxed_slip:     # the kinematic slip's fit widens lambda* (spread)
            alt = compute_samples(t, omega, brake, drive, speed, ax, ay, yaw, vehicle,
                                  radius=radius,
                                  config=dataclasses.replace(scfg, relaxation=False)).lam
        return _identify_log_oe(s, vehicle, config, len(df), state, alt)
    results = []
    for ev in s.events:
        lam = s.lam[ev.start:ev.stop, ev.wheel]
        mu = s.mu[ev.start:ev.stop, ev.wheel]
        hit = np.nonzero(lam >= config.abs_threshold)[0]
        abs_sample = int(hit[0]) + 1 if len(hit) else 0
        # an event must outlast the initialisation period, or its final status would be
        # 'initialising' (held as if it were an estimate): n > n_init as well as >= min_samples
        track = identify(lam, mu, config) if ev.n >= min_event_samples(config) else None
        results.append(EventResult(ev.wheel, ev.start, ev.stop, float(s.t[ev.start]),
                                   abs_sample, ev.reason, track))
    return FrictionPeakResult(s, tuple(results), config, len(df), state)


def _identify_log_oe(s: FrictionSamples, vehicle: VehicleParams, config: FrictionPeakConfig,
                     n_rows: int, state, lam_alt=None) -> FrictionPeakResult:
    """The wheel-dynamics fit on every pooled event of one log (method "oe"); ``lam_alt``: the
    other slip model's samples, whose fit widens lambda* (friction_oe.slip_model_spread)."""
    from contactpatch.estimators.friction_oe import (
        identify_oe,
        noise_floor,
        shape_prior,
        slip_model_spread,
    )
    dt = 1.0 / config.samples.rate_hz
    gain, gain_sd = np.ones(4), np.full(4, config.oe.sig_gain)
    if config.oe.gain_balance and not config.oe.fit_gain:
        from contactpatch.estimators._friction_gain import brake_gains

        gain, gain_sd = brake_gains(s, vehicle, config.oe.sig_gain, config.samples.brake_on,
                                    config.samples.v_min)
    results = []
    for ev in s.events:
        sl = slice(ev.start, ev.stop)
        w = ev.wheel
        mb = gain[w] * s.mu_brake[sl, w]
        lam, mu = s.lam[sl, w], s.mu[sl, w] + (gain[w] - 1.0) * s.mu_brake[sl, w]
        c0, e0 = shape_prior(vehicle, float(np.mean(s.fz[sl, w])))
        oe = dataclasses.replace(config.oe, c0=c0, e0=e0, sig_gain=float(gain_sd[w]))
        hit = np.nonzero(lam >= config.abs_threshold)[0]
        abs_sample = int(hit[0]) + 1 if len(hit) else 0
        fz_ev, v_ev = float(np.mean(s.fz[sl, w])), max(float(np.mean(s.v[sl])), 1.0)
        floor = noise_floor(oe, vehicle.jw, vehicle.rw, fz_ev, dt, v_ev)  # the event's CR floor
        track = identify_oe(lam, mu, mb, oe, floor, nmax=config.samples.pool_samples)
        if lam_alt is not None:
            alt = identify_oe(lam_alt[sl, w], mu, mb, oe, floor,
                              nmax=config.samples.pool_samples)
            track = slip_model_spread(track, alt, lam, oe)
        if ev.n < config.oe.n_min:
            # the seed's contract for an event too short to estimate: no estimate (flag 0),
            # the hold unchanged
            track = None
        results.append(EventResult(ev.wheel, ev.start, ev.stop, float(s.t[ev.start]),
                                   abs_sample, ev.reason, track))
    return FrictionPeakResult(s, tuple(results), config, n_rows, state)


def estimate_friction_peak(df: pd.DataFrame, vehicle: VehicleParams | None = None,
                           config: FrictionPeakConfig | None = None,
                           state: FrictionPeakState | None = None,
                           speed: np.ndarray | None = None,
                           omega_qual: np.ndarray | None = None) -> FrictionPeakResult:
    """lambda*, mu* of every wheel over a whole log (batch face; see :func:`identify_log`).

    Parameters
    ----------
    df : pandas.DataFrame
        Log table (channels as in :func:`identify_log`).
    vehicle : VehicleParams, optional
        The vehicle the estimator believes; default sedan.
    config : FrictionPeakConfig, optional
        Settings; default :class:`FrictionPeakConfig` (the seed's RLS);
        :func:`config_for_log` gives a log's default, the wheel-dynamics fit "oe" with the
        torque filter and the noise floor of its sensor chain (what the runner uses).
    state : FrictionPeakState, optional
        Estimates held from a previous log of the same car (``result.state``): shown (flag
        3/4/5) until this log gives new ones. The signal filters start afresh.
    speed : numpy.ndarray, shape (n,), optional [m/s]
        Vehicle speed, ISO 8855 x; default the speed estimator's ``estimate_speed(df, vehicle)``.
    omega_qual : numpy.ndarray of int, shape (n, 4), optional [-]
        As :func:`identify_log` (default with ``speed`` None: the speed estimate's codes).

    Returns
    -------
    FrictionPeakResult
        ``.to_frame()`` gives the est_ columns, ``.state`` the final held estimates.

    Raises
    ------
    InputError
        As :func:`identify_log` (and :func:`~contactpatch.estimators.speed.estimate_speed`).
    """
    vehicle = load_vehicle() if vehicle is None else vehicle
    if state is not None and not isinstance(state, FrictionPeakState):
        raise TypeError(f"state must be a FrictionPeakState, not {type(state).__name__}")
    if speed is None:
        from contactpatch.estimators.speed import estimate_speed

        sp = estimate_speed(df, vehicle)
        speed, omega_qual = sp.vx, sp.qual if omega_qual is None else omega_qual
    return identify_log(df, vehicle, speed, config, state=state, omega_qual=omega_qual)


def config_for_log(meta: dict | None) -> FrictionPeakConfig:
    """Default settings for a log: the torque channels pass the sensor chain's low-pass recorded
    in (or implied by) its metadata, so that they line up with the filtered wheel speeds.

    Parameters
    ----------
    meta : dict or None
        The log's metadata (see :func:`friction_samples.sensor_lowpass_hz`).

    Returns
    -------
    FrictionPeakConfig
        The default settings with ``samples.torque_lowpass_hz`` set from ``meta``; on a
        production-profile log (``meta['noise']``) the ESC's compensations of ax, ay, yaw rate
        are on (``compensate_attitude``, ``learn_offsets``; docs/sensors.md), and the OE fit
        runs against the relaxed slip (``relaxed_slip``).
    """
    from contactpatch.estimators._conditioning import production_log

    prod = production_log(meta)
    profile = "production" if prod else str((meta or {}).get("noise", "none"))
    # the brake torque of a production log is modelled (pressure x believed gain, +-15 %
    # pad friction); the bench's none/paper logs carry the plant's torque
    # production: the fit against the relaxed slip with the kinematic fit's spread; the gains
    # from the force balance stay off (biased by 4-5 sd on snow; docs/friction_oe.md)
    oe = OEConfig(omega_noise=OE_NOISE.get(profile, OE_NOISE["production"]),
                  sig_gain=0.15 if prod else 0.02, relaxed_slip=prod)
    return FrictionPeakConfig(
        method="oe",
        samples=FrictionSampleConfig(torque_lowpass_hz=sensor_lowpass_hz(meta),
                                     compensate_attitude=prod, learn_offsets=prod), oe=oe)
