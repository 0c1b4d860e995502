"""The HTML report: self-contained, sections follow the columns, renders in headless Chromium."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from contactpatch.conventions import WHEELS
from contactpatch.errors import InputError
from contactpatch.evaluate import report as rp
from contactpatch.evaluate.tables import MetricTable

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def synthetic_table(n: int = 6000, with_lateral: bool = True) -> pd.DataFrame:
    """Truth sinusoids with estimates = truth + noise, sd columns, speed and slip."""
    rng = np.random.default_rng(1)
    t = np.arange(n) / 1000.0
    cols = {"t": t, "true_vx": 27.0 - 2.0 * t, "est_vx": 27.0 - 2.0 * t + 0.05,
            "est_vx_sd": np.full(n, 0.04)}
    for k, w in enumerate(WHEELS):
        fx = 1500.0 * np.sin(2 * np.pi * 0.7 * t + k)
        cols[f"true_fx_{w}"] = fx
        cols[f"est_fx_{w}"] = fx + rng.normal(0.0, 25.0, n)
        cols[f"est_fx_{w}_sd"] = np.full(n, 25.0)
        cols[f"true_kappa_{w}"] = -0.02 * t
        cols[f"est_kappa_{w}"] = -0.02 * t + 0.001
        if with_lateral:
            cols[f"true_fy_{w}"] = 2500.0 * np.sin(0.9 * t + k)
    if with_lateral:
        cols["est_fy_front"] = cols["true_fy_fl"] + cols["true_fy_fr"] + 40.0
        cols["est_fy_front_sd"] = np.full(n, 30.0)
    return pd.DataFrame(cols)


METRIC = MetricTable("Forces <synthetic>", pd.DataFrame({"channel": ["fx_fl"], "e_max%": [1.5]}),
                     ("published: 3.5 %",), "forces")


@pytest.fixture(scope="module")
def page() -> str:
    run = rp.ReportRun("run <one>", synthetic_table(), {"manoeuvre": "step-steer", "seed": 7},
                       (METRIC,))
    return rp.build_report([run], title="test report")


def _external_refs(text: str) -> list[str]:
    """Every src/href/url() that does not point inside the page (data: URI or #anchor)."""
    refs = re.findall(r"""(?:src|href)\s*=\s*["']([^"']*)["']""", text, flags=re.I)
    refs += re.findall(r"url\(\s*['\"]?([^'\")]*)", text, flags=re.I)
    return [r for r in refs if not r.startswith(("data:", "#"))]


def test_page_has_no_external_resource_and_no_script(page):
    assert _external_refs(page) == []
    assert "<script" not in page.lower()
    assert page.count('src="data:image/svg+xml;base64,') >= 3


def test_external_reference_detector_catches_links():
    bad = '<link rel="stylesheet" href="https://cdn.x/a.css"><img src="//x/a.png">'
    assert _external_refs(bad) == ["https://cdn.x/a.css", "//x/a.png"]


def test_text_from_the_table_is_escaped(page):
    assert "run &lt;one&gt;" in page and "run <one>" not in page
    assert "Forces &lt;synthetic&gt;" in page


def test_metadata_and_metric_tables_appear(page):
    assert "step-steer" in page and ">seed<" in page
    assert "published: 3.5 %" in page and "1.5" in page


def test_sections_appear_only_where_their_columns_exist():
    full = [h for h, _ in rp.figures_for(synthetic_table(2000))]
    assert full == ["Longitudinal tyre forces", "Lateral tyre forces", "Speed and slip"], full
    only_fx = synthetic_table(2000, with_lateral=False).filter(regex=r"^(t|(est|true)_fx_.*)$")
    assert [h for h, _ in rp.figures_for(only_fx)] == ["Longitudinal tyre forces"]
    assert rp.figures_for(pd.DataFrame({"t": [0.0, 1.0], "ax": [0.0, 0.1]})) == []


def test_unknown_est_true_pairs_go_to_other_estimates():
    df = pd.DataFrame({"t": np.arange(50.0), "est_vy": np.zeros(50), "true_vy": np.ones(50)})
    assert [h for h, _ in rp.figures_for(df)] == ["Other estimates"]


def test_per_revolution_table_is_labelled_smart_tyre():
    df = pd.DataFrame({"t": np.arange(60) * 0.1, "est_fz_fl": np.full(60, 4000.0),
                       "true_fz_fl": np.full(60, 4100.0)})
    assert [h for h, _ in rp.figures_for(df)] == ["Smart tyre: vertical loads"]


def test_decimation_keeps_every_extreme_of_a_long_signal():
    rng = np.random.default_rng(3)
    t = np.arange(200_000) * 1e-3
    y = rng.normal(size=t.size)
    y[123_457] = 50.0
    y[77_001] = -40.0
    td, yd = rp._decimate(t, y)
    assert td.size <= rp.MAX_PLOT_POINTS + 2
    assert yd.max() == 50.0 and yd.min() == -40.0, (yd.max(), yd.min())
    assert np.all(np.diff(td) > 0)
    # every bucket's extreme survives: the envelope of the decimated line is the original's
    k = -(-t.size // (rp.MAX_PLOT_POINTS // 2))
    probe = 300 * k + 5  # inside bucket 300
    y2 = y.copy()
    y2[probe] = 30.0
    assert 30.0 in rp._decimate(t, y2)[1]


def test_write_report_refuses_overwrite_and_leaves_no_temp(tmp_path):
    target = tmp_path / "r.html"
    target.write_text("keep me")
    run = rp.ReportRun("r", synthetic_table(500))
    with pytest.raises(InputError, match="--force"):
        rp.write_report(target, [run])
    assert target.read_text() == "keep me"
    rp.write_report(target, [run], force=True)
    assert target.read_text().startswith("<!DOCTYPE html>")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.html"]


# ---------------------------------------------------------------------------------------------
# A bench run through the estimators
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def bench_run():
    simulate = pytest.importorskip("contactpatch.bench.simulate").simulate
    from contactpatch.runner import EstimateOptions, run_estimators
    from contactpatch.vehicle.params import load_vehicle

    res = simulate("brake-lane-change", noise="paper", seed=0)
    families = [f for f in ("forces", "speed") if _importable(f"contactpatch.estimators.{f}")]
    if not families:
        pytest.skip("no estimator has landed yet (contactpatch.estimators.forces/speed)")
    df = run_estimators(res.table, res.meta, families, EstimateOptions(vehicle=load_vehicle()))
    return rp.ReportRun("brake-lane-change.parquet", df, res.meta)


def _importable(name: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(name) is not None


def test_bench_run_report_has_forces_speed_metrics_and_metadata(bench_run):
    text = rp.build_report([bench_run])
    heads = [h for h, _ in rp.figures_for(bench_run.table, bench_run.meta)]
    if "est_fx_fl" in bench_run.table.columns:
        assert "Longitudinal tyre forces" in heads and "Lateral tyre forces" in heads, heads
    if "est_vx" in bench_run.table.columns:
        assert "Speed and slip" in heads, heads
    assert "brake-lane-change" in text and "tyre_sha256" in text
    assert "<caption>" in text.split("Run metadata", 1)[1], "no metric table in the bench report"
    assert _external_refs(text) == []


# ---------------------------------------------------------------------------------------------
# Headless Chromium: loads without console errors, figures decode and paint
# ---------------------------------------------------------------------------------------------

_CHECKER = """<script>window.addEventListener('load', function () {
var n = 0;
for (var i = 0; i < document.images.length; i++) { var im = document.images[i];
  if (!im.complete || im.naturalWidth === 0) { console.error('figure not rendered: ' + im.alt); }
  else { n++; } }
var res = performance.getEntriesByType('resource');
for (var j = 0; j < res.length; j++) {
  if (!/^(data|file):/.test(res[j].name)) { console.error('external resource: ' + res[j].name); } }
document.body.setAttribute('data-rendered', String(n));
});</script>"""
"""Injected by the test only (the report has no script): a console error for every image that
did not decode and every resource fetched from outside the page; the count of decoded images
goes into the DOM for --dump-dom."""


def _chromium(args: list[str], tmp: Path) -> subprocess.CompletedProcess:
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--no-first-run", f"--user-data-dir={tmp / 'profile'}",
           "--host-resolver-rules=MAP * ~NOTFOUND",  # offline: nothing may be fetched
           "--enable-logging=stderr", "--v=0", "--virtual-time-budget=10000", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def load_in_browser(html_text: str, tmp: Path) -> tuple[list[str], int, int]:
    """(console messages, images decoded, images in the page) for ``html_text``."""
    checked = tmp / "checked.html"
    checked.write_text(html_text.replace("</head>", _CHECKER + "</head>", 1), encoding="utf-8")
    proc = _chromium(["--dump-dom", checked.as_uri()], tmp)
    console = [ln for ln in proc.stderr.splitlines() if "CONSOLE" in ln or "Uncaught" in ln]
    m = re.search(r'data-rendered="(\d+)"', proc.stdout)
    if m is None:
        pytest.fail(f"chromium did not run the page (rc {proc.returncode}): {proc.stderr[-800:]}")
    return console, int(m.group(1)), html_text.count("<img ")


def ink_fraction(html_text: str, tmp: Path, name: str) -> float:
    """Fraction of the 1200x2000 screenshot that is not (near) white."""
    import matplotlib.image as mpimg

    page_file = tmp / f"{name}.html"
    page_file.write_text(html_text, encoding="utf-8")
    png = tmp / f"{name}.png"
    _chromium([f"--screenshot={png}", "--window-size=1200,2000", page_file.as_uri()], tmp)
    assert png.is_file(), f"no screenshot for {name}"
    img = mpimg.imread(png)[..., :3]
    return float(np.mean(img.min(axis=2) < 0.9))


needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="headless Chromium not installed (Debian package 'chromium'; "
    ".ci/run installs it)")


@pytest.mark.browser
@needs_chromium
def test_detector_catches_script_errors_broken_figures_and_network(tmp_path):
    broken = ('<!DOCTYPE html><html><head></head><body><img alt="bad" '
              'src="data:image/png;base64,AAAA"><img alt="net" src="https://example.com/a.png">'
              '<script>throw new Error("deliberate");</script></body></html>')
    console, decoded, total = load_in_browser(broken, tmp_path)
    text = "\n".join(console)
    assert "Uncaught Error: deliberate" in text, text
    assert "figure not rendered: bad" in text and "external resource: https://example.com" in text
    assert (decoded, total) == (0, 2)


@pytest.mark.browser
@needs_chromium
def test_report_loads_without_console_errors_and_figures_render(page, tmp_path):
    console, decoded, total = load_in_browser(page, tmp_path)
    assert console == [], "\n".join(console)
    assert total >= 3 and decoded == total, (decoded, total)
    with_figs = ink_fraction(page, tmp_path, "report")
    without = ink_fraction(re.sub(r"<img [^>]*>", "", page), tmp_path, "nofig")
    # measured: the figures ink ~20 % of the first 2000 px, the page without them ~1.7 %, and
    # with blank white figures in their place ~2.3 %: 8 % and 4x separate painted from blank
    assert with_figs > 0.08 and with_figs > 4.0 * without, (with_figs, without)


@pytest.mark.browser
@needs_chromium
def test_bench_run_report_renders_in_browser_without_console_errors(bench_run, tmp_path):
    console, decoded, total = load_in_browser(rp.build_report([bench_run]), tmp_path)
    assert console == [], "\n".join(console)
    assert total >= 4 and decoded == total, (decoded, total)


# ---------------------------------------------------------------------------------------------
# The SVG plotter
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("lo,hi", [(0.0, 1.0), (-1234.5, 87.0), (0.0995, 0.1011), (3e4, 9e5),
                                   (-2e-4, 5e-4)])
def test_ticks_are_round_inside_the_range_and_few(lo, hi):
    from contactpatch.evaluate._svgplot import _nice_ticks

    ticks = _nice_ticks(lo, hi, 4)
    assert 2 <= ticks.size <= 9, ticks
    assert ticks.min() >= lo - 1e-12 and ticks.max() <= hi + 1e-12, (lo, hi, ticks)
    step = np.diff(ticks)
    assert np.allclose(step, step[0]), ticks
    mantissa = step[0] / 10.0 ** np.floor(np.log10(step[0]))
    assert any(np.isclose(mantissa, m) for m in (1.0, 2.0, 2.5, 5.0)), (step[0], mantissa)


def test_nan_samples_break_the_line_instead_of_joining_it():
    from contactpatch.evaluate._svgplot import _path

    x = np.arange(6.0)
    y = np.array([0.0, 1.0, np.nan, np.nan, 2.0, 3.0])
    d = _path(x, y)
    assert d.count("M") == 2 and "nan" not in d, d


def test_svg_figure_is_a_standalone_document_with_one_frame_per_panel():
    from contactpatch.evaluate._svgplot import Panel, svg_grid

    x = np.linspace(0, 1, 50)
    rows = [[Panel("a", lines=[(x, x, "#000", 1.0, False)]),
             Panel("b", lines=[(x, -x, "#000", 1.0, True)])]]
    svg = svg_grid(rows).decode()
    assert svg.startswith("<svg xmlns=\"http://www.w3.org/2000/svg\"") and svg.endswith("</svg>")
    assert svg.count('stroke="#999"') == 2 and "stroke-dasharray" in svg
    assert "href" not in svg and "url(http" not in svg


def test_raw_in_tyre_signals_are_shown_where_the_wheel_rolls_fastest():
    t = np.arange(20000) / 10000.0
    vx = np.where(t < 1.5, 0.0, 20.0)  # standstill, then rolling from 1.5 s
    df = pd.DataFrame({"t": t, "encoder_fl": np.sin(300 * t) * vx, "tyre_accel_fl": vx ** 2,
                       "true_vx": vx})
    sections = rp.figures_for(df)
    assert [h for h, _ in sections] == ["In-tyre signals"]
    svg = sections[0][1][0].svg.decode()
    ticks = [float(x) for x in re.findall(r'text-anchor="middle">([0-9.]+)<', svg)]
    assert ticks and min(ticks) >= 1.5 - 1e-9, ticks


def test_report_command_reads_csv_logs_through_the_loader_and_rejects_unknown_files(tmp_path):
    from contactpatch.cli.report import read_run

    df = synthetic_table(300)
    csv = tmp_path / "log.csv"
    df.to_csv(csv, index=False)
    run = read_run(csv)
    assert run.name == "log.csv" and list(run.table.columns) == list(df.columns)
    assert "Longitudinal tyre forces" in [h for h, _ in rp.figures_for(run.table, run.meta)]
    bad = tmp_path / "log.xyz"
    bad.write_text("nothing")
    with pytest.raises(InputError, match="log.xyz"):
        read_run(bad)


def test_friction_plot_hides_no_peak_estimates_and_their_holds():
    """Status 0 none, 1 initialising, 2 valid, 3 held, 4 no peak: only 2 and a hold of 2 are
    drawn (a no-peak lambda* = 1 with sd = 1 would read as an estimate with a huge band)."""
    flag = np.array([0, 1, 2, 2, 3, 3, 4, 4, 3, 3, 2, 3], dtype=np.int8)
    n = flag.size
    df = pd.DataFrame({"t": np.arange(n) * 0.005, "est_friction_valid_fl": flag,
                       "est_slip_peak_fl": np.full(n, 0.1), "est_slip_peak_fl_sd": np.full(n, 0.01),
                       "est_mu_peak_fl": np.full(n, 1.0)})
    out = rp._mask_invalid_friction(df)
    shown = np.isfinite(out["est_slip_peak_fl"].to_numpy())
    expect = np.array([0, 0, 1, 1, 1, 1, 0, 0, 0, 0, 1, 1], dtype=bool)
    assert (shown == expect).all(), f"shown {shown.astype(int)} expected {expect.astype(int)}"
    assert (np.isfinite(out["est_slip_peak_fl_sd"]) == expect).all()
    assert (np.isfinite(out["est_mu_peak_fl"]) == expect).all()
    assert (df["est_slip_peak_fl"] == 0.1).all(), "the input table was modified"


def test_friction_plot_draws_wide_interval_estimates_flagged_with_their_band():
    """A 'wide interval' estimate (code 8: peak reached, interval wider than the tolerance)
    is not hidden: it goes to a second, FLAGGED figure with its sd (the band), apart from
    the valid estimates; lower bounds (4) are in neither; without any 8 no flagged figure."""
    flag = np.array([1, 8, 8, 2, 3, 4, 8], dtype=np.int8)
    n = flag.size
    df = pd.DataFrame({"t": np.arange(n) * 0.005, "est_friction_valid_fl": flag,
                       "est_slip_peak_fl": np.full(n, 0.1), "est_slip_peak_fl_sd": np.full(n, 0.02),
                       "est_mu_peak_fl": np.full(n, 1.0), "est_mu_peak_fl_sd": np.full(n, 0.1),
                       "true_slip_peak_fl": np.full(n, 0.12), "true_mu_peak_fl": np.full(n, 1.1)})
    wide = rp._mask_invalid_friction(df, flagged=True)
    shown = np.isfinite(wide["est_slip_peak_fl"].to_numpy())
    assert (shown == (flag == 8)).all(), shown
    assert (np.isfinite(wide["est_slip_peak_fl_sd"]) == (flag == 8)).all()
    valid = np.isfinite(rp._mask_invalid_friction(df)["est_slip_peak_fl"].to_numpy())
    assert not (valid & shown).any()
    figs = rp._friction_section(df, set(), False)
    assert len(figs) == 3 and all(f is not None for f in figs), figs
    assert "FLAGGED" in str(figs[2].caption) and "±2σ" in str(figs[2].caption)
    none8 = df.assign(est_friction_valid_fl=np.where(flag == 8, 4, flag).astype(np.int8))
    assert len(rp._friction_section(none8, set(), False)) == 2


def test_friction_table_and_compact_view_put_sd_and_validity_beside_lambda_star():
    """The Tables 8.4/8.5 row: lambda sd %, valid, lambda z right after lambda*_hat, mu sd %
    after mu*_hat; the compact view (cli/_tables.py) shows lambda*_hat, its sd and valid."""
    from contactpatch.cli._tables import compact_columns
    from contactpatch.estimators.friction_peak import STATUS
    from contactpatch.evaluate.friction import event_row, friction_metric_table

    n = 50
    df = pd.DataFrame({"true_slip_peak_fl": np.full(n, 0.15), "true_mu_peak_fl": np.full(n, 1.1)})
    row = event_row(df, "fl", np.arange(n), np.full(n, 0.14), np.full(n, 1.0),
                    np.full(n, 8), abs_sample=0, end="release", ts=0.005, abs_threshold=0.2,
                    status_names=STATUS, lam_sd=np.full(n, 0.03), mu_sd=np.full(n, 0.1))
    keys = list(row)
    i = keys.index("lambda*_hat")
    assert keys[i + 1:i + 4] == ["lambda sd %", "valid", "lambda z"], keys
    assert keys[keys.index("mu*_hat") + 1] == "mu sd %", keys
    assert row["valid"] == 0.0 and row["status"] == "wide interval"
    data = pd.DataFrame([{"scenario": "s", "run": 0, "v": "estimated", "wheel": "fl",
                          "method": "OE", **row}])
    cols = [str(c) for c in compact_columns(friction_metric_table(data))]
    for c in ("lambda*_hat", "lambda sd %", "valid", "status"):
        assert c in cols, cols
