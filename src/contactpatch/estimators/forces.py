"""Tyre-force estimator of Khaknejad et al. (2012) [K]: VEF-RLS on the 7-DOF equations.

Unknowns [K eq 28, docs/methods.md §C]: ``a = [Fx_fl, Fx_fr, Fx_rl, Fx_rr, Fy_f, Fy_r]`` [N],
the longitudinal forces in each wheel's frame (ISO-W, positive traction) and the axle sums of
the lateral forces in the wheel frames (positive to the left); optionally a 7th unknown F_res
[N] (aero drag, grade, model error; positive retarding) with regressor column
``[-1/m, 0, ...]``.

Outputs y from sensor channels only (contract columns, SI, ISO 8855):

* ``a_x``, ``a_y`` [m/s^2] (accelerometer), ``r_dot`` [rad/s^2] (derivative of the yaw rate from
  the state-variable filter, :mod:`contactpatch.estimators.svf`);
* wheel rows [K eq 2-3]: ``y_w,i = (T_i - T_b,i sgn(w_i) - T_roll,i)/J - w_dot_i = (R_w/J) Fx_i``
  with ``T_roll = f_r Fz_i R_w`` and ``Fz_i`` the quasi-static loads (docs/methods.md §A,
  :mod:`contactpatch.vehicle.loads`) at the measured (held or filtered) a_x, a_y.

The 7 x 6 regressor W(delta) is :func:`regressor`; the update is
:mod:`contactpatch.estimators.rls` (bounded-gain variable exponential forgetting by default).
P(0) is the paper's printed diagonal :data:`P0_PUBLISHED` (its 7th entry only with F_res).

Standard deviations (``_sd`` columns): with forgetting rate lambda and row noise variances
sigma_r^2, ``cov(a_hat) ~= dt/(2 lambda) P (sum_r sigma_r^2 w_r^T w_r) P`` (sandwich form), with
sigma_r^2 an exponentially weighted mean (time constant ``sd_tau``) of each row's squared
a-priori residual times the AR(1) factor (1 + rho)/(1 - rho) of its lag-1 autocorrelation: the
noise-driven part. Added to it, the believed parameters' part ``J_p Sigma_p J_p^T``
(:mod:`contactpatch.estimators._forces_trust`, docs/forces.md). The redundant row gives the
consistency test (``est_forces_consistent``). Per-wheel lateral forces: the axle force split at
a common slip angle on the believed tyre's curve (or, ``split="load"``, by the loads). Method
``kf`` is a Kalman filter on the same rows with bias states for the brake gain and the a_x
offset.

Invalid samples: a non-finite value in any used channel holds that channel (its last valid
value, or its filter's state), skips the RLS update (estimates held) and sets
``est_forces_valid`` False for that row. The output never contains NaN.

The measurements behind these choices (P(0) and F_res, the sd calibration, the per-wheel split,
the drive-torque step, variable vs fixed forgetting, the defaults, speed) are in
docs/notes/forces.md. The kernels are in :mod:`contactpatch.estimators._forces_kernels`.
"""

from __future__ import annotations

import dataclasses
import math
import operator

import numpy as np
import pandas as pd

from contactpatch.errors import InputError
from contactpatch.estimators import _forces_kernels as _k
from contactpatch.estimators import _forces_trust as _t
from contactpatch.estimators._conditioning import (
    RAW,
    RAW_CHANNELS,
    check_channels,
    choose_wheel_cutoff,
    compensation_vector,
    filter_coefficients,
    production_log,
    raw_matrix,
    rerun_filters,
    sample_time,
)
from contactpatch.estimators._forces_config import (
    _METHOD_ID,
    _RLS_MODE,
    KF_PROCESS,
    KF_ROW_SD,
    PARAM_SD,
    PARAM_SD_IDENTIFIED,
    PARAM_SD_PRODUCTION,
    ForceConfig,
    _alarm_vector,
    _kf_vector,
    _tyre_vector,
)
from contactpatch.estimators._forces_results import (
    ForceResult,
    ForceSample,
    ForceState,
    _concat,
    _result,
)
from contactpatch.estimators._layout import span
from contactpatch.estimators.rls import RLSConfig
from contactpatch.estimators.svf import SVF_STATE, svf_initial_state
from contactpatch.vehicle.loads import wheel_loads
from contactpatch.vehicle.params import VehicleParams, load_vehicle

