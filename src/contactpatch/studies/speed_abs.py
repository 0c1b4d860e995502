"""The vehicle-speed estimate under ABS braking on production sensors, over a case grid.

Straight braking (bench manoeuvre ``straight-braking``: 1.5 s at steady speed, then a pedal
ramp; the ABS cycles the wheels past their peak) on dry and wet asphalt, cobblestone and snow,
from 60, 90 and 120 km/h, sedan and suv (each with its own Magic Formula tyre), production
sensors (toothed-wheel speeds at the 200 Hz ESC task, MEMS IMU with gravity, offsets and scale
errors; docs/sensors.md), the threshold ABS (docs/abs.md) by default, noise seeds. The truth is
the plant's ``true_vx`` (CoG speed along body x).

Per case, over the ABS braking samples (from the first sample with any wheel's ABS active
until the brake is released, with ``true_vx`` above :data:`V_MIN`): the RMS and max of
(v_hat - v)/v [%], and how often the 95 % band ``v_hat +- 1.96 sd`` covers v. The summary
gives the median and the worst case of the RMS and the pooled coverage (docs/speed_abs.md).

    python -m contactpatch.studies.speed_abs --seeds 4 [--abs legacy] [--baseline]
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np
import pandas as pd

from contactpatch.conventions import WHEELS
from contactpatch.estimators.speed import SpeedConfig, config_for_log, estimate_speed
from contactpatch.vehicle.params import load_vehicle

ROADS = ("asphalt_dry", "asphalt_wet", "cobblestone_dry", "snow")
"""The surfaces of the grid."""
SPEEDS_KPH = (60.0, 90.0, 120.0)
"""Initial speeds [km/h]."""
VEHICLES = ("sedan", "suv")
"""The vehicles (truth and belief)."""
V_MIN = 3.0
"""Lowest true speed scored [m/s] (evaluate.speed.V_MIN)."""
BRAKE_ON = 50.0
"""Brake torque [N m] above which a wheel is braked (evaluate.speed.BRAKE_ON)."""
TARGET_RMS_PCT = 1.0
"""Target: RMS speed error <= 1 % of speed under ABS braking, every case."""
TARGET_COVER = (0.90, 0.99)
"""Target: the 95 % band covers the truth in 90-99 % of the samples."""


def abs_braking_mask(df: pd.DataFrame) -> np.ndarray:
    """The ABS braking samples of a straight-braking log.

    Parameters
    ----------
    df : pandas.DataFrame
        Bench log with ``true_vx`` [m/s], ``true_abs_active_<w>`` and ``brake_torque_<w>``
        [N m].

    Returns
    -------
    numpy.ndarray of bool, shape (n,)
        From the first sample with any wheel's ABS active, while any wheel is braked above
        :data:`BRAKE_ON` and ``true_vx`` > :data:`V_MIN`.
    """
    active = (df[[f"true_abs_active_{w}" for w in WHEELS]].to_numpy(float) > 0.5).any(axis=1)
    braked = (df[[f"brake_torque_{w}" for w in WHEELS]].to_numpy(float) > BRAKE_ON).any(axis=1)
    started = np.cumsum(active) > 0
    return started & braked & (df["true_vx"].to_numpy(float) > V_MIN)


def score(df: pd.DataFrame, vx: np.ndarray, vx_sd: np.ndarray) -> dict:
    """Speed error and band coverage of one estimate under ABS braking.

    Parameters
    ----------
    df : pandas.DataFrame
        The bench log (truth columns).
    vx, vx_sd : numpy.ndarray, shape (n,) [m/s]
        The estimate and its sd.

    Returns
    -------
    dict
        ``samples``; ``rms_pct``, ``max_pct`` [% of v]; ``cover95`` [-] (fraction of samples
        with |v_hat - v| <= 1.96 sd); ``e_onset`` [m/s] (error at the first scored sample);
        ``e_end`` [m/s] (at the last); ``z`` (the errors over sd, for pooling).
    """
    m = abs_braking_mask(df)
    if not m.any():
        raise ValueError("no ABS braking sample in the log")
    v = df["true_vx"].to_numpy(float)[m]
    e = np.asarray(vx)[m] - v
    z = e / np.asarray(vx_sd)[m]
    return {"samples": int(m.sum()), "rms_pct": float(100 * np.sqrt(np.mean((e / v) ** 2))),
            "max_pct": float(100 * np.max(np.abs(e / v))),
            "cover95": float(np.mean(np.abs(z) <= 1.96)), "e_onset": float(e[0]),
            "e_end": float(e[-1]), "z": z}


def run_case(vehicle: str, road: str, speed_kph: float, seed: int, abs: str = "threshold",
             baseline: bool = False) -> dict:
    """Simulate one case, estimate the speed and score it.

    Parameters
    ----------
    vehicle, road : str
        Grid values (:data:`VEHICLES`, :data:`ROADS`).
    speed_kph : float [km/h]
        Initial speed.
    seed : int [-]
        Sensor seed.
    abs : str
        The bench's ABS (``threshold`` or ``legacy``).
    baseline : bool
        Score the estimator as it was before the ABS mode (``SpeedConfig`` with only the pitch
        compensation) instead of :func:`config_for_log`.

    Returns
    -------
    dict
        The case's factors and :func:`score`'s figures.
    """
    from contactpatch.bench.simulate import simulate

    sim = simulate("straight-braking", vehicle=vehicle, road=road, speed_kph=speed_kph,
                   noise="production", seed=seed, abs=abs)
    vp = load_vehicle(vehicle)
    config = (SpeedConfig(compensate_attitude=True) if baseline
              else config_for_log(sim.meta, vp))
    res = estimate_speed(sim.table, vp, config)
    return {"vehicle": vehicle, "road": road, "speed_kph": speed_kph, "seed": seed,
            "abs": abs, **score(sim.table, res.vx, res.vx_sd)}


def run_study(seeds=range(4), abs: str = "threshold", baseline: bool = False,
              roads=ROADS, speeds=SPEEDS_KPH, vehicles=VEHICLES) -> pd.DataFrame:
    """Every case of the grid (roads x speeds x vehicles x seeds).

    Parameters
    ----------
    seeds : iterable of int
        Sensor seeds.
    abs : str
        The bench's ABS.
    baseline : bool
        The estimator before the ABS mode (:func:`run_case`).
    roads, speeds, vehicles : sequences
        The grid's levels (speeds in km/h).

    Returns
    -------
    pandas.DataFrame
        One row per case (:func:`run_case`; the column ``z`` holds each case's array).
    """
    rows = [run_case(veh, road, v, int(s), abs, baseline)
            for s, veh, road, v in itertools.product(seeds, vehicles, roads, speeds)]
    return pd.DataFrame(rows)


def summary(cases: pd.DataFrame) -> dict:
    """The headline figures of a study.

    Parameters
    ----------
    cases : pandas.DataFrame
        :func:`run_study`'s table.

    Returns
    -------
    dict
        ``cases``; ``rms_median_pct``, ``rms_worst_pct`` [%] and the worst case's name;
        ``cover95_pooled`` [-] over every scored sample; ``over_target`` (cases above
        :data:`TARGET_RMS_PCT`).
    """
    z = np.concatenate(list(cases["z"]))
    worst = cases.loc[cases["rms_pct"].idxmax()]
    return {"cases": len(cases), "rms_median_pct": float(cases["rms_pct"].median()),
            "rms_worst_pct": float(worst["rms_pct"]),
            "worst_case": f"{worst['vehicle']} {worst['road']} {worst['speed_kph']:g} km/h "
                          f"seed {worst['seed']}",
            "max_pct_worst": float(cases["max_pct"].max()),
            "cover95_pooled": float(np.mean(np.abs(z) <= 1.96)),
            "over_target": int((cases["rms_pct"] > TARGET_RMS_PCT).sum())}


def by_road(cases: pd.DataFrame) -> pd.DataFrame:
    """Median and worst RMS [%] and the coverage per surface.

    Parameters
    ----------
    cases : pandas.DataFrame
        :func:`run_study`'s table.

    Returns
    -------
    pandas.DataFrame
        Index: road; columns ``rms median %``, ``rms worst %``, ``max |e| %``, ``cover95``.
    """
    g = cases.groupby("road")
    return pd.DataFrame({"rms median %": g["rms_pct"].median(), "rms worst %": g["rms_pct"].max(),
                         "max |e| %": g["max_pct"].max(),
                         "cover95": g["z"].apply(lambda s: float(np.mean(
                             np.abs(np.concatenate(list(s))) <= 1.96)))})


def main(argv=None) -> None:
    """Command line: run the grid and print the summary (module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--abs", default="threshold")
    ap.add_argument("--baseline", action="store_true")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    cases = run_study(range(a.seeds), a.abs, a.baseline)
    print(by_road(cases).round(3).to_string())
    for k, v in summary(cases).items():
        print(f"{k}: {v:.4g}" if isinstance(v, float) else f"{k}: {v}")
    print(f"wall {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
