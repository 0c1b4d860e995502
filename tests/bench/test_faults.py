"""Sensor and bus faults on the bench (bench/faults.py) and what every estimator does with them.

Survival criterion per (fault, family), scored by contactpatch.studies.faults against the same
run without the fault (straight braking with ABS, paper noise at 1 kHz and the production
profile at 200 Hz, seed 1; the fault from 1.7 s for 0.2 s, inside the braking onset where the
friction peak is identified):

* no NaN or inf in the family's est_ columns, no exception;
* the fault flagged within 50 ms of its start, unless its effect stays inside the estimator's
  normal error band (the documented bound: a fault an estimator cannot see and that does not
  move its estimate beyond its normal error need not be flagged);
* back inside the band within 1 s after the fault ends.

Timestamp and row faults (missing rows, duplicate, reorder, jump) are refused by every family
with one InputError naming 't' (non-uniform or non-increasing time), and by the log loader at
the command line (exit 2); with ``estimate --rate`` a log with missing rows is resampled and
estimated.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from contactpatch.bench.faults import FAULT_KINDS, apply_faults, fault_windows, parse_faults
from contactpatch.errors import InputError
from contactpatch.studies.faults import DETECT_WINDOW_S, RECOVER_WINDOW_S, score_case

FAMILIES = ("forces", "speed", "friction")
T0, DUR = 1.7, 0.2


def _bench(noise):
    from contactpatch.bench.simulate import simulate
    from contactpatch.runner import EstimateOptions, run_estimators
    from contactpatch.vehicle.params import load_vehicle

    res = simulate("straight-braking", noise=noise, seed=1)
    opt = EstimateOptions(vehicle=load_vehicle("sedan"))
    clean = run_estimators(res.table, res.meta, list(FAMILIES), opt)
    return res, opt, clean


@pytest.fixture(scope="module")
def bench():
    """Straight braking, paper noise, 1 kHz: the run, the believed vehicle, its clean estimate."""
    return _bench("paper")


@pytest.fixture(scope="module")
def bench_production():
    """The same on the production sensor profile (200 Hz ESC task rate)."""
    return _bench("production")


# ---------------------------------------------------------------- the grammar

def test_parse_full_spec():
    fs = parse_faults("spike:omega_fl@2,value=655.35kph,count=3; offset:ax@1+0.5,value=0.5;"
                      "jump@3,dt=-0.2")
    assert [f.kind for f in fs] == ["spike", "offset", "jump"]
    assert fs[0].params == {"value": ("kph", 655.35), "count": 3} and fs[0].duration == 0.0
    assert (fs[1].channel, fs[1].start, fs[1].end, fs[1].params) == ("ax", 1.0, 1.5,
                                                                     {"value": 0.5})
    assert fs[2].channel is None and fs[2].params == {"dt": -0.2}
    assert parse_faults(None) == [] and parse_faults(" ; ") == []


@pytest.mark.parametrize("spec, words", [
    ("wobble:ax@1+1", ["wobble:ax@1+1", "unknown kind 'wobble'"]),
    ("dropout:ax@x+1", ["T0 must be a number", "'x'"]),
    ("dropout:ax@1", ["needs a duration"]),
    ("dropout:ax@1+-2", ["DURATION must be >= 0"]),
    ("offset:ax@1+1", ["offset needs value="]),
    ("offset:ax@1+1,value=abc", ["value must be a number"]),
    ("scale:ax@1+1,gain=2", ["unknown parameter 'gain'", "factor"]),
    ("dropout@1+1", ["needs a channel"]),
    ("missing:ax@1+1", ["acts on whole rows"]),
    ("stuck:true_vx@1+1", ["not a sensor channel"]),
    ("dropout:t@1+1", ["not a sensor channel"]),
    ("canloss:ax@1+1,rate=2", ["rate must be in [0, 1]"]),
    ("spike:ax@1,count=0", ["count must be a whole number"]),
    ("airgap:omega_fl@1+1,level=low", ["level must be 'zero' or 'nan'"]),
    ("offset:ax@1+1,value", ["is not key=value"]),
    ("dropout:ax@1+inf", ["must be finite"]),
    ("dropout:ax 1+1", ["cannot read it"]),
])
def test_parse_errors_name_the_bad_part(spec, words):
    with pytest.raises(InputError) as e:
        parse_faults(f"stuck:ax@0+1;{spec}")
    msg = str(e.value)
    assert e.value.channel == "fault" and "KIND:CHANNEL@T0+DURATION" in msg
    for w in words:
        assert w in msg, msg
    assert "stuck:ax@0+1'" not in msg        # the good part is not blamed


# ---------------------------------------------------------------- the application

def _table(n=1000, rate=1000.0):
    t = np.arange(n) / rate
    return pd.DataFrame({"t": t, "ax": np.sin(t), "omega_fl": 60.0 + t, "omega_fr": 60.0 + t,
                         "true_vx": 20.0 + t})


def _apply(spec, seed=0, table=None):
    return apply_faults(_table() if table is None else table, spec, seed=seed,
                        meta={"vehicle": {"rw": 0.3}})


def test_channel_kinds_do_what_they_say():
    base = _table()
    t = base.t.to_numpy()
    win = (t >= 0.2) & (t < 0.3)
    x = base.ax.to_numpy()
    cases = {
        "dropout:ax@0.2+0.1": np.where(win, np.nan, x),
        "stuck:ax@0.2+0.1": np.where(win, x[200], x),
        "offset:ax@0.2+0.1,value=0.5": np.where(win, x + 0.5, x),
        "drift:ax@0.2+0.1,rate=2": np.where(win, x + 2.0 * (t - 0.2), x),
        "scale:ax@0.2+0.1,factor=0.9": np.where(win, x * 0.9, x),
    }
    for spec, want in cases.items():
        df, rec = _apply(spec)
        np.testing.assert_array_equal(df.ax.to_numpy(), want, err_msg=spec)
        np.testing.assert_array_equal(df.true_vx.to_numpy(), base.true_vx.to_numpy())
        np.testing.assert_array_equal(df.omega_fl.to_numpy(), base.omega_fl.to_numpy())
        assert rec[0]["kind"] == spec.split(":")[0] and rec[0]["channel"] == "ax"
        assert (rec[0]["start_s"], rec[0]["end_s"]) == (0.2, pytest.approx(0.3))


def test_spike_values_and_kph_sentinel():
    df, rec = _apply("spike:omega_fl@0.5,value=655.35kph,count=3")
    got = df.omega_fl.to_numpy()
    assert np.all(got[500:503] == pytest.approx(655.35 / 3.6 / 0.3))
    assert got[499] == 60.499 and got[503] == pytest.approx(60.503)
    assert rec[0]["params"]["value"] == "655.35kph"
    df, _ = _apply("spike:ax@0.5")
    assert df.ax[500] == 1e12 and np.isfinite(df.ax.drop(500)).all()
    with pytest.raises(InputError, match="wheel-speed channel"):
        _apply("spike:ax@0.5,value=3kph")
    with pytest.raises(InputError, match="not in the log"):
        _apply("stuck:yaw_rate@0.5+0.1")


def test_random_kinds_are_seeded_and_bounded():
    a1, _ = _apply("canloss:*@0.2+0.5,rate=0.3", seed=4)
    a2, _ = _apply("canloss:*@0.2+0.5,rate=0.3", seed=4)
    a3, _ = _apply("canloss:*@0.2+0.5,rate=0.3", seed=5)
    pd.testing.assert_frame_equal(a1, a2)
    assert not a1.equals(a3)
    lost = a1.ax.isna().to_numpy()
    assert not lost[:200].any() and not lost[700:].any()
    assert 0.22 < lost[200:700].mean() < 0.38          # 500 draws of p = 0.3: 3.5 sd
    assert a1.true_vx.notna().all() and a1.t.notna().all()
    g, _ = _apply("airgap:omega_*@0.2+0.5,duty=0.5,period=0.05", seed=2)
    for w in ("fl", "fr"):
        out = (g[f"omega_{w}"] == 0.0).to_numpy()
        assert not out[:200].any() and not out[700:].any()
        blocks = out[200:700].reshape(10, 50)          # whole 50 ms blocks out or in
        assert np.all(blocks.all(axis=1) | ~blocks.any(axis=1))
        assert 0 < blocks.all(axis=1).sum() < 10
    lost, _ = _apply("airgap:omega_fl@0.2+0.5,level=nan")
    assert lost.omega_fl.isna().sum() == 500


def test_row_and_timestamp_kinds():
    base = _table()
    df, rec = _apply("missing@0.2+0.1")
    assert len(df) == 900 and rec[0]["channel"] is None
    assert not ((df.t >= 0.2) & (df.t < 0.3)).any()
    df, _ = _apply("duplicate@0.2+0.01")
    assert len(df) == 1010 and (np.diff(df.t) == 0).sum() == 10
    pd.testing.assert_frame_equal(df.drop_duplicates().reset_index(drop=True), base)
    df, _ = _apply("reorder@0.2+0.01")
    assert (np.diff(df.t) < 0).sum() == 5
    pd.testing.assert_frame_equal(df.sort_values("t").reset_index(drop=True), base)
    df, _ = _apply("jump@0.5,dt=0.25")
    assert np.diff(df.t).max() == pytest.approx(0.251)
    np.testing.assert_array_equal(df.true_vx, base.true_vx)   # the rows keep their truth
    df, _ = _apply("jump@0.5,dt=-0.25")
    assert (np.diff(df.t) < 0).sum() == 1


def test_fault_windows():
    _, rec = _apply("spike:ax@0.5,count=2;dropout:ax@0.1+0.05")
    act = fault_windows(rec, _table().t)
    assert act.sum() == 52 and act[500] and act[501] and not act[502] and act[100]


def test_every_kind_is_documented_and_applies():
    specs = {"dropout": "dropout:ax@0.1+0.1", "missing": "missing@0.1+0.1",
             "stuck": "stuck:ax@0.1+0.1", "spike": "spike:ax@0.1",
             "offset": "offset:ax@0.1+0.1,value=1", "drift": "drift:ax@0.1+0.1,rate=1",
             "scale": "scale:ax@0.1+0.1,factor=2", "airgap": "airgap:omega_fl@0.1+0.1",
             "canloss": "canloss:ax@0.1+0.1,rate=0.5", "duplicate": "duplicate@0.1+0.1",
             "reorder": "reorder@0.1+0.1", "jump": "jump@0.1"}
    assert set(specs) == set(FAULT_KINDS)
    for spec in specs.values():
        df, _ = _apply(spec)
        assert not df.equals(_table()), spec


# ---------------------------------------------------------------- simulate and the CLI

def test_simulate_faults_wiring(bench):
    from contactpatch.bench.simulate import simulate

    res, _, _ = bench
    assert "faults" not in res.meta
    none = simulate("straight-braking", noise="paper", seed=1, faults=None)
    pd.testing.assert_frame_equal(none.table, res.table)       # bit-identical without faults
    spec = "canloss:omega_*@1+0.5,rate=0.2;spike:ax@2,value=1e12"
    got = simulate("straight-braking", noise="paper", seed=1, faults=spec)
    want, rec = apply_faults(res.table, spec, seed=1, meta=res.meta)
    pd.testing.assert_frame_equal(got.table, want)
    assert got.meta["faults"] == rec and got.meta["fault_spec"] == spec
    assert rec[0]["channel"] == "omega_fl,omega_fr,omega_rl,omega_rr"
    for c in [c for c in res.table if c.startswith("true_")]:
        np.testing.assert_array_equal(got.table[c], res.table[c])
    with pytest.raises(InputError, match="unknown kind 'nope'"):
        simulate("straight-braking", faults="nope:ax@1+1")


def test_cli_fault_option_and_timestamp_refusal(tmp_path):
    from _cli import run_cli_merged as run_cli

    out = tmp_path / "f.parquet"
    code, text = run_cli(["simulate", "straight-braking", "--out", str(out), "--fault",
                 "dropout:ax@1+0.1;reorder@2+0.01"])
    assert code == 0, text
    from contactpatch.io.table import read_table

    df, meta = read_table(out)
    assert [f["kind"] for f in meta["faults"]] == ["dropout", "reorder"]
    assert df.ax.isna().sum() == 100
    code, text = run_cli(["estimate", str(out), "--out", str(tmp_path / "e.parquet")])
    assert code == 2 and "time is not strictly increasing" in text, text
    assert "Traceback" not in text
    code, text = run_cli(["simulate", "straight-braking", "--out", str(tmp_path / "g.parquet"),
                 "--fault", "spike:ax@1,valeu=3"])
    assert code == 2 and "unknown parameter 'valeu'" in text, text
    assert not (tmp_path / "g.parquet").exists()


def test_cli_missing_rows_refused_then_resampled(tmp_path):
    from _cli import run_cli_merged as run_cli

    out = tmp_path / "m.parquet"
    assert run_cli(["simulate", "straight-braking", "--out", str(out), "--fault",
                    "missing@1+0.05"])[0] == 0
    code, text = run_cli(["estimate", str(out), "--out", str(tmp_path / "e.parquet"),
                 "--what", "speed"])
    assert code == 2 and "uniform" in text, text
    code, text = run_cli(["estimate", str(out), "--out", str(tmp_path / "e.parquet"),
                 "--what", "speed", "--rate", "1000"])
    assert code == 0, text


# ---------------------------------------------------------------- survival, every family

CHANNEL_FAULTS = {
    "dropout:omega_fl": "dropout:omega_fl@{t0}+{d}",
    "stuck:omega_fl": "stuck:omega_fl@{t0}+{d}",
    "spike:omega_fl=1e12": "spike:omega_fl@{t0},value=1e12",
    "spike:omega_fl=655.35kph": "spike:omega_fl@{t0},value=655.35kph",
    "offset:omega_fl": "offset:omega_fl@{t0}+{d},value=2",
    "drift:omega_fl": "drift:omega_fl@{t0}+{d},rate=10",
    "scale:omega_fl": "scale:omega_fl@{t0}+{d},factor=0.8",
    "airgap:omega_fl": "airgap:omega_fl@{t0}+{d},duty=0.5",
    "airgap-lost:omega_fl": "airgap:omega_fl@{t0}+{d}",
    "canloss:omega_fl": "canloss:omega_fl@{t0}+{d},rate=0.2",
    "canloss:*": "canloss:*@{t0}+{d},rate=0.2",
    "dropout:ax": "dropout:ax@{t0}+{d}",
    "stuck:ax": "stuck:ax@{t0}+{d}",
    "spike:ax": "spike:ax@{t0},value=1e12",
    "offset:ax": "offset:ax@{t0}+{d},value=0.5",
    "dropout:yaw_rate": "dropout:yaw_rate@{t0}+{d}",
    "spike:yaw_rate": "spike:yaw_rate@{t0},value=1e12",
    "dropout:steer_angle": "dropout:steer_angle@{t0}+{d}",
    "spike:brake_torque_fl": "spike:brake_torque_fl@{t0},value=1e12",
}
"""The channel faults scored (straight braking: the wheel speeds, ax, yaw rate, steer and brake
torque are what the three families read)."""

KNOWN: dict[tuple[str, str], str] = {
    # measured on this case (straight braking, paper noise, seed 1, fault at 1.7 s for 0.2 s);
    # the spikes of 1e12 (wheel speed, ax, yaw rate, brake torque) and 655.35 km/h survive since
    # every family refuses a sample beyond its channel's range (estimators/_plausibility.py)
    ("airgap-lost:omega_fl", "forces"): "a wheel speed at 0 for 0.2 s: est_fx_fl off by "
    "1.1e4 N (1.66 bands) with est_forces_valid 1, back in band 0.02 s after",
    ("dropout:ax", "speed"): "flagged at once, but the held ax leaves est_vx 0.53 m/s off (4.6 "
    "bands) to the end of the stop (no wheel correction while all wheels are in ABS)",
    ("stuck:ax", "speed"): "undetected; est_vx 0.53 m/s off (4.6 bands) to the end of the stop",
}
"""(fault, family) not survived: the measured numbers (strict xfail)."""


KNOWN_PRODUCTION: dict[tuple[str, str], str] = {
    # the same case on the production sensor profile (200 Hz), seed 1
    ("dropout:ax", "speed"): "flagged at once, but the held ax leaves est_vx 0.56 m/s off (5.5 "
    "bands of the compensated clean run) to the end of the stop (all wheels in ABS)",
    ("stuck:ax", "speed"): "undetected; est_vx 0.52 m/s off (5.2 bands) to the end of the stop",
    ("offset:ax", "speed"): "undetected; the 0.1 m/s that 0.5 m/s^2 for 0.2 s integrates to "
    "stays to the end of the stop (all wheels in ABS): 0.98 bands at worst, out of the band "
    "(its 0.1 m/s floor: the ABS-mode clean estimate is within 0.03 m/s) until 1.52 s after",
    ("airgap:omega_fl", "forces"): "undetected, est_fx off by 3.8e3 N (1.1 bands), back at once",
    ("airgap-lost:omega_fl", "forces"): "undetected, est_fx off by 9.2e3 N (2.65 bands), back "
    "0.05 s after",
}
"""(fault, family) not survived on the production profile: the measured numbers."""


def _case(name, family, known=KNOWN):
    marks = ()
    if (name, family) in known:
        marks = pytest.mark.xfail(strict=True, reason=known[(name, family)])
    return pytest.param(name, family, marks=marks, id=f"{name}-{family}")


def survival(bench, spec, family):
    """(ok, score) of one family under one fault (module docstring criterion)."""
    from contactpatch.runner import run_estimators

    res, opt, clean = bench
    df, rec = apply_faults(res.table, spec, seed=1, meta=res.meta)
    est = run_estimators(df, res.meta, [family], opt)
    sc = score_case(clean, est, rec, [family])[family]
    ok = (sc["finite"] and (sc["worst"] <= 1.0
                            or (sc["detected"] and sc["t_detect"] <= DETECT_WINDOW_S))
          and sc["recovered"] and sc["t_recover"] <= RECOVER_WINDOW_S)
    return ok, sc


@pytest.mark.parametrize("name, family", [_case(n, f) for n in CHANNEL_FAULTS
                                          for f in FAMILIES])
def test_estimators_survive_channel_faults(bench, name, family):
    ok, sc = survival(bench, CHANNEL_FAULTS[name].format(t0=T0, d=DUR), family)
    assert ok, (f"{name} / {family}: finite {sc['finite']}, detected {sc['detected']} after "
                f"{sc['t_detect'] * 1e3:.0f} ms, worst {sc['worst']:.3g} bands "
                f"({sc['worst_abs']:.3g}), recovered {sc['recovered']} "
                f"{sc['t_recover']:.2f} s after the end")


@pytest.mark.parametrize("name, family", [_case(n, f, KNOWN_PRODUCTION)
                                          for n in CHANNEL_FAULTS for f in FAMILIES])
def test_estimators_survive_channel_faults_production(bench_production, name, family):
    ok, sc = survival(bench_production, CHANNEL_FAULTS[name].format(t0=T0, d=DUR), family)
    assert ok, (f"{name} / {family}: finite {sc['finite']}, detected {sc['detected']} after "
                f"{sc['t_detect'] * 1e3:.0f} ms, worst {sc['worst']:.3g} bands "
                f"({sc['worst_abs']:.3g}), recovered {sc['recovered']} "
                f"{sc['t_recover']:.2f} s after the end")


@pytest.mark.parametrize("spec, why", [
    ("missing@1.7+0.2", "uniform"), ("jump@1.7,dt=0.5", "uniform"),
    ("duplicate@1.7+0.2", "strictly increasing"), ("reorder@1.7+0.2", "strictly increasing"),
    ("jump@1.7,dt=-0.5", "strictly increasing"),
])
@pytest.mark.parametrize("family", FAMILIES)
def test_row_faults_refused_by_every_family(bench, spec, why, family):
    from contactpatch.runner import run_estimators

    res, opt, _ = bench
    df, _ = apply_faults(res.table, spec, seed=1, meta=res.meta)
    with pytest.raises(InputError) as e:
        run_estimators(df, res.meta, [family], opt)
    assert e.value.channel == "t"
    assert why in str(e.value) or "uniform" in str(e.value), str(e.value)


def test_scores_are_not_trivial(bench):
    """The scorer sees a fault that moves an estimate: an ax offset of 3 m/s^2 for 0.5 s while
    every wheel is in ABS (no wheel correction) moves est_vx by the integral, 3 x 0.5 = 1.5 m/s
    (the filter's wheel updates take off up to 5 %); a clean run scores zero."""
    ok, sc = survival(bench, "offset:ax@1.7+0.5,value=3", "speed")
    assert not ok and sc["worst"] > 5.0 and not sc["detected"]
    assert sc["worst_abs"] == pytest.approx(1.5, rel=0.05)
    ok, sc = survival(bench, "offset:ax@1.7+0.5,value=0", "speed")
    assert ok and sc["worst"] == 0.0 and not sc["detected"] and sc["t_recover"] == 0.0
    assert math.isnan(sc["t_detect"])


def test_original_time_undoes_a_forward_jump_only():
    from contactpatch.studies.faults import original_time

    base = _table()
    df, rec = _apply("jump@0.5,dt=0.25")
    np.testing.assert_allclose(original_time(df.t, rec), base.t, rtol=0, atol=1e-12)
    df, rec = _apply("jump@0.5,dt=-0.25")
    np.testing.assert_array_equal(original_time(df.t, rec), df.t)    # refused anyway


def test_score_of_a_known_deviation():
    """A hand-made speed estimate 0.5 m/s off from 1.0 s to 1.3 s, flagged from 1.02 s: worst
    5 bands (band 0.1 m/s, the clean run exact), detected after 20 ms, back at 1.3 s."""
    from contactpatch.studies.faults import score_family

    t = np.arange(3000) / 1000.0
    clean = pd.DataFrame({"t": t, "est_vx": 20.0 - t, "true_vx": 20.0 - t,
                          "est_speed_valid": np.ones(3000, np.int8)})
    bad = clean.copy()
    off = (t >= 1.0) & (t < 1.3)
    bad.loc[off, "est_vx"] += 0.5
    bad.loc[(t >= 1.02) & (t < 1.1), "est_speed_valid"] = 0
    rec = [{"kind": "offset", "start_s": 1.0, "end_s": 1.2, "params": {}}]
    sc = score_family(clean, bad, rec, "speed")
    assert sc["finite"] and sc["detected"]
    assert sc["t_detect"] == pytest.approx(0.02)
    assert sc["worst"] == pytest.approx(5.0) and sc["worst_abs"] == pytest.approx(0.5)
    assert sc["recovered"] and sc["t_recover"] == pytest.approx(0.1)
    bad.loc[2999, "est_vx"] = np.inf
    sc = score_family(clean, bad, rec, "speed")
    assert not sc["finite"] and not sc["recovered"]
