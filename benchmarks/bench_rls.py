"""Speed of the VEF-RLS core and the force estimator, side by side with the alternatives.

Problem of the tyre-force estimator: p = 7 outputs, n = 6 unknowns per sample, 1 kHz.
Compared in one run: the numba batch kernel, the streaming object (one Python call per
sample), a straightforward numpy implementation of the same update (METHODS.md §C steps 1-4 in
matrix form), and padasip's FilterRLS (single-output, so 7 ``adapt`` calls per sample: the same
row-by-row work). Also the whole force estimator (filters + regressor + RLS) on a log.

Run: ``python benchmarks/bench_rls.py [--quick]`` (prints; keep it short, the machine is shared).
Rates are per CPU-second of this process (samples/s/core), best of a few repeats. BLAS is held
to one thread: everything measured is single-threaded, and the idle BLAS threads' spin-wait
after a numpy call would otherwise be charged to whatever is timed next.

Targets of issue 4 §6, stated there for "the estimation core": >= 1 M samples/s per core in
batch, a streaming step <= 10 us from Python. The script prints them for the bare RLS core
(generic kernel, dense random 7 x 6 problem) and for the whole force estimator (what a user
runs: filters, loads, W, RLS, sd, Fy split), the latter also against its generic reference
kernel, measured side by side.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from contactpatch.estimators.rls import RLSConfig, RLSEstimator, RLSState, rls_batch  # noqa: E402


def problem(n_samples: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    ws = rng.normal(size=(n_samples, 7, 6))
    a = rng.normal(size=6) * 100
    ys = ws @ a + rng.normal(size=(n_samples, 7))
    return ys, ws


def naive_numpy(ys, ws, cfg: RLSConfig):
    a = np.zeros(6)
    p = np.eye(6) * 1e3
    for y, w in zip(ys, ws, strict=True):
        lam = float(np.clip(cfg.lam0 * (1 - np.linalg.norm(p, "fro") / cfg.k0), 0, cfg.lam0))
        mu = np.exp(-lam * cfg.dt)
        k = p @ w.T @ np.linalg.inv(mu / cfg.dt * np.eye(7) + w @ p @ w.T)
        a = a + k @ (y - w @ a)
        p = (p - k @ w @ p) / mu
        p = 0.5 * (p + p.T)
    return a


def best_of(fn, repeat=3):
    """Best CPU time of this process [s] (``time.process_time``: per core, so a shared,
    loaded machine does not deflate the rates; everything here is single-threaded)."""
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return min(times)


def main(quick: bool = False) -> None:
    cfg = RLSConfig(k0=1e5)
    n_batch = 100_000 if quick else 400_000
    n_slow = 2_000 if quick else 5_000
    ys, ws = problem(n_batch)
    st = RLSState.initial(np.zeros(6), np.eye(6) * 1e3)
    rls_batch(ys[:10], ws[:10], st, cfg)  # compile / load the cache
    t_batch = best_of(lambda: rls_batch(ys, ws, st, cfg))
    rate_batch = n_batch / t_batch

    flt = RLSEstimator(np.zeros(6), np.eye(6) * 1e3, cfg)
    n_stream = 20_000 if quick else 50_000

    def stream():
        step = flt.step
        for k in range(n_stream):
            step(ys[k], ws[k])

    t_stream = best_of(stream, 2)
    us_step = 1e6 * t_stream / n_stream

    t_np = best_of(lambda: naive_numpy(ys[:n_slow], ws[:n_slow], cfg), 1)
    rate_np = n_slow / t_np

    rate_pa = float("nan")
    try:
        import padasip as pa

        filt = pa.filters.FilterRLS(6, mu=0.99, eps=1e-3)

        def run_pa():
            for k in range(n_slow):
                for r in range(7):
                    filt.adapt(ys[k, r], ws[k, r])

        rate_pa = n_slow / best_of(run_pa, 1)
    except ImportError:
        pass

    def verdict(ok: bool) -> str:
        return "meets" if ok else "MISSES"

    print(f"load average {os.getloadavg()[0]:.2f} (2 cores shared); rates per CPU-second")
    print("Estimation core: VEF-RLS, p = 7 outputs, n = 6 unknowns per sample (dense random W)")
    print(f"  numba batch kernel      {rate_batch / 1e6:8.2f} M samples/s "
          f"(1 h at 1 kHz in {3.6e6 / rate_batch:.2f} s)  "
          f"{verdict(rate_batch >= 1e6)} >= 1 M/s batch")
    print(f"  streaming step()        {us_step:8.2f} us/sample from Python "
          f"({1e6 / us_step / 1e3:.0f} k samples/s)  {verdict(us_step <= 10)} <= 10 us")
    print(f"  numpy, same update      {rate_np / 1e3:8.2f} k samples/s   "
          f"batch is {rate_batch / rate_np:,.0f}x faster, step() "
          f"{1e6 / rate_np / us_step:.0f}x")
    print(f"  padasip FilterRLS x7    {rate_pa / 1e3:8.2f} k samples/s   "
          f"batch is {rate_batch / rate_pa:,.0f}x faster")

    # whole force estimator on a synthetic log (filters + regressor + loads + RLS + sd)
    import pandas as pd

    from contactpatch.conventions import WHEELS
    from contactpatch.estimators._conditioning import RAW_CHANNELS as _RAW_COLS
    from contactpatch.estimators.forces import ForceEstimator, estimate_forces
    from contactpatch.vehicle.params import load_vehicle

    n_log = 200_000 if quick else 600_000
    t = np.arange(n_log) * 1e-3
    s = np.sin(2 * np.pi * 0.5 * t)
    cols = {"t": t, "steer_angle": 0.03 * s, "yaw_rate": 0.2 * s, "ax": -2 + s, "ay": 5 * s}
    for w in WHEELS:
        cols[f"omega_{w}"] = 80 - 0.1 * t
        cols[f"drive_torque_{w}"] = np.zeros(n_log)
        cols[f"brake_torque_{w}"] = 300 + 100 * s
    df = pd.DataFrame(cols)
    car = load_vehicle()
    estimate_forces(df.iloc[:1000], car)
    t_fe = best_of(lambda: estimate_forces(df, car), 3)
    rate_fe = n_log / t_fe

    # the same log through the generic reference kernel (same numbers bitwise)
    from contactpatch.estimators._conditioning import raw_matrix

    raw = raw_matrix(df)

    def generic():
        est = ForceEstimator(car, dt=1e-3)
        est._fast = False
        est._run(raw)

    generic()
    rate_gen = n_log / best_of(generic, 2)
    print("Whole force estimator (SVF + loads + W + VEF-RLS + sd + Fy split), synthetic 1 kHz log")
    print(f"  estimate_forces batch   {rate_fe / 1e6:8.2f} M samples/s "
          f"(1 h at 1 kHz in {3.6e6 / rate_fe:.2f} s)  {verdict(rate_fe >= 1e6)} >= 1 M/s batch; "
          f"{rate_fe / rate_batch:.2f} x the bare RLS core")
    print(f"  generic kernel          {rate_gen / 1e6:8.2f} M samples/s   "
          f"the specialised kernel is {rate_fe / rate_gen:.2f}x faster")

    # the trust terms side by side: the seed's estimator (load split, noise-only sd) and each
    # term alone, same log, same process
    from contactpatch.estimators.forces import ForceConfig

    variants = (("seed (load split, noise sd)", ForceConfig(split="load", param_sd={})),
                ("+ parameter-aware sd", ForceConfig(split="load")),
                ("+ tyre-curve split", ForceConfig(param_sd={})))
    for label, cfg in variants:
        estimate_forces(df.iloc[:1000], car, cfg)
        rate = n_log / best_of(lambda cfg=cfg: estimate_forces(df, car, cfg), 3)
        print(f"  {label:28s}{rate / 1e6:6.2f} M samples/s   the default (all terms) is "
              f"{rate_fe / rate:.2f} x its rate")

    # streaming: one step(dict) per sample, after the 0.5 s automatic cut-off window
    est = ForceEstimator(car, dt=1e-3)
    records = df[list(_RAW_COLS)].iloc[:n_stream + 600].to_dict("records")
    for rec in records[:600]:
        est.step(rec)
    rest = records[600:]

    def stream_fe():
        step = est.step
        for rec in rest:
            step(rec)

    us_fe = 1e6 * best_of(stream_fe, 3) / len(rest)
    print(f"  ForceEstimator.step()   {us_fe:8.2f} us/sample from Python "
          f"(a dict of 16 channels in, a ForceSample out)  {verdict(us_fe <= 10)} <= 10 us; "
          f"{us_fe / us_step:.1f} x RLSEstimator.step")

if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
