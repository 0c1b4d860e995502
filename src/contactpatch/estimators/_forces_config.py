"""The force estimator's settings: :class:`ForceConfig`, the defaults of its trust terms and
of method kf, and the packed parameter vectors they become (:mod:`._forces_trust` layouts).

Split from :mod:`contactpatch.estimators.forces` (the public face, which re-exports them);
the reasons behind the defaults are in docs/forces.md.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from contactpatch.errors import InputError
from contactpatch.estimators import _forces_kernels as _k
from contactpatch.estimators import _forces_trust as _t
from contactpatch.estimators._conditioning import SVF_HZ, TAU_OFFSET, TAU_OFFSET_AX
from contactpatch.estimators._layout import span

_METHODS = ("vef", "fixed", "ls", "vef-freeze", "kf")

PARAM_SD = {"m": 0.05, "iz": 0.035, "lf": 0.035, "rw": 0.01, "brake_gain": 0.10,
            "drive_gain": 0.025, "acc_scale": 0.0, "ay_offset": 0.0}
"""Default relative sds [-] of the believed parameters (docs/forces.md, "Parameter-aware sd"):
[K]'s robustness errors (m +10 %, Iz +7 %, Lf +7 %) read as 2 sigma; the rolling radius 1 %
(wear, pressure); the brake-torque gain 10 % and the drive torque 2.5 % (docs/sensors.md's
+-10 % pressure model and +-5 % engine estimate read as 2 sigma, the brake rounded up for the
pad friction); the accelerometers' scale and a_y offset 0 (a bench log has none; see
:data:`PARAM_SD_PRODUCTION`). All relative except ``ay_offset`` [m/s^2]."""

PARAM_SD_PRODUCTION = {**PARAM_SD, "acc_scale": 0.01, "ay_offset": 0.15}
"""The defaults for a production-profile log: docs/sensors.md's accelerometer scale factor
+-1 % (1 sigma here, misalignment included) and an a_y offset of 0.15 m/s^2 left after the
compensations (roll gradient believed within ~1 deg/g at 0.7 g and the learnt offset's
lag)."""

PARAM_SD_IDENTIFIED = {"m": 0.02, "iz": 0.03, "lf": 0.02}
"""Relative sds [-] of identified parameters: the identification's acceptance bounds
(``IdentificationConfig.max_sd``, ``max_sd_iz``; Lf's bound is 2 % of the wheelbase, used here
as 2 % of Lf, conservative since Lf < L)."""
ALARM_SENSOR_SD = {"bench": (0.0, 0.0, 0.0, 0.0), "production": (0.0, 0.03, 0.01, 0.017)}
"""Consistency test: 1-sigma relative errors (brake-torque gain per wheel, drive-torque gain
per wheel, accelerometer scale; the a_y seen in a_x [rad]) by sensor profile, independent
between wheels. Production (docs/sensors.md): drive torque +-5 % (uniform: 2.9 %); IMU scale
+-1 % with misalignment (1 %); cross-axis and mounting 1 deg (0.017 rad) of a_y in a_x. The
brake gain is the fault the test detects, so it gets none: the pads' +-15 % (8.7 %) with the
pressure model's +-10 % would be 11 %, which delays the detection of a 20 % brake-gain error
from 1.2-1.3 s to 2.6-3.4 s with no false alarm removed (docs/forces.md)."""

_RLS_MODE = {"vef": "vef", "fixed": "fixed", "ls": "vef", "vef-freeze": "vef-freeze",
             "kf": "vef"}
_METHOD_ID = {"ls": _k.METHOD_LS, "kf": _k.METHOD_KF}

KF_ROW_SD = {"none": (0.05, 0.05, 0.2, 1.0, 1.0, 1.0, 1.0),
             "paper": (0.1, 0.1, 0.3, 2.0, 2.0, 2.0, 2.0),
             "production": (0.15, 0.3, 0.5, 5.0, 5.0, 5.0, 5.0)}
"""Method kf: measurement sds per row (a_x, a_y [m/s^2], r_dot [rad/s^2], the four wheel rows
[rad/s^2]) by sensor profile (docs/forces.md, "Kalman filter": the profiles' noise after the
filters, floored by the model error seen on clean runs)."""

KF_PROCESS = {"q_fx": 3000.0, "q_fy": 6000.0, "q_beta": 0.001, "q_bax": 0.003, "p0_f": 5000.0,
              "p0_beta": 0.03, "p0_bax": 0.6}
"""Method kf: random-walk densities (Fx, Fy [N/sqrt(s)], brake-gain error [1/sqrt(s)], a_x
offset [m/s^2/sqrt(s)]) and initial sds (forces [N], brake-gain error [-], a_x offset
[m/s^2]; docs/sensors.md's +-60 mg)."""


@dataclass(frozen=True)
class ForceConfig:
    """Settings of the force estimator (defaults: docs/notes/forces.md, "Defaults").

    Parameters
    ----------
    method : {"vef", "fixed", "ls", "vef-freeze", "kf"}
        Bounded-gain variable forgetting [K]; fixed forgetting at ``lam_fixed``; memoryless
        per-sample least squares; bounded-gain forgetting with P frozen above k0; a Kalman
        filter with the forces as random walks and bias states for the brake gain and the a_x
        offset (:data:`KF_ROW_SD`, :data:`KF_PROCESS`).
    lam0 : float [1/s]
        Maximum forgetting rate of the bounded-gain law (docs/methods.md §C eq 18).
    k0 : float [unit of P]
        Gain bound of that law.
    lam_fixed : float [1/s]
        Forgetting rate of method "fixed".
    fres : bool
        Estimate the 7th unknown F_res.
    svf_hz : float [Hz]
        Cut-off of the state-variable filter (docs/methods.md §B).
    yaw_hz : float or None [Hz]
        Cut-off of the yaw-rate filter, whose derivative is r_dot (None: svf_hz).
    wheel_hz : float, "auto" or None [Hz]
        Cut-off of the wheel-speed filters, whose derivatives are omega_dot (None: svf_hz;
        "auto": chosen from the wheel-speed noise of the first ``noise_window`` seconds).
    filter_all : bool
        Pass a_x, a_y, delta and the torques through the svf_hz filter too (equal delay on every
        row); otherwise they are used as measured.
    sd_tau : float [s]
        Time constant of the residual-variance estimate.
    p0_scale : float [-]
        Multiplies the published P(0).
    noise_window : float [s]
        Length of the start of the log that decides the automatic wheel cut-off.
    fx_noise_tol : float [N]
        Target Fx noise of the automatic wheel cut-off.
    compensate_attitude : bool
        Invert the accelerometers' quasi-static roll and pitch (the believed vehicle's
        ``roll_gradient``, ``pitch_gradient``) and refer them from the cluster
        (``esc_position``) to the CoG, as a production ESC does (docs/sensors.md). Off by
        default: a `none` or `paper` log has no gravity in its accelerometers; the runner
        switches it on for production logs.
    learn_offsets : bool
        Learn the yaw-rate and ay offsets online while driving straight and the ax offset
        against the wheel speeds' derivative in free rolling (from zero; until the first
        straight samples the offsets are 0, i.e. uncompensated; docs/sensors.md).
    tau_offset : float [s]
        Time constant of the learnt yaw-rate and ay offsets.
    tau_offset_ax : float [s]
        Time constant of the learnt ax offset.
    param_sd : dict of str to float [-], or None
        Relative sds of the believed parameters (keys of :data:`PARAM_SD`; missing keys 0);
        their first-order effect ``J_p Sigma_p J_p^T`` is added to every ``_sd``. None: the
        defaults :data:`PARAM_SD`; ``{}``: the noise-driven sd only.
    split : {"tyre-front", "tyre", "load"}
        Split of the axle lateral forces between the wheels: at a common slip angle on the
        believed tyre's curve at the front axle and by the loads at the rear (default), on
        the tyre's curve at both axles, or in the ratio of the loads (the seed's method).
        Per axle, the tyre curve is better at the front on S1-S3 and at the rear only on S1
        (docs/forces.md).
    alarm_tol : float [-]
        Consistency test: the relative mismatch of the longitudinal balance tolerated (model
        error allowance), as a share of sum |Fx|.
    alarm_floor : float [N]
        Its absolute allowance (noise and drag changes).
    alarm_threshold : float [-]
        Windowed NIS above which ``consistent`` is False.
    alarm_window : float [s]
        Time constant of the NIS window.
    kf_noise : {"none", "paper", "production"}
        Method kf: the sensor profile whose row noises it assumes (:data:`KF_ROW_SD`).
    alarm_sensors : {"bench", "production"}
        Consistency test: the structured sensor errors its variance allows for
        (:data:`ALARM_SENSOR_SD`: none on a bench log; per-wheel brake and drive gains and the
        accelerometer scale of the production profile).

    Raises
    ------
    ValueError
        For an unknown method.
    """

    method: str = "vef"
    lam0: float = 400.0
    k0: float = 4e8
    lam_fixed: float = 10.05
    fres: bool = False
    svf_hz: float = SVF_HZ
    yaw_hz: float | None = 20.0
    wheel_hz: float | str | None = "auto"
    filter_all: bool = False
    sd_tau: float = 0.5
    p0_scale: float = 1.0
    noise_window: float = 0.5
    fx_noise_tol: float = 5.0
    compensate_attitude: bool = False
    learn_offsets: bool = False
    tau_offset: float = TAU_OFFSET
    tau_offset_ax: float = TAU_OFFSET_AX
    param_sd: dict | None = None
    split: str = "tyre-front"
    alarm_tol: float = 0.05
    alarm_floor: float = 150.0
    alarm_threshold: float = 4.0
    alarm_window: float = 0.2
    kf_noise: str = "paper"
    alarm_sensors: str = "bench"

    def __post_init__(self):
        if self.alarm_sensors not in ALARM_SENSOR_SD:
            raise InputError(f"alarm sensors '{self.alarm_sensors}'; choose "
                             f"{', '.join(ALARM_SENSOR_SD)}", channel="alarm_sensors")
        if self.method not in _METHODS:
            raise InputError(f"force estimator method '{self.method}'; choose "
                             f"{', '.join(_METHODS)}", channel="method")
        if self.method == "kf" and (self.fres or self.kf_noise not in KF_ROW_SD):
            raise InputError(f"method kf: fres must be off and kf_noise one of "
                             f"{', '.join(KF_ROW_SD)} (got {self.kf_noise})", channel="kf_noise")
        if self.split not in ("tyre", "tyre-front", "load"):
            raise InputError(f"lateral split '{self.split}'; choose tyre, tyre-front, load",
                             channel="split")
        for key, val in (self.param_sd or {}).items():
            if key not in _t.PAR_NAMES or not (val >= 0.0 and math.isfinite(val)):
                raise InputError(f"parameter sd {key}={val}; keys {', '.join(_t.PAR_NAMES)}, "
                                 "values >= 0 (relative, 0.05 = 5 %)", channel="param_sd")

    def __hash__(self):
        return hash((self.method, self.split, tuple(sorted((self.param_sd or {}).items()))))

    def psd_vector(self) -> np.ndarray:
        """Relative sds [-] in the order of ``_forces_trust.PAR_NAMES``."""
        psd = PARAM_SD if self.param_sd is None else self.param_sd
        return np.array([float(psd.get(k, 0.0)) for k in _t.PAR_NAMES])

    @property
    def n_unknowns(self) -> int:
        """6, or 7 with F_res."""
        return 7 if self.fres else 6



ALARM_TAU_Z = 0.1
"""Time constant [s] of the consistency test's residual low-pass."""
ALARM_TAU_SLOW = 5.0
"""Time constant [s] of its learnt offset (aero drag, grade, accelerometer offset)."""
ALARM_AX_GATE = 1.0
"""|a_x| [m/s^2] below which that offset learns (a mass error shows only under a_x)."""


def _alarm_vector(config: ForceConfig, dt: float) -> np.ndarray:
    v = np.zeros(_t.ALARM.SIZE)
    v[_t.ALARM.ALPHA_Z] = 1.0 - math.exp(-dt / ALARM_TAU_Z)
    v[_t.ALARM.ALPHA_W] = 1.0 - math.exp(-dt / config.alarm_window)
    v[_t.ALARM.TAU_SLOW] = 1.0 - math.exp(-dt / ALARM_TAU_SLOW)
    v[_t.ALARM.FLOOR] = config.alarm_floor
    v[_t.ALARM.TOL] = config.alarm_tol
    v[_t.ALARM.AX_GATE] = ALARM_AX_GATE
    v[_t.ALARM.THRESHOLD] = config.alarm_threshold
    (v[_t.ALARM.SD_BRAKE], v[_t.ALARM.SD_DRIVE], v[_t.ALARM.SD_ACC],
     v[_t.ALARM.SD_CROSS]) = ALARM_SENSOR_SD[config.alarm_sensors]
    return v


def _kf_vector(config: ForceConfig) -> np.ndarray:
    v = np.zeros(_t.KF.SIZE)
    v[span(_t.KF, "r")] = KF_ROW_SD[config.kf_noise]
    for key, val in KF_PROCESS.items():
        v[getattr(_t.KF, key.upper())] = val
    return v


@functools.lru_cache(maxsize=16)
def _tyre_cached(path: str, overrides: tuple) -> np.ndarray | None:
    from contactpatch.tyre.magic_formula import load_tyre

    try:
        tyre = load_tyre(path, overrides=dict(overrides), zero_shifts=True)
    except (InputError, OSError, ValueError, KeyError):
        return None
    c = tyre.coefficient
    v = np.zeros(_t.TYRE.SIZE)
    v[_t.TYRE.FZ0] = c("LFZO") * tyre.fnomin
    lmuy = c("LMUY")
    v[_t.TYRE.PCY1] = c("PCY1")
    v[_t.TYRE.PDY1] = c("PDY1") * lmuy
    v[_t.TYRE.PDY2] = c("PDY2") * lmuy
    v[_t.TYRE.PEY1] = c("PEY1")
    v[_t.TYRE.PEY2] = c("PEY2")
    v[_t.TYRE.PKY1] = abs(c("PKY1"))
    v[_t.TYRE.PKY2] = c("PKY2")
    v[_t.TYRE.ON] = 1.0
    if not np.all(np.isfinite(v)) or v[_t.TYRE.PKY2] == 0.0 or v[_t.TYRE.PCY1] == 0.0:
        return None
    v.flags.writeable = False
    return v


def _tyre_vector(vehicle) -> np.ndarray | None:
    """The believed tyre's lateral curve (layout ``_forces_trust.TYRE``), None if unreadable
    (the split then falls back to the loads)."""
    return _tyre_cached(str(vehicle.tyre_file), tuple(vehicle.tyre_overrides))