__all__ = ["ForceConfig", "ForceEstimator", "ForceResult", "ForceSample", "ForceState",
           "estimate_forces", "check_channels", "regressor", "vertical_loads", "DEFAULT_CONFIG",
           "P0_PUBLISHED", "PARAM_SD", "PARAM_SD_IDENTIFIED",
           "PARAM_SD_PRODUCTION", "KF_ROW_SD", "KF_PROCESS", "REQUIRED", "production_log"]

P0_PUBLISHED = 1000.0 * np.array([5.0, 5.0, 5.0, 5.0, 5e4, 5e4, 1e4])
"""The paper's printed P(0) diagonal [K]; the 7th entry is used only with ``fres=True``."""

REQUIRED = RAW_CHANNELS
"""Sensor channels the estimator reads (log-table contract), besides ``t``."""

AUTO_MIN_HZ = 2.0
"""Cut-off [Hz] of the wheel filters before the automatic choice (safe whatever the noise)."""

DEFAULT_CONFIG = ForceConfig()
_get_raw = operator.itemgetter(*RAW_CHANNELS)
"""The defaults (chosen on the bench: docs/notes/forces.md)."""


class ForceEstimator:
    """Streaming tyre-force estimator: ``step(sample)`` per sample.

    Parameters
    ----------
    vehicle : VehicleParams, optional
        The parameters the estimator believes (default: the built-in sedan).
    config : ForceConfig, optional
        Settings (default :data:`DEFAULT_CONFIG`).
    dt : float [s]
        Sample time.
    state : ForceState, optional
        A state to continue from (:attr:`state`, ``ForceResult.state``).

    Raises
    ------
    ValueError
        If ``state`` has another number of unknowns or sample time than config and dt.

    Notes
    -----
    :func:`estimate_forces` runs the same kernels on blocks of samples with the state carried,
    so block-wise and sample-wise numbers agree bitwise. With ``wheel_hz="auto"`` the first
    ``noise_window`` seconds use AUTO_MIN_HZ; then the wheel cut-off is chosen from the
    wheel-speed noise (:func:`contactpatch.estimators._conditioning.choose_wheel_cutoff`) and
    the wheel filters continue from the state the chosen filter would have had from the first
    sample (bumpless: no step in the wheel acceleration at the switch).
    """

    def __init__(self, vehicle: VehicleParams | None = None, config: ForceConfig | None = None,
                 *, dt: float = 1e-3, state: ForceState | None = None):
        config = config or DEFAULT_CONFIG
        self._config = config
        self._dt = float(dt)
        n = config.n_unknowns
        self._cfg = np.zeros(_k.CFG.SIZE)
        self._state = np.zeros(_k.STATE.SIZE)
        self._auto = config.wheel_hz == "auto"
        self._auto_left = max(int(round(config.noise_window / self._dt)), 2) if self._auto else 0
        self._auto_buf: list[np.ndarray] = []
        self._wheel_hz = AUTO_MIN_HZ if self._auto else float(config.wheel_hz or config.svf_hz)
        if state is None:
            p0 = np.diag(P0_PUBLISHED[:n] * config.p0_scale)
            self._state[span(_k.STATE, "p")][:n * n] = p0.ravel()
            self._state[span(_k.STATE, "svf")] = svf_initial_state(RAW.SIZE).ravel()
        else:
            self._restore(state)
        self.set_vehicle(vehicle if vehicle is not None else load_vehicle())
        self._set_filters()
        self._cfg[span(_k.CFG, "comp")] = compensation_vector(
            self._vehicle, self._dt, config.compensate_attitude, config.learn_offsets,
            config.tau_offset, config.tau_offset_ax)
        rls = RLSConfig(mode=_RLS_MODE[config.method], dt=self._dt, lam0=config.lam0,
                        k0=config.k0, lam_fixed=config.lam_fixed)
        self._cfg[span(_k.CFG, "prm")] = rls.params()
        self._cfg[_k.CFG.SD_ALPHA] = 1.0 - math.exp(-self._dt / config.sd_tau)
        self._cfg[_k.CFG.FILTER_ALL] = 1.0 if config.filter_all else 0.0
        self._cfg[_k.CFG.N] = n
        method = _METHOD_ID.get(config.method, _k.METHOD_RLS)
        self._cfg[_k.CFG.METHOD] = method
        self._cfg[span(_k.CFG, "psd")] = config.psd_vector()
        self._cfg[span(_k.CFG, "alarm")] = _alarm_vector(config, self._dt)
        self._cfg[span(_k.CFG, "kf")] = _kf_vector(config)
        if state is None:
            _t.kf_init(self._state[span(_k.STATE, "kx")], self._state[span(_k.STATE, "kp")],
                       self._cfg[span(_k.CFG, "kf")])
        # the default problem (six unknowns, RLS) runs the specialised kernel
        self._fast = n == 6 and method == _k.METHOD_RLS
        self._row = np.empty((1, RAW.SIZE))

    def _restore(self, state: ForceState) -> None:
        n = self._config.n_unknowns
        if state.n_unknowns != n or not math.isclose(state.dt, self._dt, rel_tol=1e-9):
            raise ValueError(f"a ForceState of {state.n_unknowns} unknowns at dt {state.dt} s "
                             f"cannot continue an estimator of {n} unknowns at {self._dt} s")
        self._state[:] = state.vector
        if self._auto:
            self._wheel_hz = state.wheel_hz
            self._auto_left = state.auto_left
            if state.auto_buffer.size:
                self._auto_buf = [state.auto_buffer.copy()]

    @property
    def config(self) -> ForceConfig:
        """The settings (read-only)."""
        return self._config

    @property
    def dt(self) -> float:
        """Sample time [s] (read-only)."""
        return self._dt

    @property
    def vehicle(self) -> VehicleParams:
        """The believed parameters (change them with :meth:`set_vehicle`)."""
        return self._vehicle

    @property
    def wheel_hz(self) -> float:
        """Cut-off of the wheel filters in use [Hz]."""
        return self._wheel_hz

    @property
    def state(self) -> ForceState:
        """The current state (a copy; continue with ``ForceEstimator(..., state=...)``)."""
        vec = self._state.copy()
        vec.flags.writeable = False
        buf = (np.concatenate(self._auto_buf) if self._auto_buf else np.zeros((0, 4)))
        return ForceState(vector=vec, n_unknowns=self._config.n_unknowns, dt=self._dt,
                          wheel_hz=self._wheel_hz, auto_left=self._auto_left, auto_buffer=buf)

    def set_vehicle(self, vehicle: VehicleParams) -> None:
        """Change the believed parameters (e.g. after identification); the state is kept.

        Parameters
        ----------
        vehicle : VehicleParams
            The new beliefs (SI).
        """
        self._vehicle = vehicle
        self._cfg[span(_k.CFG, "veh")] = _k.vehicle_vector(vehicle)
        tyre = _tyre_vector(vehicle) if self._config.split != "load" else None
        self._cfg[span(_k.CFG, "tyre")] = tyre if tyre is not None else 0.0
        if tyre is not None and self._config.split == "tyre-front":
            self._cfg[_k.CFG.TYRE + _t.TYRE.ON] = 2.0

    def set_param_sd(self, param_sd: dict) -> None:
        """Change the relative sds of the believed parameters (e.g. after identification).

        Parameters
        ----------
        param_sd : dict of str to float [-]
            As ``ForceConfig.param_sd`` (missing keys 0).
        """
        self._config = dataclasses.replace(self._config, param_sd=dict(param_sd))
        self._cfg[span(_k.CFG, "psd")] = self._config.psd_vector()

    def _set_filters(self) -> None:
        c = self._config
        coeffs = filter_coefficients(self._dt, c.svf_hz, c.yaw_hz or c.svf_hz, self._wheel_hz)
        self._cfg[span(_k.CFG, "svf")] = coeffs.ravel()

    def _run(self, raw: np.ndarray) -> ForceResult:
        """Raw channels (N, 16) (layout RAW) through the kernel; the state carried on. The
        kernel makes samples beyond their range NaN in its input: it gets a copy."""
        raw = np.array(raw, dtype=float, order="C")
        out = np.empty((raw.shape[0], _k.OUT.SIZE))
        self._run_into(raw, out)
        return _result(out, self._config.fres, self.state)

    def _run_into(self, raw, out) -> None:
        """The kernel over raw (N, 16) into out (N, OUT.SIZE), with the automatic wheel cut-off
        decided after the first noise_window seconds."""
        n_samples = raw.shape[0]
        k = 0
        if self._auto_left > 0:
            k = min(self._auto_left, n_samples)
            self._kernel(raw[:k], out[:k])
            self._auto_buf.append(raw[:k, RAW.OMEGA:RAW.OMEGA + 4].copy())
            self._auto_left -= k
            if self._auto_left == 0:
                self._choose_wheel_cutoff()
        if k < n_samples:
            self._kernel(raw[k:], out[k:])

    def _choose_wheel_cutoff(self) -> None:
        history = np.ascontiguousarray(np.concatenate(self._auto_buf))
        self._auto_buf = []
        c = self._config
        hz = choose_wheel_cutoff(history, self._dt, float(c.svf_hz), c.fx_noise_tol,
                                 self._vehicle.jw, self._vehicle.rw, AUTO_MIN_HZ)
        if hz is None:
            return
        self._wheel_hz = hz
        self._set_filters()
        # bumpless handover (docs/notes/forces.md): the wheel filters continue from the state
        # the chosen filter would have now had it run from the first sample
        svf = self._cfg[span(_k.CFG, "svf")].reshape(RAW.SIZE, 8)
        wheel = rerun_filters(history, svf[RAW.OMEGA:RAW.OMEGA + 4])
        svf_state = self._state[span(_k.STATE, "svf")].reshape(RAW.SIZE, SVF_STATE)
        svf_state[RAW.OMEGA:RAW.OMEGA + 4] = wheel

    def _kernel(self, raw, out) -> None:
        if self._fast:
            _k._forces_run6(raw, self._cfg, self._state, out)
        else:
            _k._forces_run(raw, self._cfg, self._state, out)

    def step(self, sample) -> ForceSample:
        """Process one sample.

        Parameters
        ----------
        sample : mapping
            Contract channel name -> value (SI, ISO 8855): at least :data:`REQUIRED`.

        Returns
        -------
        ForceSample
            Its estimates, on a fresh output row (earlier samples are not overwritten).

        Notes
        -----
        One kernel call on the carried state, the kernel of :func:`estimate_forces`: a stream
        of steps equals one batch bitwise.
        """
        row = self._row
        row[0] = _get_raw(sample)
        out = np.empty((1, _k.OUT.SIZE))
        if self._auto_left > 0:
            self._run_into(row, out)
        elif self._fast:
            _k._forces_run6(row, self._cfg, self._state, out)
        else:
            _k._forces_run(row, self._cfg, self._state, out)
        return ForceSample(out[0], self._config.fres)


