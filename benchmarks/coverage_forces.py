"""Coverage and accuracy of the force estimator on kh2012-robustness-like draws.

The campaign's design (docs/campaigns.md, ``kh2012-robustness``): S1-S3 with the 4 s
identification preamble, the estimator's belief of m, Iz, Lf drawn uniformly within +-10 %,
+-7 %, +-7 %; here with the sensor profiles ``paper`` and ``production`` and the estimator run
twice on each log, with the drawn belief and with the correct parameters, for the methods vef
and kf. Prints, per (noise, parameters, method): the share of samples inside the 2-sigma band
per force kind (with a Wilson 95 % interval over cases), and the share of cases with Fx e_max
<= 3.5 % and axle-Fy e_max <= 14 %.

Run: ``python benchmarks/coverage_forces.py [DRAWS [NOISES]]`` (default 10 draws, paper and
production: 60 simulations).
"""

from __future__ import annotations

import sys

import numpy as np
import pandas as pd

from contactpatch.bench.simulate import simulate
from contactpatch.estimators.forces import (
    PARAM_SD,
    PARAM_SD_PRODUCTION,
    ForceConfig,
    estimate_forces,
)
from contactpatch.evaluate.forces import force_coverage, force_metrics
from contactpatch.vehicle.params import load_vehicle

MANOEUVRES = ("step-steer", "brake-lane-change", "mu-split-lane-change")


def main(draws: int = 10, noises=("paper", "production")) -> None:
    rng = np.random.default_rng(2012)
    car = load_vehicle()
    rows = []
    for d in range(draws):
        m, iz, lf = (1 + rng.uniform(-0.10, 0.10), 1 + rng.uniform(-0.07, 0.07),
                     1 + rng.uniform(-0.07, 0.07))
        seed = int(rng.integers(0, 1_000_000))
        for name in MANOEUVRES:
            for noise in noises:
                df = simulate(name, noise=noise, seed=seed, preamble="identification").table
                prod = noise == "production"
                for params, veh in (("drawn", car.perturbed(m=m, iz=iz, lf=lf)),
                                    ("correct", car)):
                    for method in ("vef", "kf"):
                        cfg = ForceConfig(method=method, kf_noise=noise,
                                          compensate_attitude=prod, learn_offsets=prod,
                                          param_sd=PARAM_SD_PRODUCTION if prod else PARAM_SD)
                        est = estimate_forces(df, veh, cfg).to_frame(index=df.index)
                        scored = pd.concat([df, est], axis=1)
                        k = force_metrics(scored)["kinds"]
                        cov = force_coverage(scored)
                        rows.append({"noise": noise, "params": params, "method": method,
                                     "case": (d, name), "fx_emax": k["fx"]["e_max"],
                                     "fya_emax": k["fy_axle"]["e_max"],
                                     **{f"cov_{kk}": v["share"] for kk, v in cov.items()}})
        print(f"draw {d + 1}/{draws} done", file=sys.stderr, flush=True)
    res = pd.DataFrame(rows)
    for key, g in res.groupby(["noise", "params", "method"]):
        both = ((g.fx_emax <= 3.5) & (g.fya_emax <= 14.0)).mean()
        cov = " ".join(f"{c[4:]} {100 * g[c].mean():5.1f} % (cases {100 * g[c].min():4.1f}-"
                       f"{100 * g[c].max():5.1f})" for c in ("cov_fx", "cov_fy_axle",
                                                            "cov_fy_wheel"))
        print(f"{key[0]:10s} {key[1]:7s} {key[2]:3s} n={len(g):3d}  within 3.5/14 %: "
              f"{100 * both:5.1f} %  Fx e_max med {g.fx_emax.median():5.1f}  Fy axle e_max med "
              f"{g.fya_emax.median():5.1f}  2-sigma coverage: {cov}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10,
         tuple(sys.argv[2].split(",")) if len(sys.argv) > 2 else ("paper", "production"))
