"""The force estimator's result types: state, per-sample and per-log results (SI, wheel order
FL FR RL RR, ISO-W wheel frames), and the packed-output offsets they read.

Split from :mod:`contactpatch.estimators.forces` (the public face, which re-exports them).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd

from contactpatch.conventions import WHEELS
from contactpatch.estimators import _forces_kernels as _k
from contactpatch.estimators._conditioning import RAW
from contactpatch.estimators._layout import span
from contactpatch.estimators.svf import SVF_STATE


@dataclass(frozen=True)
class ForceState:
    """The estimator's state after a sample (pass it as ``state=`` to continue a log).

    Parameters
    ----------
    vector : numpy.ndarray, shape (STATE.SIZE,)
        The packed state (layout ``_forces_kernels.STATE``), a read-only copy.
    n_unknowns : int [-]
        6, or 7 with F_res.
    dt : float [s]
        Sample time.
    wheel_hz : float [Hz]
        Cut-off of the wheel filters in use.
    auto_left : int [-]
        Samples until the automatic wheel cut-off is chosen (0: chosen, or not automatic).
    auto_buffer : numpy.ndarray, shape (k, 4) [rad/s]
        Wheel speeds buffered for that choice.
    """

    vector: np.ndarray
    n_unknowns: int
    dt: float
    wheel_hz: float
    auto_left: int
    auto_buffer: np.ndarray

    def _field(self, name: str) -> np.ndarray:
        return self.vector[span(_k.STATE, name)].copy()

    @property
    def a(self) -> np.ndarray:
        """Estimate (n,) [N] (a copy): Fx_fl..Fx_rr, Fy_f, Fy_r[, F_res]."""
        return self._field("a")[:self.n_unknowns]

    @property
    def p(self) -> np.ndarray:
        """RLS gain P (n, n) [N^2 s] (a copy)."""
        n = self.n_unknowns
        return self._field("p")[:n * n].reshape(n, n)

    @property
    def svf(self) -> np.ndarray:
        """Filter states (16, 4) (a copy): rows [x, x', u_prev, n_gap], raw-channel order."""
        return self._field("svf").reshape(RAW.SIZE, SVF_STATE)

    @property
    def hold(self) -> np.ndarray:
        """Last valid raw values (16,) (a copy)."""
        return self._field("hold")


@dataclass(frozen=True)
class ForceResult:
    """Per-sample estimates, SI, wheel order FL FR RL RR.

    Parameters
    ----------
    fx : numpy.ndarray, shape (N, 4) [N]
        Longitudinal forces, ISO-W wheel frame, positive traction.
    fy_axle : numpy.ndarray, shape (N, 2) [N]
        Front and rear axle sums of the wheel-frame lateral forces, positive to the left.
    fy : numpy.ndarray, shape (N, 4) [N]
        Per-wheel lateral forces: the axle force split between its wheels (``split``: the
        believed tyre's curve at the front, the loads at the rear, by default).
    fz : numpy.ndarray, shape (N, 4) [N]
        Quasi-static vertical loads, positive pressing on the road.
    fres : numpy.ndarray, shape (N,) [N], or None
        F_res (positive retarding) with ``fres=True``.
    fx_sd : numpy.ndarray, shape (N, 4) [N]
        Approximate 1-sigma of fx: the noise-driven part and the believed parameters'.
    fy_axle_sd : numpy.ndarray, shape (N, 2) [N]
        The same for fy_axle.
    lam : numpy.ndarray, shape (N,) [1/s]
        Forgetting rate.
    valid : numpy.ndarray of bool, shape (N,)
        False where the update was skipped (a non-finite channel).
    nis : numpy.ndarray, shape (N,) [-]
        Windowed normalised innovation of the consistency test (0 with F_res).
    consistent : numpy.ndarray of bool, shape (N,)
        False while the test says the model does not explain the sensors.
    fx_sd_noise : numpy.ndarray, shape (N, 4) [N]
        The noise-driven part of fx_sd (fx_sd also holds the parameter part).
    fy_axle_sd_noise : numpy.ndarray, shape (N, 2) [N]
        The same for fy_axle_sd.
    state : ForceState or None
        The state after the last sample (None for one streaming sample).
    """

    fx: np.ndarray
    fy_axle: np.ndarray
    fy: np.ndarray
    fz: np.ndarray
    fres: np.ndarray | None
    fx_sd: np.ndarray
    fy_axle_sd: np.ndarray
    lam: np.ndarray
    valid: np.ndarray
    nis: np.ndarray
    consistent: np.ndarray
    fx_sd_noise: np.ndarray
    fy_axle_sd_noise: np.ndarray
    state: ForceState | None = None

    def to_frame(self, index=None) -> pd.DataFrame:
        """The contract's est_ columns (docs/contract.md) plus ``est_forces_valid``.

        Parameters
        ----------
        index : pandas.Index, optional
            Row labels (the log's index).

        Returns
        -------
        pandas.DataFrame
            ``est_fx_<w>``, ``est_fy_front``, ``est_fy_rear``, ``est_fy_<w>``, ``est_fz_<w>`` [N],
            their ``_sd`` columns [N] (per-wheel Fy: the axle sd times the share, and the
            split's own uncertainty :data:`SPLIT_SD` of the axle force), ``est_forces_valid``,
            ``est_forces_nis`` [-] and ``est_forces_consistent``.
        """
        cols: dict[str, np.ndarray] = {}
        for i, wname in enumerate(WHEELS):
            cols[f"est_fx_{wname}"] = self.fx[:, i]
            cols[f"est_fx_{wname}_sd"] = self.fx_sd[:, i]
        cols["est_fy_front"] = self.fy_axle[:, 0]
        cols["est_fy_front_sd"] = self.fy_axle_sd[:, 0]
        cols["est_fy_rear"] = self.fy_axle[:, 1]
        cols["est_fy_rear_sd"] = self.fy_axle_sd[:, 1]
        axle = self.fy_axle[:, [0, 0, 1, 1]]
        share = self.fy / np.where(axle == 0, 1.0, axle)
        for i, wname in enumerate(WHEELS):
            cols[f"est_fy_{wname}"] = self.fy[:, i]
            cols[f"est_fy_{wname}_sd"] = np.hypot(share[:, i] * self.fy_axle_sd[:, i // 2],
                                                  SPLIT_SD * axle[:, i])
        for i, wname in enumerate(WHEELS):
            cols[f"est_fz_{wname}"] = self.fz[:, i]
        cols["est_forces_valid"] = self.valid
        cols["est_forces_nis"] = self.nis
        cols["est_forces_consistent"] = self.consistent
        return pd.DataFrame(cols, index=index)


_OUT_A = _k.OUT.A
_OUT_SD = _k.OUT.SD
_FX = slice(_OUT_A + _k.A.FX, _OUT_A + _k.A.FX + 4)
_FY_AXLE = slice(_OUT_A + _k.A.FY_AXLE, _OUT_A + _k.A.FY_AXLE + 2)
_FX_SD = slice(_OUT_SD + _k.A.FX, _OUT_SD + _k.A.FX + 4)
_FY_AXLE_SD = slice(_OUT_SD + _k.A.FY_AXLE, _OUT_SD + _k.A.FY_AXLE + 2)
_FRES = _OUT_A + _k.A.FRES
_FZ = span(_k.OUT, "fz")
_FY = span(_k.OUT, "fy")
_LAM = int(_k.OUT.LAM)
_OK = int(_k.OUT.OK)
_NIS = int(_k.OUT.NIS)
_CONS = int(_k.OUT.CONSISTENT)
_FX_SDN = slice(_k.OUT.SD_NOISE + _k.A.FX, _k.OUT.SD_NOISE + _k.A.FX + 4)
_FY_AXLE_SDN = slice(_k.OUT.SD_NOISE + _k.A.FY_AXLE, _k.OUT.SD_NOISE + _k.A.FY_AXLE + 2)

SPLIT_SD = 0.03
"""Relative sd [-] of the per-wheel lateral split, as a share of the axle force (the tyre-curve
split's error on the seed manoeuvres: docs/forces.md)."""


def _result(out: np.ndarray, fres: bool, state: ForceState | None) -> ForceResult:
    """The fields of a ForceResult as views of the output rows (N, OUT.SIZE)."""
    return ForceResult(fx=out[:, _FX], fy_axle=out[:, _FY_AXLE], fy=out[:, _FY], fz=out[:, _FZ],
                       fres=out[:, _FRES] if fres else None, fx_sd=out[:, _FX_SD],
                       fy_axle_sd=out[:, _FY_AXLE_SD], lam=out[:, _LAM],
                       valid=out[:, _OK] != 0.0, nis=out[:, _NIS],
                       consistent=out[:, _CONS] != 0.0, fx_sd_noise=out[:, _FX_SDN],
                       fy_axle_sd_noise=out[:, _FY_AXLE_SDN], state=state)


class ForceSample:
    """The estimates of one streaming step (the fields of one row of a ForceResult, 1-D).

    Parameters
    ----------
    row : numpy.ndarray, shape (OUT.SIZE,) [SI, packed as the kernel's OUT layout]
        The step's own output row (the fields are views of it, taken on access).
    fres : bool
        Whether the 7th unknown F_res is estimated.

    Notes
    -----
    Fields: ``fx`` (4,), ``fy_axle`` (2,), ``fy`` (4,), ``fz`` (4,), ``fx_sd`` (4,),
    ``fy_axle_sd`` (2,) [N]; ``fres`` [N] float or None; ``lam`` [1/s] float; ``valid`` bool.
    Units, frames and signs as :class:`ForceResult`.
    """

    __slots__ = ("_row", "_fres")

    def __init__(self, row: np.ndarray, fres: bool):
        self._row = row
        self._fres = fres

    fx = property(lambda self: self._row[_FX], doc="(4,) [N] ISO-W, positive traction")
    fy_axle = property(lambda self: self._row[_FY_AXLE], doc="(2,) [N] front, rear; left +")
    fy = property(lambda self: self._row[_FY], doc="(4,) [N] per-wheel Fy, left +")
    fz = property(lambda self: self._row[_FZ], doc="(4,) [N] quasi-static loads")
    fres = property(lambda self: float(self._row[_FRES]) if self._fres else None,
                    doc="[N] F_res, or None")
    fx_sd = property(lambda self: self._row[_FX_SD], doc="(4,) [N] 1-sigma of fx")
    fy_axle_sd = property(lambda self: self._row[_FY_AXLE_SD], doc="(2,) [N] 1-sigma")
    lam = property(lambda self: float(self._row[_LAM]), doc="[1/s] forgetting rate")
    valid = property(lambda self: bool(self._row[_OK] != 0.0), doc="update done")
    nis = property(lambda self: float(self._row[_NIS]), doc="[-] windowed NIS")
    consistent = property(lambda self: bool(self._row[_CONS] != 0.0),
                          doc="the consistency test holds")

    def __repr__(self) -> str:
        def fmt(x):
            return np.array2string(np.asarray(x), precision=1, floatmode="fixed",
                                   suppress_small=True)
        fres = "" if not self._fres else f", fres={self.fres:.1f}"
        return (f"ForceSample(fx={fmt(self.fx)}, fy_axle={fmt(self.fy_axle)}, "
                f"fy={fmt(self.fy)}, fz={fmt(self.fz)}{fres}, lam={self.lam:.4g}, "
                f"valid={self.valid})")

    def to_result(self) -> ForceResult:
        """The same numbers as a one-row ForceResult.

        Returns
        -------
        ForceResult
            Fields of shape (1, k) and (1,); ``state`` None.
        """
        return _result(self._row[None, :], self._fres, None)

    def to_frame(self, index=None) -> pd.DataFrame:
        """One row of the contract's est_ columns (:meth:`ForceResult.to_frame`).

        Parameters
        ----------
        index : pandas.Index, optional
            Row label.

        Returns
        -------
        pandas.DataFrame
            One row.
        """
        return self.to_result().to_frame(index)




def _concat(a: ForceResult, b: ForceResult) -> ForceResult:
    vals = {}
    for f in dataclasses.fields(ForceResult):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "state":
            vals[f.name] = y
        else:
            vals[f.name] = None if x is None else np.concatenate([x, y])
    return ForceResult(**vals)