def estimate_forces(df: pd.DataFrame, vehicle: VehicleParams | None = None,
                    config: ForceConfig | None = None, state: ForceState | None = None, *,
                    switch: tuple[float, VehicleParams] | None = None) -> ForceResult:
    """Batch force estimation over a log.

    Parameters
    ----------
    df : pandas.DataFrame
        Log table: ``t`` [s] uniformly sampled and the channels of :data:`REQUIRED` (contract
        names, SI, ISO 8855).
    vehicle : VehicleParams, optional
        The parameters the estimator believes (default: the built-in sedan).
    config : ForceConfig, optional
        Settings (default :data:`DEFAULT_CONFIG`).
    state : ForceState, optional
        The final state of an earlier call (``result.state``): this log continues that one,
        with the numbers of one call over both bitwise.
    switch : tuple of (float [s], VehicleParams[, dict]), optional
        From time ``switch[0]`` on, believe ``switch[1]`` (identified parameters) and, when
        given, the relative parameter sds ``switch[2]`` (as ``ForceConfig.param_sd``).

    Returns
    -------
    ForceResult
        Per-sample estimates on df's rows, with the final state.

    Raises
    ------
    InputError
        For a missing or non-numeric channel, or a time column that is not uniform (or, with
        ``state``, not at that state's sample time).
    """
    config = config or DEFAULT_CONFIG
    check_channels(df)
    t = df["t"].to_numpy(dtype=float)
    dt = sample_time(t)
    if state is not None:
        if len(t) < 2:
            dt = state.dt
        elif not math.isclose(dt, state.dt, rel_tol=0.01):
            raise InputError(f"sample time {dt:.6g} s; the state continued is at "
                             f"{state.dt:.6g} s", channel="t")
        else:
            dt = state.dt
    est = ForceEstimator(vehicle, config, dt=dt, state=state)
    raw = raw_matrix(df)
    if switch is None:
        return est._run(raw)
    k = int(np.searchsorted(t, switch[0]))
    first = est._run(raw[:k])
    est.set_vehicle(switch[1])
    if len(switch) > 2:
        est.set_param_sd(switch[2])
    second = est._run(raw[k:])
    return _concat(first, second)


