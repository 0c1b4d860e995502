"""Friction samples (lambda_k, mu_k) per wheel during braking, decimated to 200 Hz ([ST] §8.3).

From the single-corner wheel equation of docs/methods.md §A/§E,
``J*domega/dt = T_drive - T_brake - R*Fx - f_r*Fz*R``, the road's braking friction seen by one
wheel is::

    mu_k = (J*domega_k + T_brake,k - T_drive,k)/(R*Fz_k) + f_r          [-], positive braking

with ``domega`` from a state-variable filter, and ``Fz`` from the quasi-static load transfer of
docs/methods.md §A using the measured ``ax``/``ay`` (ISO 8855, ax < 0 when braking) through a
first-order lag (``load_lag_s``). The braking slip (Savaresi & Tanelli; ``lam = -kappa``) is::

    lam_k = (v_w - omega*R)/max(v_w, omega*R, v_min)                      [-], positive braking

where ``v_w = v - r*y_w`` is the wheel-centre speed along x (yaw-rate corrected; ``y_w`` the
lateral wheel position, left positive) and ``v`` the vehicle speed from the chosen source. With
``relaxation`` (the default) the slip is the tyre's relaxed slip,
``sigma_kappa d(kappa)/dt = omega R - v_w - max(v_w, 1) kappa`` (Pacejka 2006 §7), with the
relaxation length of the believed tyre at the estimated load.

Every signal (omega, torques, v, ax, ay, yaw rate) passes the same causal 2nd-order Butterworth
state-variable filter ``x'' = wc^2 (u - x) - sqrt(2) wc x'`` (docs/methods.md §B), discretised
exactly for an input linear between samples (:func:`svf`), so that lam and mu share one
delay; its state ``x'`` supplies domega, and it is the anti-alias filter of the decimation to
``rate_hz``. Where the sensor chain low-passed the measured channels but not the torques
(``torque_lowpass_hz``, :func:`sensor_lowpass_hz`), the torques pass that filter first.

Braking events (per wheel, on the decimated samples) start when the brake torque exceeds
``brake_on`` with ``v > v_min`` and end at the first of: brake torque below ``brake_on``, speed
below ``v_min``, an ABS/driver release (``release_drop`` below the event's maximum; cut the
filter's group delay early), slip above ``lam_lock``, ``max_samples`` samples, or a missing
sample ("dropout"). A missing (non-finite) input holds its channel's filter state; a wheel's
sample is invalid if its window or the filter's settling time ``5 sqrt(2)/wc`` before it holds
a missing value of its own channels or of a shared one. All outputs stay finite. Measurements
behind these choices: docs/notes/friction_samples.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contactpatch._jit import kernel
from contactpatch.conventions import V_MIN_SLIP, wheel_channels
from contactpatch.estimators._friction_filters import (  # noqa: F401  (re-exported)
    _sensor_lowpass,
    _sensor_sos,
    _sosfilt1,
)
from contactpatch.estimators._layout import layout, span
from contactpatch.estimators._plausibility import V_WHEEL_MAX, screen
from contactpatch.estimators.svf import packed_coefficients, svf_step
from contactpatch.io.columns import hold_last_valid
from contactpatch.vehicle.loads import wheel_loads
from contactpatch.vehicle.params import VehicleParams

_U = layout("U", ("omega", 4), ("brake", 4), ("drive", 4), "v", "ax", "ay", "r",
            module=__name__)
"""Columns of the stacked input the samples are made from (and of its filtered copy)."""
_OMEGA, _BRAKE, _DRIVE = span(_U, "omega"), span(_U, "brake"), span(_U, "drive")
_U_CHANNELS = (*wheel_channels("omega"), *wheel_channels("brake_torque"),
               *wheel_channels("drive_torque"), "v", "ax", "ay", "yaw_rate")
"""The log channels behind the columns of _U (for their ranges; "v" has none there)."""
_TORQUES = slice(_U.BRAKE, _U.DRIVE + 4)
_SHARED = slice(_U.V, _U.SIZE)


@dataclass(frozen=True)
class FrictionSampleConfig:
    """Settings of the friction-sample pipeline.

    Parameters
    ----------
    rate_hz : float [Hz]
        Output rate (200 Hz, Ts = 5 ms, as the book).
    filter_hz : float [Hz]
        Cut-off of the state-variable filter.
    brake_on : float [N m]
        Brake torque that starts/ends an event.
    v_min : float [m/s]
        Lowest speed of an event.
    release_drop : float [-]
        Brake-torque drop from the event's maximum that ends the event (ABS dump or release).
    lam_lock : float [-]
        Slip that ends the event (wheel locking).
    max_samples : int [samples]
        Longest event, the book's window.
    relaxation : bool
        Refer the slip to the tyre's first-order longitudinal relaxation (sigma_kappa of the
        believed .tir at the estimated load), as the force does; False: kinematic slip.
    load_lag_s : float [s]
        First-order lag of the accelerations in the load transfer (body pitch and roll do not
        follow ax, ay at once; 0.02 s is the bench's choice, 0 = quasi-static).
    torque_lowpass_hz : float or None [Hz]
        Cut-off of the causal 2nd-order Butterworth low-pass that the sensor chain applied to
        the measured channels (omega, ax, ay, yaw rate, speed) but not to the torques; the
        torques then pass the same filter, so that omega, domega/dt and the brake torque line
        up (None: the channels are taken as aligned; :func:`sensor_lowpass_hz`).
    compensate_attitude : bool
        Invert the quasi-static roll and pitch in ax, ay (the believed vehicle's gradients) and
        the cluster's lever arm before the loads, as a production ESC does (docs/sensors.md).
        Off by default (`none`/`paper` logs have no gravity in the accelerometers);
        :func:`~contactpatch.estimators.friction_peak.config_for_log` switches it on for
        production logs.
    learn_offsets : bool
        Learn the yaw-rate and ay offsets while driving straight and the ax offset against the
        wheel speeds' derivative in free rolling (from zero, causal; the steer angle is not an
        input here: the straight test uses the yaw rates only).
    pool : bool
        Pool the ABS cycles of one stop into one event: no end on a release, a brake torque
        below ``brake_on`` ends it only after ``pool_gap`` samples, ``pool_samples`` the
        longest event (the wheel-dynamics fit, docs/friction_oe.md).
    pool_samples : int [samples]
        Longest pooled event.
    pool_gap : int [samples]
        Samples below ``brake_on`` that end a pooled event (an ABS dump on ice may pass
        below it).
    """

    rate_hz: float = 200.0
    filter_hz: float = 25.0
    brake_on: float = 50.0
    v_min: float = 3.0
    release_drop: float = 0.02
    lam_lock: float = 0.6
    max_samples: int = 100
    relaxation: bool = True
    load_lag_s: float = 0.02
    torque_lowpass_hz: float | None = None
    compensate_attitude: bool = False
    learn_offsets: bool = False
    pool: bool = False
    pool_samples: int = 260
    pool_gap: int = 20


@dataclass(frozen=True)
class FrictionSamples:
    """Decimated friction samples of the four wheels.

    Parameters
    ----------
    t : numpy.ndarray, shape (n,) [s]
        Sample times.
    index : numpy.ndarray of int, shape (n,) [rows]
        Row of each sample in the input table.
    lam : numpy.ndarray, shape (n, 4) [-]
        Braking slip, positive braking, wheel order FL FR RL RR.
    mu : numpy.ndarray, shape (n, 4) [-]
        Friction mu = -Fx/Fz, positive braking.
    fz : numpy.ndarray, shape (n, 4) [N]
        Estimated normal load.
    events : tuple of BrakingEvent
        One per wheel and event, in time order.
    valid : numpy.ndarray of bool, shape (n, 4), optional
        False where the wheel's sample is affected by a missing input value.
    row_valid : numpy.ndarray of bool, shape (N, 4), optional
        On the input rows: False where that wheel's channels or a shared one is missing.
    mu_brake : numpy.ndarray, shape (n, 4), optional [-]
        The brake-torque part of ``mu``, T_brake/(R Fz) (the wheel-dynamics fit scales it by
        the brake gain).
    ax : numpy.ndarray, shape (n,), optional [m/s^2]
        Longitudinal acceleration (compensated when the config says so, filtered, not lagged),
        ISO 8855 (ax < 0 braking): the force balance that identifies the brake gains.
    v : numpy.ndarray, shape (n,), optional [m/s]
        Vehicle speed (filtered), ISO 8855 x.
    """

    t: np.ndarray
    index: np.ndarray
    lam: np.ndarray
    mu: np.ndarray
    fz: np.ndarray
    events: tuple
    valid: np.ndarray | None = None
    row_valid: np.ndarray | None = None
    mu_brake: np.ndarray | None = None
    ax: np.ndarray | None = None
    v: np.ndarray | None = None


@dataclass(frozen=True)
class BrakingEvent:
    """One braking event of one wheel: decimated samples ``start .. stop-1``.

    Parameters
    ----------
    wheel : int [-]
        0..3 (FL FR RL RR).
    start, stop : int [samples]
        Sample indices.
    reason : str
        Why it ended: "release", "abs", "lock", "speed", "window", "end of log", "dropout".
    """

    wheel: int
    start: int
    stop: int
    reason: str

    @property
    def n(self) -> int:
        """Number of samples."""
        return self.stop - self.start


# ---------------------------------------------------------------------------------------------
# Samples
# ---------------------------------------------------------------------------------------------


def wheel_lateral_positions(vp: VehicleParams) -> np.ndarray:
    """Lateral position of each wheel.

    Parameters
    ----------
    vp : VehicleParams
        The vehicle (track widths).

    Returns
    -------
    numpy.ndarray, shape (4,) [m]
        y of each wheel, ISO 8855 (left positive), wheel order FL FR RL RR.
    """
    return np.array([vp.tf / 2, -vp.tf / 2, vp.tr / 2, -vp.tr / 2])


def compute_samples(
    t: np.ndarray,
    omega: np.ndarray,
    brake: np.ndarray,
    drive: np.ndarray,
    v: np.ndarray,
    ax: np.ndarray,
    ay: np.ndarray,
    yaw_rate: np.ndarray,
    vp: VehicleParams,
    radius: np.ndarray | None = None,
    config: FrictionSampleConfig | None = None,
) -> FrictionSamples:
    """Friction samples of the four wheels from one log.

    Parameters
    ----------
    t : numpy.ndarray, shape (n,) [s]
        Sample times, uniform step.
    omega : numpy.ndarray, shape (n, 4) [rad/s]
        Wheel angular speeds, FL FR RL RR, positive rolling forward.
    brake : numpy.ndarray, shape (n, 4) [N m]
        Brake-torque magnitude.
    drive : numpy.ndarray, shape (n, 4) [N m]
        Drive torque, positive forward.
    v : numpy.ndarray, shape (n,) [m/s]
        Vehicle speed, ISO 8855 x.
    ax, ay : numpy.ndarray, shape (n,) [m/s^2]
        Accelerations, ISO 8855 body axes (ax < 0 braking, ay positive to the left).
    yaw_rate : numpy.ndarray, shape (n,) [rad/s]
        Yaw rate, positive counter-clockwise seen from above.
    vp : VehicleParams
        The vehicle the estimator believes.
    radius : numpy.ndarray, shape (4,), optional [m]
        Rolling radius per wheel; default ``vp.rw``.
    config : FrictionSampleConfig, optional
        Settings; default :class:`FrictionSampleConfig`.

    Returns
    -------
    FrictionSamples
        Decimated samples and the braking events. Non-finite input samples are missing
        (module docstring): held, flagged in ``valid``, never in an event.
    """
    opt = config or FrictionSampleConfig()
    t = np.asarray(t, dtype=float)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0 / opt.rate_hz
    step = max(1, int(round(1.0 / (opt.rate_hz * dt))))
    rad = np.full(4, vp.rw) if radius is None else np.asarray(radius, dtype=float)
    u = np.column_stack([omega, brake, drive, v, ax, ay, yaw_rate]).astype(float)
    # a sample beyond its channel's range is missing (held, never in an event); v, the speed
    # estimate, is held to the wheels' 100 m/s
    screen(u, _U_CHANNELS, radius=float(np.min(rad)))
    with np.errstate(invalid="ignore"):
        u[np.abs(u[:, _U.V]) > V_WHEEL_MAX, _U.V] = np.nan
    fin = np.isfinite(u)
    if opt.compensate_attitude or opt.learn_offsets:
        _compensate(u, fin, dt, vp, opt)
    if opt.torque_lowpass_hz is not None:
        u[:, _TORQUES] = _sensor_lowpass(u[:, _TORQUES], fin[:, _TORQUES], 1.0 / dt,
                                         opt.torque_lowpass_hz)
    xf, dxf = svf(u, opt.filter_hz, dt)
    idx = np.arange(step - 1, len(t), step)
    valid = np.ones((len(idx), 4), dtype=bool)
    row_valid = np.ones((len(t), 4), dtype=bool)
    brake_raw = np.asarray(brake, float)
    if not fin.all():
        # a wheel's sample is invalid if a row with a missing value of its own channels or a
        # shared one lies in its window or within the settling time before it
        shared = ~fin[:, _SHARED].all(axis=1)
        bad = ~(fin[:, _OMEGA] & fin[:, _BRAKE] & fin[:, _DRIVE]) | shared[:, None]
        row_valid = ~bad
        settle = int(np.ceil(5.0 * np.sqrt(2.0) / (2 * np.pi * opt.filter_hz) / dt))
        cum = np.concatenate([np.zeros((1, 4)), np.cumsum(bad, axis=0)])
        lo = np.maximum(idx - step + 1 - settle, 0)
        valid = (cum[idx + 1] - cum[lo]) == 0
        brake_raw = hold_last_valid(brake_raw)
    x = xf[idx]
    dom = dxf[idx, _OMEGA]
    om, tb, td = x[:, _OMEGA], x[:, _BRAKE], x[:, _DRIVE]
    vv, axf, ayf, rr = x[:, _U.V], x[:, _U.AX], x[:, _U.AY], x[:, _U.R]
    ax_bal = axf.copy()
    if opt.load_lag_s > 0.0:
        acc = slice(_U.AX, _U.AY + 1)
        xf[:, acc] = _load_lag(xf[:, acc], dt, opt.load_lag_s)
        axf, ayf = xf[idx, _U.AX], xf[idx, _U.AY]
    if opt.relaxation:
        fz_full = wheel_loads(vp, xf[:, _U.AX], xf[:, _U.AY])
        fz = fz_full[idx]       # = wheel_loads(vp, axf, ayf): the same rows
    else:
        fz = wheel_loads(vp, axf, ayf)
    mu = (vp.jw * dom + tb - td) / (rad * fz) + vp.f_roll
    mu_brake = tb / (rad * fz)
    if opt.relaxation:
        # relaxed slip at the full rate, then decimated
        vw_full = xf[:, _U.V, None] - xf[:, _U.R, None] * wheel_lateral_positions(vp)[None, :]
        # sigma(Fz) from the tyre's table, evaluated every `step` samples and held (the load
        # changes on the 10-100 ms scale)
        sigma = np.repeat(np.interp(fz_full[::step], *_sigma_table(vp)), step, axis=0)[:len(t)]
        lam = -_relaxed_slip(np.ascontiguousarray(xf[:, _OMEGA] * rad),
                             np.ascontiguousarray(vw_full), np.ascontiguousarray(sigma), dt)[idx]
    else:
        vw = vv[:, None] - rr[:, None] * wheel_lateral_positions(vp)[None, :]
        wr = om * rad
        lam = (vw - wr) / np.maximum(np.maximum(vw, wr), V_MIN_SLIP)
    # the event logic reads the raw (noise-free) brake torque; an ABS release is cut
    # ``guard`` samples early, the filter's group delay sqrt(2)/wc, so that no sample mixes
    # the pressure dump into the filtered signals
    guard = int(np.ceil(np.sqrt(2.0) / (2 * np.pi * opt.filter_hz) * opt.rate_hz))
    events = find_events(brake_raw[idx], vv, lam, opt, guard, valid=valid)
    return FrictionSamples(t=t[idx], index=idx, lam=lam, mu=mu, fz=fz, events=events,
                           valid=valid, row_valid=row_valid, mu_brake=mu_brake, ax=ax_bal, v=vv)


def _compensate(u: np.ndarray, fin: np.ndarray, dt: float, vp: VehicleParams,
                opt: FrictionSampleConfig) -> None:
    """The ESC's compensations (:func:`contactpatch.estimators._conditioning.compensate`) on the
    ax, ay, yaw-rate columns of u, in place; the wheel accelerations and r_dot they need from
    the svf at ``filter_hz`` (causal); no steer input (delta = 0 in the straight test)."""
    from contactpatch.estimators._conditioning import SIG, compensate_signals, compensation_vector

    xo, dxo = svf(u[:, [*range(_U.OMEGA, _U.OMEGA + 4), _U.R]], opt.filter_hz, dt)
    sig = np.zeros((len(u), SIG.SIZE))
    sig[:, SIG.R] = u[:, _U.R]
    sig[:, SIG.R_DOT] = dxo[:, 4]
    sig[:, SIG.AX] = u[:, _U.AX]
    sig[:, SIG.AY] = u[:, _U.AY]
    sig[:, SIG.OMEGA:SIG.OMEGA + 4] = xo[:, :4]
    sig[:, SIG.OMEGA_DOT:SIG.OMEGA_DOT + 4] = dxo[:, :4]
    sig[:, SIG.BRAKE:SIG.BRAKE + 4] = u[:, _BRAKE]
    ok = fin.all(axis=1)
    compensate_signals(sig, ok, compensation_vector(vp, dt, opt.compensate_attitude,
                                                    opt.learn_offsets))
    for col, j in ((_U.AX, SIG.AX), (_U.AY, SIG.AY), (_U.R, SIG.R)):
        u[:, col] = np.where(fin[:, col], sig[:, j], u[:, col])


def _load_lag(a: np.ndarray, dt: float, tau: float) -> np.ndarray:
    """Columns of ``a`` through the first-order lag tau [s], exact for an input linear between
    samples (first-order hold, as the SVF), started at rest on the first row."""
    from scipy.signal import lfilter

    e = np.exp(-dt / tau)
    c = tau / dt * (1.0 - e)
    b1, b0 = 1.0 - c, c - e
    lag = a.copy()
    return lfilter([b1, b0], [1.0, -e], lag, axis=0, zi=(b0 + e) * lag[:1])[0]


SENSOR_LOWPASS_HZ = 50.0
"""Cut-off [Hz] of the sensors' output filter in the paper noise (docs/methods.md §B)."""


def sensor_lowpass_hz(meta: dict | None) -> float | None:
    """The measured channels' low-pass cut-off that the torque channels lack.

    Parameters
    ----------
    meta : dict or None
        A log's metadata: ``meta["sensors"]["lowpass_hz"]`` if recorded, else 50 Hz for a
        bench log with ``noise == "paper"`` (every noisy output passes a 50 Hz low-pass; the
        torques are noise-free and unfiltered).

    Returns
    -------
    float or None [Hz]
        The cut-off, or None when the channels are aligned.
    """
    m = meta or {}
    sensors = m.get("sensors")
    if isinstance(sensors, dict) and "lowpass_hz" in sensors:
        f = sensors["lowpass_hz"]
        return None if f is None else float(f)
    return SENSOR_LOWPASS_HZ if m.get("noise") == "paper" else None


@kernel
def _svf(u, coef):
    """Filter the columns of u (n, c): (x, dx), with the one SVF step
    :func:`contactpatch.estimators.svf.svf_step` (gaps: the state is held, x and dx repeat their
    last values, and the next finite value is joined to the last one by a straight line over
    the gap). Each channel starts at rest on its first finite value (also the output before
    it). ``coef``: :func:`contactpatch.estimators.svf.packed_coefficients`.

    Row-major loop (channels inner): the (n, c) arrays are walked in memory order."""
    n, c = u.shape
    x = np.empty((n, c))
    dx = np.empty((n, c))
    s0 = np.zeros(c)
    s1 = np.zeros(c)
    prev = np.zeros(c)
    gap = np.zeros(c)
    for j in range(c):
        for i in range(n):
            if math.isfinite(u[i, j]):
                s0[j] = u[i, j]
                break
        prev[j] = s0[j]
    for i in range(n):
        for j in range(c):
            s0[j], s1[j], prev[j], gap[j] = svf_step(coef, s0[j], s1[j], prev[j], gap[j], u[i, j])
            x[i, j] = s0[j]
            dx[i, j] = s1[j]
    return x, dx


def svf(u: np.ndarray, fc_hz: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """State-variable filter of the columns of ``u`` (n, c): (filtered [unit of u],
    derivative [unit/s]); the input is taken linear between samples (the exact first-order-hold
    discretisation of :func:`contactpatch.estimators.svf.svf_coefficients`).
    Why not a zero-order hold: docs/notes/friction_samples.md ("The SVF's hold").
    """
    coef = packed_coefficients(float(fc_hz), float(dt))
    return _svf(np.ascontiguousarray(u, dtype=float), coef)


_SIGMA_CACHE: dict = {}


def _sigma_table(vp: VehicleParams) -> tuple[np.ndarray, np.ndarray]:
    """(Fz [N], sigma_kappa [m]) of the believed tyre on a load grid (cached per file)."""
    key = (str(vp.tyre_file), vp.tyre_overrides)
    if key not in _SIGMA_CACHE:
        from contactpatch.tyre.magic_formula import load_tyre, relaxation_lengths

        tyre = load_tyre(vp.tyre_file, overrides=dict(vp.tyre_overrides), zero_shifts=True)
        fz = np.linspace(200.0, 15000.0, 75)
        sig = np.array([relaxation_lengths(tyre.p, f)[0] for f in fz])
        _SIGMA_CACHE[key] = (fz, np.maximum(sig, 0.01))
    return _SIGMA_CACHE[key]


@kernel
def _relaxed_slip(wr, vw, sigma, dt):
    """ISO-W kappa of sigma dk/dt = wr - vw - max(|vw|, 1) k: per step the time constant
    sigma/v_g of the step's end and the steady-state slip linear between the samples (exact
    first-order hold)."""
    n, c = wr.shape
    out = np.empty((n, c))
    k = np.empty(c)
    prev = np.empty(c)
    for j in range(c):
        k[j] = (wr[0, j] - vw[0, j]) / max(abs(vw[0, j]), 1.0)
        prev[j] = k[j]
    for i in range(n):
        for j in range(c):
            vg = max(abs(vw[i, j]), 1.0)
            kss = (wr[i, j] - vw[i, j]) / vg
            r = vg * dt / sigma[i, j]
            e = np.exp(-r)
            g = (1.0 - e) / r if r > 1e-12 else 1.0 - 0.5 * r
            k[j] = e * k[j] + (g - e) * prev[j] + (1.0 - g) * kss
            prev[j] = kss
            out[i, j] = k[j]
    return out


_REASONS = ("release", "abs", "lock", "speed", "window", "end of log", "dropout")


@kernel
def _find_events(tb, v, lam, brake_on, v_min, drop, lam_lock, max_n, ok, gap_n):
    n = tb.shape[0]
    out = np.empty((n + 1, 3), dtype=np.int64)
    m = 0
    i = 0
    while i < n:
        if ok[i] and tb[i] > brake_on and v[i] > v_min and lam[i] < lam_lock:
            start = i
            peak = tb[i]
            reason = 5
            j = i
            low = 0
            while j < n:
                if not ok[j]:
                    reason = 6
                    break
                low = low + 1 if tb[j] <= brake_on else 0
                if low > gap_n:
                    reason = 0
                    j -= gap_n
                    break
                if tb[j] < (1.0 - drop) * peak:
                    reason = 1
                    break
                if lam[j] >= lam_lock:
                    reason = 2
                    j += 1
                    break
                if v[j] <= v_min:
                    reason = 3
                    break
                if j - start >= max_n:
                    reason = 4
                    break
                peak = max(peak, tb[j])
                j += 1
            out[m, 0] = start
            out[m, 1] = j
            out[m, 2] = reason
            m += 1
            # wait for the brake to be released before a new event may start
            k = j
            while k < n and tb[k] > brake_on and reason != 0 and reason != 3 and reason != 6:
                k += 1
            i = max(k, j)
        else:
            i += 1
    return out[:m]


def find_events(tb: np.ndarray, v: np.ndarray, lam: np.ndarray,
                config: FrictionSampleConfig, guard: int = 0,
                valid: np.ndarray | None = None) -> tuple[BrakingEvent, ...]:
    """Braking events of each wheel on decimated samples (see the module docstring).

    Parameters
    ----------
    tb : numpy.ndarray, shape (n, wheels) [N m]
        Brake-torque magnitude (raw, not filtered).
    v : numpy.ndarray, shape (n,) [m/s]
        Vehicle speed, ISO 8855 x.
    lam : numpy.ndarray, shape (n, wheels) [-]
        Braking slip, positive braking.
    config : FrictionSampleConfig
        brake_on, v_min, release_drop, lam_lock, max_samples.
    guard : int [samples]
        An ABS release ends the event this many samples before the torque drop.
    valid : numpy.ndarray of bool, shape (n, wheels), optional
        Default all; no event starts on, or runs through, an invalid sample.

    Returns
    -------
    tuple of BrakingEvent
        Sorted by start sample, then wheel.
    """
    events = []
    ok_all = np.ones(tb.shape, dtype=np.bool_) if valid is None else \
        np.asarray(valid, dtype=np.bool_).reshape(tb.shape[0], -1)
    # pooled: no release end (a drop beyond the whole torque), the pooled window, a gap
    drop = 2.0 if config.pool else config.release_drop
    max_n = config.pool_samples if config.pool else config.max_samples
    gap = config.pool_gap if config.pool else 0
    for w in range(tb.shape[1]):
        ok = np.ascontiguousarray(ok_all[:, w if ok_all.shape[1] > 1 else 0])
        raw = _find_events(np.ascontiguousarray(tb[:, w]), np.ascontiguousarray(v),
                           np.ascontiguousarray(lam[:, w]), config.brake_on, config.v_min,
                           drop, config.lam_lock, max_n, ok, gap)
        for a, b, r in raw:
            stop = max(int(a) + 1, int(b) - guard) if r == 1 else int(b)
            events.append(BrakingEvent(w, int(a), stop, _REASONS[int(r)]))
    events.sort(key=lambda e: (e.start, e.wheel))
    return tuple(events)

