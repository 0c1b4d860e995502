"""Online friction peak per wheel: braking events found as they happen, fed to the streaming
:class:`~contactpatch.estimators.friction_peak.FrictionPeakEstimator`.

The offline path (:func:`~contactpatch.estimators.friction_peak.identify_log`) makes its
(lambda, mu) samples with a batch pipeline (``friction_samples.compute_samples``: filters run
over the whole log, events found afterwards); that pipeline has no streaming face. Online, each
task step takes, per wheel:

* ``lam = -kappa`` from the speed estimator (braking slip, positive braking; ISO-W kappa);
* ``mu = -Fx / Fz`` from the force estimator (its wheel force, positive traction, and its
  quasi-static load), positive braking;

and runs the event rules of the offline finder (same thresholds, ``FrictionSampleConfig``):
an event starts when the brake torque exceeds ``brake_on`` with ``v > v_min`` and
``lam < lam_lock``; it ends at the first of: brake torque at or below ``brake_on``, a drop of
``release_drop`` below the event's largest brake torque (an ABS or driver release), slip at
``lam_lock``, speed at ``v_min``, ``max_samples`` samples, or a stale or invalid input
("dropout"); after a release or a lock a new event waits for the brake to be released. The
estimator is reset at each event start. Between events a wheel shows the last valid event's
final estimate with status 3 (held), or the fill (status 0, ``FILL`` with sd ``FILL_SD``), as
the offline table does. Outputs are never NaN.
"""

from __future__ import annotations

import numpy as np

from contactpatch.estimators.friction_peak import (
    FILL,
    FILL_SD,
    FrictionPeakConfig,
    FrictionPeakEstimator,
)

__all__ = ["OnlineFriction", "HELD", "NONE"]

NONE, VALID, HELD = 0, 2, 3
"""Status codes used here beside the estimator's own (1 initialising, 2 valid, 4 no peak,
5 implausible): 0 no estimate yet, 3 held."""

_BRAKE_OFF, _RELEASE, _LOCK, _SLOW, _LONG, _DROPOUT = range(6)


class OnlineFriction:
    """lambda*, mu* of the four wheels, one :meth:`step` per task step (module docstring).

    Parameters
    ----------
    config : FrictionPeakConfig, optional
        Settings of the identification and the event thresholds (``config.samples``).
    """

    def __init__(self, config: FrictionPeakConfig | None = None):
        self.config = config or FrictionPeakConfig()
        s = self.config.samples
        self._brake_on, self._v_min = float(s.brake_on), float(s.v_min)
        self._drop, self._lam_lock = float(s.release_drop), float(s.lam_lock)
        self._max_n = int(s.max_samples)
        self._est = [FrictionPeakEstimator(config=self.config) for _ in range(4)]
        self._in = [False] * 4
        self._blocked = [False] * 4
        self._peak = [0.0] * 4
        self._n = [0] * 4
        self._cur = np.zeros((4, 5))
        self._held = np.tile([FILL, FILL, FILL_SD, FILL_SD, NONE], (4, 1)).astype(float)
        self.events = [0] * 4

    def warm(self) -> None:
        """Run the identification kernel once on a throwaway estimator (loads it)."""
        FrictionPeakEstimator(config=self.config).step(0.02, 0.2)

    def step(self, lam: np.ndarray, mu: np.ndarray, brake: np.ndarray, v: float,
             ok: bool) -> np.ndarray:
        """Advance every wheel by one task step.

        Parameters
        ----------
        lam : numpy.ndarray, shape (4,) [-]
            Braking slip per wheel, positive braking (``-kappa``), FL FR RL RR.
        mu : numpy.ndarray, shape (4,) [-]
            Friction ``-Fx/Fz`` per wheel, positive braking.
        brake : numpy.ndarray, shape (4,) [N m]
            Brake torque magnitude per wheel.
        v : float [m/s]
            Vehicle speed, ISO 8855 x.
        ok : bool
            The inputs are fresh and the speed and force estimates valid.

        Returns
        -------
        numpy.ndarray, shape (4, 5)
            Per wheel ``lam*``, ``mu*`` [-], their sd [-], status (module docstring).
        """
        out = np.empty((4, 5))
        for w in range(4):
            tb = float(brake[w])
            if self._in[w]:
                reason = self._end(w, tb, float(lam[w]), v, ok)
                if reason is not None:
                    self._in[w] = False
                    if self._cur[w, 4] == VALID:
                        self._held[w, :4] = self._cur[w, :4]
                        self._held[w, 4] = HELD
                    self._blocked[w] = reason in (_RELEASE, _LOCK, _LONG)
                else:
                    s = self._est[w].step(float(lam[w]), float(mu[w]))
                    self._cur[w] = (s.lam_star, s.mu_star, s.lam_star_sd, s.mu_star_sd,
                                    s.status)
                    self._n[w] += 1
                    self._peak[w] = max(self._peak[w], tb)
            elif self._blocked[w]:
                if tb <= self._brake_on or not ok:
                    self._blocked[w] = False
            elif ok and tb > self._brake_on and v > self._v_min and lam[w] < self._lam_lock:
                self._est[w].reset()
                self._in[w], self._peak[w], self._n[w] = True, tb, 1
                self.events[w] += 1
                s = self._est[w].step(float(lam[w]), float(mu[w]))
                self._cur[w] = (s.lam_star, s.mu_star, s.lam_star_sd, s.mu_star_sd, s.status)
            out[w] = self._cur[w] if self._in[w] else self._held[w]
        bad = ~np.isfinite(out[:, :4]).all(axis=1)
        if bad.any():  # never NaN: a non-finite estimate is no estimate, flagged
            out[bad, :2], out[bad, 2:4], out[bad, 4] = FILL, FILL_SD, NONE
        return out

    def _end(self, w: int, tb: float, lam: float, v: float, ok: bool):
        if not ok:
            return _DROPOUT
        if tb <= self._brake_on:
            return _BRAKE_OFF
        if tb < (1.0 - self._drop) * self._peak[w]:
            return _RELEASE
        if lam >= self._lam_lock:
            return _LOCK
        if v <= self._v_min:
            return _SLOW
        if self._n[w] >= self._max_n:
            return _LONG
        return None