def regressor(delta: float, p: VehicleParams, fres: bool = False) -> np.ndarray:
    """The regressor W(delta) of [K eq 28].

    Parameters
    ----------
    delta : float [rad]
        Road-wheel steer angle, positive to the left.
    p : VehicleParams
        The vehicle (SI).
    fres : bool
        Add the 7th column (F_res).

    Returns
    -------
    numpy.ndarray, shape (7, 6) or (7, 7) [1/kg, m/(kg m^2), rad/(N m s^2)]
        Rows a_x [m/s^2], a_y [m/s^2], r_dot [rad/s^2] and the four wheel rows [rad/s^2], per N
        of the unknowns.
    """
    w = np.zeros((_k.ROW.SIZE, 7 if fres else 6))
    _k._fill_w(w, float(delta), _k.vehicle_vector(p), fres)
    return w


def vertical_loads(ax, ay, p: VehicleParams) -> np.ndarray:
    """The estimator's quasi-static loads (docs/methods.md §A), floored at 0.

    Parameters
    ----------
    ax : float or array_like, shape (N,) [m/s^2]
        Longitudinal acceleration, ISO 8855, positive forward.
    ay : float or array_like, shape (N,) [m/s^2]
        Lateral acceleration, ISO 8855, positive to the left.
    p : VehicleParams
        The vehicle.

    Returns
    -------
    numpy.ndarray, shape (N, 4) [N]
        Fz FL FR RL RR (a scalar input gives one row).
    """
    ax = np.atleast_1d(np.asarray(ax, dtype=float))
    ay = np.atleast_1d(np.asarray(ay, dtype=float))
    return wheel_loads(p, ax, ay, fz_min=0.0)
