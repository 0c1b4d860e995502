"""Speed of the friction-peak and vehicle-speed estimators, side by side with what a user
would otherwise write, and (``--study``) the friction-model choice study.

Run: ``python benchmarks/bench_friction.py [--study]``. Prints ratios measured in this run.

1. Braking events per second (100 samples at 200 Hz, running estimate after every sample):
   the RLS bank and RML+ML against refitting scipy.optimize.least_squares at every sample
   (the obvious online alternative) and against one batch fit at the end (offline).
2. The whole pipeline (speed KF at the log rate + friction samples at 200 Hz + RLS on every
   wheel) on a bench straight-braking log: real-time factor = log duration / compute time.
3. ``--study``: lambda% / %lambda_ACT / mu% of every method on the bench's straight braking,
   Burckhardt and Magic-Formula tyres, without and with paper noise.
4. ``--bound``: the output-error Cramer-Rao sd of lambda* (evaluate.friction.lambda_star_bound)
   with paper noise on the four scored surfaces, for the default straight braking and for 27
   braking-event designs (pedal ramp, demand, slip-only ABS threshold), and the wheel-speed
   noise level at which 2 sd would be 4 %.
5. ``--oe``: the wheel-dynamics fit (method "oe", the default) beside the seed's RLS: the
   online step from Python [us per wheel-sample] (streaming objects on a pooled 260-sample
   event) and the batch real-time factor of the whole pipeline on a 200 Hz production log
   under the threshold ABS (targets: <= 20 us, >= 1000x). Figures: docs/friction_oe.md.
   Measured (2 shared cores): first pass (forward-difference Jacobian) OE step 56 us at load
   10.8 (32.7 us at load 4.6), batch 7.9-16 ms per 260-sample event; second pass (analytic
   Jacobian, Cholesky) OE step 9.0 us (RLS 7.7 us) per wheel-sample, batch 1.7 ms per event;
   whole pipeline on a 4.75 s production log OE 100x (kinematic slip only) and 44x with the
   production default's two slip models at load 10.5, RLS 446x (targets: step met, batch not).

Measured (2 cores, best of 9, load average 0.5 before and after): RLS 2159 events/s (1409x a
scipy refit per sample, 13.5x one batch fit), RML+ML 1859 events/s; whole pipeline 1151x real
time on a 200 Hz log (3.7 ms for 4.2 s), 714x on a 1000 Hz log. At load 2.4: 1138x / 720x;
at load 2.6: 1028x / 696x.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from scipy.optimize import least_squares

from contactpatch.estimators import friction_peak as fp
from contactpatch.tyre.friction import surface


def _best_of(fn, repeat=3, clock=time.perf_counter):
    best = np.inf
    for _ in range(repeat):
        t0 = clock()
        fn()
        best = min(best, clock() - t0)
    return best


def _event(n=100, seed=0):
    s = surface("asphalt_dry")
    lam = np.linspace(0.002, 0.9 * s.slip_peak, n)
    mu = s.mu(lam) + 0.01 * np.random.default_rng(seed).standard_normal(n)
    return lam, mu


def events_per_second() -> None:
    lam, mu = _event()
    for m in ("rls", "rml_ml"):
        fp.identify(lam, mu, fp.FrictionPeakConfig(method=m))  # compile / load cache
    n_ev = 50
    t_rls = _best_of(lambda: [fp.identify(lam, mu) for _ in range(n_ev)]) / n_ev
    opt_rml = fp.FrictionPeakConfig(method="rml_ml")
    t_rml = _best_of(lambda: [fp.identify(lam, mu, opt_rml) for _ in range(n_ev)]) / n_ev

    def model(p, x):
        return p[0] * (1 - np.exp(-p[1] * x)) - p[2] * x

    def scipy_fit(k):
        return least_squares(lambda p: model(p, lam[:k]) - mu[:k], x0=[1.0, 20.0, 0.3],
                             bounds=([0.02, 3, 0], [2, 400, 1])).x

    t_refit = _best_of(lambda: [scipy_fit(k) for k in range(20, len(lam) + 1)], repeat=1)
    t_batch = _best_of(lambda: scipy_fit(len(lam)), repeat=5)
    print("1. braking events of 100 samples (running estimate after every sample)")
    print(f"   RLS bank (96 filters)       {1 / t_rls:9.0f} events/s")
    print(f"   RML+ML                      {1 / t_rml:9.0f} events/s")
    print(f"   scipy least_squares refit   {1 / t_refit:9.1f} events/s  -> RLS is "
          f"{t_refit / t_rls:.0f}x faster")
    print(f"   scipy one batch fit (end)   {1 / t_batch:9.1f} events/s  -> RLS is "
          f"{t_batch / t_rls:.1f}x faster while giving all 100 running estimates")


def pipeline_real_time() -> None:
    import os

    from contactpatch.bench.simulate import simulate
    from contactpatch.estimators.speed import estimate_speed
    from contactpatch.vehicle.params import load_vehicle

    vp = load_vehicle()
    load0 = os.getloadavg()[0]
    print("2. whole pipeline on a bench straight-braking log, 4 wheels "
          "(speed KF + friction samples + RLS + est_ columns)")
    for rate in (1000.0, 200.0):
        sim = simulate("straight-braking", road="asphalt_dry", noise="paper", rate_hz=rate)
        df, opt = sim.table, fp.config_for_log(sim.meta)
        duration = float(df["t"].iloc[-1] - df["t"].iloc[0])

        def pipeline(df=df, opt=opt):
            v = estimate_speed(df, vp).vx
            fp.estimate_friction_peak(df, vp, opt, speed=v).to_frame()

        pipeline()
        t = _best_of(pipeline, repeat=9)
        t_cpu = _best_of(pipeline, repeat=9, clock=time.process_time)
        t_speed = _best_of(lambda df=df: estimate_speed(df, vp), repeat=9)
        print(f"   log at {rate:6.0f} Hz ({duration:.2f} s): speed KF alone "
              f"{duration / t_speed:7.0f}x real time; whole pipeline {duration / t:7.0f}x "
              f"real time ({1e3 * t:.1f} ms wall, best of 9; target >= 1000x); on process CPU "
              f"time {duration / t_cpu:7.0f}x ({1e3 * t_cpu:.1f} ms, all threads summed)")
    print(f"   load average {load0:.1f} before, {os.getloadavg()[0]:.1f} after, on "
          f"{os.cpu_count()} cores (shared with other jobs: ratios, not absolute times, are "
          "the point)")


def study() -> None:
    import pandas as pd

    from contactpatch.studies.friction import friction_study

    pd.set_option("display.width", 200)
    methods = ("rls", "rls_burckhardt", "rls_rational", "rml_ml")
    cols = ["run", "v", "wheel", "method", "true lambda*", "samples", "lambda*_hat", "lambda %",
            "%lambda_ACT", "mu %"]
    summary = []
    for tyre, noise in (("burckhardt", "none"), ("burckhardt", "paper"), ("mf", "none"),
                        ("mf", "paper")):
        mt = friction_study(noise=noise, tyre_model=tyre, methods=methods, wheels=("fl",))
        print(f"3. {mt.title}")
        print(mt.data[cols + ["status"]].round(4).to_string(index=False))
        g = mt.data.groupby("method")
        row = pd.DataFrame({
            "median |lambda %|": g["lambda %"].agg(lambda x: float(np.median(np.abs(x)))),
            "median |mu %|": g["mu %"].agg(lambda x: float(np.median(np.abs(x)))),
            "valid": g["status"].agg(lambda x: f"{int((x == 'valid').sum())}/{len(x)}")})
        summary.append(row.assign(tyre=tyre, noise=noise).reset_index())
    print("3. model choice, FL, seed 0, 4 surfaces x 2 speed sources (flagged rows included: "
          "their lambda*_hat is the lower bound)")
    print(pd.concat(summary)[["tyre", "noise", "method", "median |lambda %|", "median |mu %|",
                              "valid"]].round(2).to_string(index=False))


def bound() -> None:
    import itertools

    from contactpatch.bench.simulate import simulate
    from contactpatch.studies.friction_bound import lambda_star_bound

    roads = ("asphalt_dry", "asphalt_wet", "cobblestone_dry", "snow")
    print("4. Cramer-Rao sd of lambda* [% of lambda*], FL, paper wheel-speed noise "
          "(5/3 % of peak, white at 1 kHz); torque, speed, load, relaxation known")
    print("   ramp_s overshoot abs_hi  " + "  ".join(f"{r:>15s}" for r in roads))
    best = {r: np.inf for r in roads}
    designs = [(0.55, 1.6, None)] + list(itertools.product((0.3, 0.55, 1.0), (1.2, 1.6, 2.5),
                                                             (None, 1.5, 2.5)))
    for ramp, over, hi in designs:
        o = {"ramp_s": ramp, "overshoot": over}
        if hi is not None:   # slip-only ABS (no deceleration trigger) at hi * lambda*
            o["controls"] = {"abs_dec": 1000.0, "abs_hi": hi}
        sd = []
        for r in roads:
            sim = simulate("straight-braking", road=r, tyre_model="burckhardt", **o)
            sd.append(lambda_star_bound(sim.table, sim.meta, "fl")["sd_pct"])
            best[r] = min(best[r], sd[-1])
        tag = "(default event)" if (ramp, over, hi) == designs[0] else ""
        print(f"   {ramp:6.2f} {over:9.1f} {str(hi):>6s}  "
              + "  ".join(f"{x:15.1f}" for x in sd) + f"  {tag}")
    print("   best design per surface:", {r: round(v, 1) for r, v in best.items()})


def oe_speed() -> None:
    import dataclasses
    import os

    from contactpatch.bench.simulate import simulate
    from contactpatch.estimators.friction_oe import WheelDynamicsPeakEstimator, identify_oe
    from contactpatch.estimators.speed import estimate_speed
    from contactpatch.vehicle.params import load_vehicle

    load0 = os.getloadavg()[0]
    lam = np.concatenate([np.linspace(0.0, 0.2, 60),
                          0.13 + 0.06 * np.cos(np.linspace(0, 18 * np.pi, 200))])
    mu = 1.1 * np.sin(1.65 * np.arctan(12.0 * lam))
    mu = mu + 0.01 * np.random.default_rng(0).standard_normal(lam.size)
    identify_oe(lam, mu, mu)    # compile / load cache

    def oe_stream():
        est = WheelDynamicsPeakEstimator(nmax=260)
        for a, b in zip(lam, mu, strict=True):
            est.step(a, b, b)

    def rls_stream():
        est = fp.FrictionPeakEstimator(config=fp.FrictionPeakConfig(method="rls"))
        for a, b in zip(lam, mu, strict=True):
            est.step(a, b)

    rls_stream()
    n = len(lam)
    t_oe = _best_of(oe_stream, repeat=5) / n
    t_rls = _best_of(rls_stream, repeat=5) / n
    t_batch = _best_of(lambda: identify_oe(lam, mu, mu), repeat=5)
    print("5. online step from Python, one pooled event of 260 samples (refit every 40)")
    print(f"   OE  step  {1e6 * t_oe:8.1f} us per wheel-sample (target <= 20 us)")
    print(f"   RLS step  {1e6 * t_rls:8.1f} us per wheel-sample (the seed's bank, 96 filters)")
    print(f"   OE  batch {1e3 * t_batch:8.2f} ms per event ({1e6 * t_batch / n:.1f} us per "
          "sample, no Python per sample)")
    # the average hides the refit: every 40th sample refits the pooled event
    est, per = WheelDynamicsPeakEstimator(nmax=260), np.empty(n)
    for k in range(n):
        t0 = time.perf_counter()
        est.step(lam[k], mu[k], mu[k])
        per[k] = time.perf_counter() - t0
    refit = per[39::40]
    print(f"   OE  step  median {1e6 * np.median(per):.1f} us, refit sample mean "
          f"{1e6 * refit.mean():.0f} us, worst {1e6 * per.max():.0f} us (the worst case)")
    vp = load_vehicle()
    sim = simulate("straight-braking", road="asphalt_dry", noise="production",
                   abs="threshold", speed_kph=100.0)
    df, opt = sim.table, fp.config_for_log(sim.meta)
    duration = float(df["t"].iloc[-1] - df["t"].iloc[0])
    for name, cfg in (("OE", opt), ("RLS", dataclasses.replace(opt, method="rls"))):
        def pipeline(df=df, cfg=cfg):
            v = estimate_speed(df, vp).vx
            fp.estimate_friction_peak(df, vp, cfg, speed=v).to_frame()

        pipeline()
        t = _best_of(pipeline, repeat=5)
        print(f"   {name:3s} whole pipeline, 200 Hz production log ({duration:.2f} s): "
              f"{duration / t:7.0f}x real time ({1e3 * t:.1f} ms; target >= 1000x)")
    print(f"   load average {load0:.1f} before, {os.getloadavg()[0]:.1f} after")


if __name__ == "__main__":
    if "--oe-only" in sys.argv:
        oe_speed()
        sys.exit(0)
    events_per_second()
    pipeline_real_time()
    if "--study" in sys.argv:
        study()
    if "--bound" in sys.argv:
        bound()
    if "--oe" in sys.argv:
        oe_speed()
