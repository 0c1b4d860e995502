"""One self-contained HTML report over estimate tables: figures inline, opens offline.

The page has no external resource at all: figures are SVG documents drawn by
:mod:`contactpatch.evaluate._svgplot` (line plots need no plotting library; why not matplotlib:
docs/notes/evaluate_report.md), embedded as base64 ``data:`` URIs in ``<img>`` elements; the
style sheet is inline; there is no script.
Sections appear only where a table has the columns for them (docs/contract.md, "Log table
contract"):

* metadata of the run (manoeuvre, settings, seed, noise, vehicle, tyre file and sha256 ...);
* the metric tables of :mod:`contactpatch.evaluate` (forces, speed, friction, smart tyre);
* per wheel, estimated against true longitudinal, lateral and vertical forces [N] (ISO-W, wheel
  frame; positive traction / to the left / normal load), each with a +-2 sigma band from its
  ``_sd`` column, and the error ``est - true`` beside;
* axle lateral forces ``est_fy_front`` / ``est_fy_rear`` against the sums of the wheel truths;
* vehicle speed [m/s] and longitudinal slip [-], friction peak lambda* [-] and mu* [-];
* smart-tyre results (one row per revolution) and raw in-tyre signals where present;
* any other ``est_<name>`` column that has a ``true_<name>`` beside it.

Entry points: :func:`build_report` (HTML text) and :func:`write_report` (atomic file).
"""

from __future__ import annotations

import base64
import html
import json
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from contactpatch.conventions import WHEELS
from contactpatch.evaluate._svgplot import BLACK, BLUE, RED, W_PX, M, Panel, finite_range, svg_grid
from contactpatch.evaluate.summary import evaluate_table
from contactpatch.evaluate.tables import MetricTable, status_first
from contactpatch.io.atomic import write_text_atomic

Scorer = Callable[[pd.DataFrame, dict], Sequence[MetricTable]]
"""``score(df, meta) -> metric tables`` of a run whose :attr:`ReportRun.metrics` is None."""

MAX_PLOT_POINTS = 1000
"""Samples per plotted line; longer signals are reduced by a min/max envelope per bucket."""

SIGMA_BAND = 2.0
"""Half-width of the uncertainty band, in standard deviations (``_sd`` columns)."""

_SENSOR_EXCERPT_S = 0.25
"""Seconds of raw in-tyre signals shown (a few revolutions)."""


@dataclass(frozen=True)
class ReportRun:
    """One run of the report.

    Parameters
    ----------
    name : str
        Heading of its section (usually the file name).
    table : pandas.DataFrame
        Log or estimate table (docs/contract.md contract: ``t`` [s], sensor, ``true_`` and ``est_``
        columns).
    meta : dict
        Its metadata.
    metrics : tuple of MetricTable or None
        The metric tables shown for it; None computes them with the report's ``score``.
    """

    name: str
    table: pd.DataFrame
    meta: dict = field(default_factory=dict)
    metrics: tuple[MetricTable, ...] | None = None


@dataclass(frozen=True)
class Figure:
    """A rendered figure.

    Parameters
    ----------
    caption : str
        Caption under the figure (what is drawn, units, frame, sign, colour key).
    svg : bytes
        The SVG document.
    """

    caption: str
    svg: bytes


# ---------------------------------------------------------------------------------------------
# Public entry points
# ---------------------------------------------------------------------------------------------


def build_report(runs: Sequence[ReportRun], title: str = "contactpatch report",
                 summary: Sequence[MetricTable] = (),
                 progress: Callable[[str], None] | None = None,
                 score: Scorer | None = None) -> str:
    """The HTML text of the report: ``summary`` tables first, then one section per run.

    Parameters
    ----------
    runs : sequence of ReportRun
        The runs, one section each.
    title : str
        Title of the page.
    summary : sequence of MetricTable
        Tables shown first, under "Summary".
    progress : callable or None
        Called with the name of each run as its section is built (the library never prints;
        a front end may draw it).
    score : callable or None
        ``score(df, meta) -> metric tables`` for a run without ``metrics``
        (default :func:`contactpatch.evaluate.summary.evaluate_table`; the command line passes
        :func:`contactpatch.studies.scoring.score_log`).

    Returns
    -------
    str
        The self-contained HTML document.
    """
    from contactpatch import __version__

    parts = [_head(title), f"<h1>{_esc(title)}</h1>",
             f'<p class="small">contactpatch {_esc(__version__)}; {len(runs)} run(s)</p>']
    if len(runs) > 1 or summary:
        parts.append(_contents(runs, bool(summary)))
    if summary:
        parts.append('<section id="summary"><h2>Summary</h2>')
        parts.extend(_metric_table_html(mt) for mt in summary)
        parts.append("</section>")
    for k, run in enumerate(runs):
        if progress is not None:
            progress(run.name)
        parts.append(_run_section(k, run, score or evaluate_table))
    parts.append("</body></html>\n")
    return "\n".join(parts)


def write_report(path, runs: Sequence[ReportRun], title: str = "contactpatch report",
                 summary: Sequence[MetricTable] = (), force: bool = False,
                 progress: Callable[[str], None] | None = None, score: Scorer | None = None):
    """Build the report (:func:`build_report`) and write it atomically.

    Parameters
    ----------
    path : str or pathlib.Path
        The output HTML file.
    runs : sequence of ReportRun
        The runs.
    title : str
        Title of the page.
    summary : sequence of MetricTable
        Tables shown first.
    force : bool
        Allow overwriting an existing file (the file appears complete or not at all).
    progress : callable or None
        As :func:`build_report`.
    score : callable or None
        As :func:`build_report`.

    Returns
    -------
    pathlib.Path
        The report file.

    Raises
    ------
    InputError
        When the output exists and ``force`` is false, or its folder is missing.
    """
    from contactpatch.io.atomic import check_writable

    check_writable(path, force)
    text = build_report(runs, title=title, summary=summary, progress=progress, score=score)
    return write_text_atomic(path, text, force=force)


def figures_for(df: pd.DataFrame, meta: dict | None = None) -> list[tuple[str, list[Figure]]]:
    """The figure sections that a table's columns support, in report order.

    Parameters
    ----------
    df : pandas.DataFrame
        Log or estimate table.
    meta : dict or None
        Its metadata (a per-revolution smart-tyre table gets "Smart tyre:" headings).

    Returns
    -------
    list of (str, list of Figure)
        (heading, figures) per section that has at least one figure.
    """
    meta = meta or {}
    sections: list[tuple[str, list[Figure]]] = []
    used: set[str] = set()
    per_rev = _is_per_revolution(df, meta)
    for heading, builder in _SECTION_BUILDERS:
        figs = [f for f in builder(df, used, per_rev) if f is not None]
        if figs:
            sections.append((f"Smart tyre: {heading.lower()}" if per_rev else heading, figs))
    return sections


# ---------------------------------------------------------------------------------------------
# HTML pieces
# ---------------------------------------------------------------------------------------------

_CSS = """
body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;margin:24px auto;max-width:1180px;
color:#222;background:#fff;line-height:1.35}
h1{font-size:1.6em;margin-bottom:.2em}h2{border-bottom:2px solid #3465a4;padding-bottom:3px;
margin-top:1.6em}h3{margin-top:1.2em;color:#204a87}
table{border-collapse:collapse;margin:.5em 0 1em 0;font-size:.88em}
th,td{border:1px solid #bbb;padding:3px 7px;text-align:right}th{background:#eef2f8}
td.l,th.l{text-align:left}caption{text-align:left;font-weight:bold;padding:4px 0}
figure{margin:.6em 0 1.2em 0}figure img{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:.85em;color:#555}.small{font-size:.85em;color:#555}
details pre{font-size:.78em;background:#f6f6f6;padding:8px;overflow-x:auto;max-height:400px}
ul.notes{font-size:.85em;color:#444;margin-top:-.6em}div.scroll{overflow-x:auto}
"""


def _head(title: str) -> str:
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_esc(title)}</title><style>{_CSS}</style></head><body>")


def _esc(x) -> str:
    return html.escape(str(x), quote=True)


def _anchor(k: int) -> str:
    return f"run-{k + 1}"


def _contents(runs: Sequence[ReportRun], summary: bool) -> str:
    items = ['<li><a href="#summary">Summary</a></li>'] if summary else []
    items += [f'<li><a href="#{_anchor(k)}">{_esc(r.name)}</a></li>' for k, r in enumerate(runs)]
    return "<nav><ul>" + "".join(items) + "</ul></nav>"


def _run_section(k: int, run: ReportRun, score: Scorer) -> str:
    df = run.table
    metrics = run.metrics if run.metrics is not None else _evaluate(df, run.meta, score)
    parts = [f'<section id="{_anchor(k)}"><h2>{_esc(run.name)}</h2>', _meta_html(df, run.meta)]
    if metrics:
        parts.append("<h3>Metrics</h3>")
        parts.extend(_metric_table_html(mt) for mt in metrics)
    for heading, figs in figures_for(df, run.meta):
        parts.append(f"<h3>{_esc(heading)}</h3>")
        parts.extend(_figure_html(f) for f in figs)
    parts.append("</section>")
    return "\n".join(parts)


def _evaluate(df: pd.DataFrame, meta: dict, score: Scorer) -> tuple[MetricTable, ...]:
    """The metric tables of a run; a smart-tyre table (one row per revolution) keeps only its
    smart-tyre tables (the vehicle-force metrics are not its format)."""
    tables = score(df, meta)
    if _is_per_revolution(df, meta):
        tables = [mt for mt in tables if mt.kind == "smart_tyre"]
    return tuple(tables)


_META_KEYS = ("manoeuvre", "settings", "road", "noise", "seed", "tyre_model", "sample_rate_hz",
              "tyre_file", "tyre_sha256", "estimate", "contactpatch_version")


def _meta_html(df: pd.DataFrame, meta: dict) -> str:
    t = df["t"].to_numpy(dtype=float) if "t" in df.columns and len(df) else np.zeros(0)
    rows = [("rows", f"{len(df)}"), ("columns", f"{len(df.columns)}")]
    if t.size:
        rows.append(("time span [s]", f"{t[0]:.4g} … {t[-1]:.4g}"))
    vehicle = meta.get("vehicle")
    if isinstance(vehicle, dict) and "name" in vehicle:
        rows.append(("vehicle", vehicle["name"]))
    for key in _META_KEYS:
        if key in meta:
            value = meta[key]
            text = json.dumps(value, default=str) if isinstance(value, dict | list) else value
            rows.append((key, text))
    body = "".join(f'<tr><th class="l">{_esc(k)}</th><td class="l">{_esc(v)}</td></tr>'
                   for k, v in rows)
    full = json.dumps(meta, indent=1, sort_keys=True, default=str)
    return (f"<table><caption>Run metadata</caption>{body}</table>"
            f"<details><summary>All metadata (JSON)</summary><pre>{_esc(full)}</pre></details>")


def _metric_table_html(mt: MetricTable) -> str:
    data = status_first(mt.data)  # a wide table scrolls: its last columns are off screen
    cols = list(data.columns)
    head = "".join(f"<th>{_esc(c)}</th>" for c in cols)
    rows = []
    for rec in data.itertuples(index=False):
        cells = []
        for v in rec:
            num = isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)
            cells.append(f"<td>{_esc(_fmt(v))}</td>" if num
                         else f'<td class="l">{_esc(v)}</td>')
        rows.append("<tr>" + "".join(cells) + "</tr>")
    notes = "".join(f"<li>{_esc(n)}</li>" for n in mt.notes)
    return (f'<div class="scroll"><table><caption>{_esc(mt.title)}</caption><tr>{head}</tr>'
            f"{''.join(rows)}</table></div>"
            + (f'<ul class="notes">{notes}</ul>' if notes else ""))


def _fmt(v) -> str:
    if isinstance(v, int | np.integer):
        return str(int(v))
    v = float(v)
    if not np.isfinite(v):
        return "–"
    return f"{v:.4g}" if abs(v) < 1e5 else f"{v:.0f}"


def _figure_html(fig: Figure) -> str:
    data = base64.b64encode(fig.svg).decode("ascii")
    return (f'<figure><img alt="{_esc(fig.caption)}" src="data:image/svg+xml;base64,{data}">'
            f"<figcaption>{_esc(fig.caption)}</figcaption></figure>")


# ---------------------------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------------------------


def _is_per_revolution(df: pd.DataFrame, meta: dict) -> bool:
    """A smart-tyre estimate table: one row per revolution (few rows, no lateral estimates)."""
    st = meta.get("smart_tyre")
    if isinstance(st, dict) and "per_revolution" in st:
        return bool(st["per_revolution"])
    has_tyre_est = any(c.startswith(("est_fz_", "est_fx_")) for c in df.columns)
    return has_tyre_est and not any(c.startswith("est_fy") for c in df.columns) and len(df) < 2000


def _decimate(t: np.ndarray, *ys: np.ndarray, max_points: int = MAX_PLOT_POINTS
              ) -> tuple[np.ndarray, ...]:
    """Reduce to a min/max envelope of ``ys[0]`` per bucket, so that peaks survive plotting."""
    n = t.size
    if n <= max_points:
        return (t, *ys)
    buckets = max_points // 2
    k = -(-n // buckets)
    ref = ys[0] if ys else t
    padded = np.zeros(buckets * k)
    padded[:n] = np.where(np.isfinite(ref), ref, 0.0)
    padded[n:] = padded[n - 1]
    rows = padded.reshape(buckets, k)
    base = np.arange(buckets) * k
    sel = np.concatenate([base + rows.argmin(axis=1), base + rows.argmax(axis=1), [0, n - 1]])
    sel = np.unique(np.minimum(sel, n - 1))
    return (t[sel], *(y[sel] for y in ys))


def _col(df: pd.DataFrame, name: str) -> np.ndarray | None:
    return df[name].to_numpy(dtype=float) if name in df.columns else None


def _pair_panels(t, est, sd, true, label: str, unit: str, per_rev: bool, max_points: int):
    """Estimate (+-2 sigma) against truth, and the error with the band around zero."""
    ys = [est] + [a for a in (sd, true) if a is not None]
    dec = list(_decimate(t, *ys, max_points=max_points))
    td, ed = dec[0], dec[1]
    rest = dec[2:]
    sdd = rest.pop(0) if sd is not None else None
    trd = rest.pop(0) if true is not None else None
    top = Panel(f"{label} [{unit}]" if unit else label, dots=per_rev)
    if sdd is not None:
        top.bands.append((td, ed - SIGMA_BAND * sdd, ed + SIGMA_BAND * sdd, BLUE))
    top.lines.append((td, ed, BLUE, 1.2, False))
    if trd is not None:
        top.lines.append((td, trd, BLACK, 1.0, True))
    if trd is None:
        return top, None
    # an estimate far off the truth (e.g. while a filter initialises) must not flatten the
    # truth: the panel shows the truth's range widened by twice its span, and says so
    lo, hi = finite_range([trd])
    span = max(hi - lo, 0.2 * max(abs(lo), abs(hi)), 1e-9)
    top.y_limit = (lo - 2.0 * span, hi + 2.0 * span)
    err = Panel(f"error {label} [{unit}]" if unit else f"error {label}", dots=per_rev,
                 zero_line=True, y_limit=(-2.0 * span, 2.0 * span))
    if sdd is not None:
        err.bands.append((td, -SIGMA_BAND * sdd, SIGMA_BAND * sdd, BLUE))
    err.lines.append((td, ed - trd, RED, 1.0, False))
    return top, err


def _grid_figure(df: pd.DataFrame, used: set[str], pairs: list[tuple[str, str | None, str]],
                 unit: str, caption: str, per_rev: bool) -> Figure | None:
    """Pairs (est column, true column or None, panel label) side by side: estimate against
    truth on top, error below."""
    pairs = [(e, tr if tr in df.columns else None, lab) for e, tr, lab in pairs
             if e in df.columns]
    if not pairs or "t" not in df.columns:
        return None
    t = df["t"].to_numpy(dtype=float)
    # two points (min and max) per pixel column of a panel: the envelope is exact on screen
    max_points = min(MAX_PLOT_POINTS, 2 * (W_PX // len(pairs) - M["left"]))
    tops, errs = [], []
    for e, tr, lab in pairs:
        used.update(c for c in (e, f"{e}_sd", tr) if c)
        top, err = _pair_panels(t, _col(df, e), _col(df, f"{e}_sd"),
                                _col(df, tr) if tr else None, lab, unit, per_rev, max_points)
        tops.append(top)
        if err is not None:
            errs.append(err)
    rows = [tops] + ([errs] if len(errs) == len(tops) else [])
    key = ["blue: estimate"]
    key += ["shaded: ±2σ"] if any(f"{e}_sd" in df.columns for e, _, _ in pairs) else []
    if any(tr for _, tr, _ in pairs):
        key += ["dashed black: true", "red: estimate − true"]
    return Figure(f"{caption} Key: {', '.join(key)}.", svg_grid(rows))


def _wheel_figure(df, used, stem: str, unit: str, caption: str, per_rev: bool) -> Figure | None:
    pairs = [(f"est_{stem}_{w}", f"true_{stem}_{w}", f"{stem}_{w}") for w in WHEELS]
    return _grid_figure(df, used, pairs, unit, caption, per_rev)


# Each section builder returns its figures in order, None where the columns are absent; the
# builders run in _SECTION_BUILDERS' order, so that "Other estimates" sees what the others used.


def _fx_section(df, used, per_rev):
    return [_wheel_figure(df, used, "fx", "N",
                          "Longitudinal force per wheel [N], ISO-W wheel frame, positive "
                          "traction: estimate against truth (top) and error est − true "
                          "(bottom); the ±2σ band is the noise-driven part only (not parameter "
                          "or model error).", per_rev)]


def _axle_frame(df: pd.DataFrame) -> pd.DataFrame:
    """``t`` and the axle lateral estimates with the sums of their wheel truths."""
    axle = pd.DataFrame({"t": df["t"]})
    for name, wheels in (("front", ("fl", "fr")), ("rear", ("rl", "rr"))):
        est = f"est_fy_{name}"
        if est in df.columns:
            axle[est] = df[est]
            if f"{est}_sd" in df.columns:
                axle[f"{est}_sd"] = df[f"{est}_sd"]
            if all(f"true_fy_{w}" in df.columns for w in wheels):
                axle[f"true_fy_{name}"] = sum(df[f"true_fy_{w}"] for w in wheels)
    return axle


def _fy_section(df, used, per_rev):
    axle = None
    if "t" in df.columns:
        pairs = [(f"est_fy_{a}", f"true_fy_{a}", f"Fy {a} axle") for a in ("front", "rear")]
        axle = _grid_figure(_axle_frame(df), used, pairs, "N",
                            "Axle lateral force [N], sum of the wheel-frame forces, positive to "
                            "the left: estimate against the sum of the wheel truths (top), "
                            "error (bottom); the ±2σ band is the noise-driven part only "
                            "(not parameter or model error).", per_rev)
    return [axle, _wheel_figure(df, used, "fy", "N", "Lateral force per wheel [N], ISO-W "
                                "wheel frame, positive to the left.", per_rev)]


def _fz_section(df, used, per_rev):
    return [_wheel_figure(df, used, "fz", "N", "Normal load per wheel [N], positive.", per_rev)]


def _speed_section(df, used, per_rev):
    true = "true_vx" if "true_vx" in df.columns else ("vx_ref" if "vx_ref" in df.columns else None)
    vx = _grid_figure(df, used, [("est_vx", true, f"vx (against {true or 'nothing'})")],
                      "m/s", "Vehicle speed [m/s], ISO 8855 body x, positive forward: estimate "
                      "against the reference (top), error (bottom).", per_rev)
    return [vx, _wheel_figure(df, used, "kappa", "-", "Longitudinal slip κ per wheel [-], ISO-W, "
                              "positive driving, −1 locked.", per_rev)]


def _friction_section(df, used, per_rev):
    valid, wide = _mask_invalid_friction(df), _mask_invalid_friction(df, flagged=True)
    figs = [_wheel_figure(valid, used, stem, "-", caption, per_rev) for stem, caption in (
        ("slip_peak", "Friction peak slip λ* per wheel [-] (braking slip, positive), VALID "
                      "estimates (code 2, or 3 holding a valid event's) with their ±2σ band; "
                      "hidden while initialising or flagged (flagged estimates: next figure)."),
        ("mu_peak", "Peak friction μ* per wheel [-], valid estimates, shown where λ* is."))]
    if wide is not df:
        # the slip figure only: the report stays under its 2 MB budget (flagged mu* and its sd
        # are in the friction table beside lambda*)
        figs.append(_wheel_figure(
            wide, used, "slip_peak", "-", "FLAGGED friction peak slip λ* per wheel [-]: "
            "estimates whose interval is wider than the tolerance (code 8, 'wide interval'), "
            "with their ±2σ band: not valid, drawn so that the band can be seen to cover the "
            "truth; their μ* and sd are in the friction table.", per_rev))
    return figs


def _mask_invalid_friction(df: pd.DataFrame, flagged: bool = False) -> pd.DataFrame:
    """Friction estimates outside the chosen set become gaps (NaN) in the plots.

    The flag is the first ``est_*valid*_<w>`` column: boolean (True = valid), or the friction
    estimator's status code ``est_friction_valid_<w>`` (0 none, 1 initialising, 2 valid,
    3 held, 4 no peak, 5 implausible, 8 wide interval; 6 and 7 reserved). Default: shown where
    2, or 3 holding a valid event's estimate. ``flagged``: shown where 8 (an estimate with its
    interval, flagged); the input frame itself when no sample is 8. A lower bound (4, 5;
    sd = 1 by convention) is never drawn: drawn, it reads as an estimate with a band over the
    whole panel.
    """
    valid_cols = [c for c in df.columns if c.startswith("est_") and "valid" in c]
    if not valid_cols:
        return df
    out = None
    for w in WHEELS:
        flags = [c for c in valid_cols if c.endswith(f"_{w}")]
        if not flags:
            continue
        flag = df[flags[0]].to_numpy()
        if flag.dtype == bool:
            ok = ~flag & False if flagged else flag
        elif flagged:
            ok = flag == 8
        else:  # a hold (3) takes the status of the last event it holds
            held_from = pd.Series(np.where(flag == 3, np.nan, flag)).ffill().to_numpy()
            ok = (flag == 2) | ((flag == 3) & (held_from == 2))
        for stem in ("slip_peak", "mu_peak"):
            for name in (f"est_{stem}_{w}", f"est_{stem}_{w}_sd"):
                if name in df.columns:
                    out = df.copy() if out is None else out
                    out[name] = np.where(ok, df[name].to_numpy(dtype=float), np.nan)
    if flagged and (out is None or all(
            not np.isfinite(out[f"est_slip_peak_{w}"]).any()
            for w in WHEELS if f"est_slip_peak_{w}" in out)):
        return df
    return df if out is None else out


_RAW_TYRE = re.compile(r"(encoder|tyre_accel)_(fl|fr|rl|rr)")


def _raw_tyre_section(df, used, per_rev):
    raw = [c for c in df.columns if _RAW_TYRE.fullmatch(c)]
    if not raw or "t" not in df.columns or len(df) < 2:
        return []
    t = df["t"].to_numpy(dtype=float)
    # a window where the wheel rolls fastest (at standstill the signals are only noise)
    speed = df["true_vx"] if "true_vx" in df.columns else df[raw[0]].abs().rolling(
        max(3, len(df) // 200), min_periods=1).max()
    speed = np.nan_to_num(speed.to_numpy(dtype=float))
    centre = float(np.median(t[speed >= 0.98 * speed.max()]))  # middle of the fastest stretch
    start = min(max(t[0], centre - _SENSOR_EXCERPT_S / 2), t[-1] - _SENSOR_EXCERPT_S)
    keep = (t >= start) & (t <= start + _SENSOR_EXCERPT_S)
    rows = []
    for c in raw:
        used.add(c)
        td, yd = _decimate(t[keep], df[c].to_numpy(dtype=float)[keep])
        rows.append([Panel(c, lines=[(td, yd, BLUE, 0.8, False)])])
    return [Figure(f"Raw in-tyre signals, {_SENSOR_EXCERPT_S} s at the highest speed of the run "
                   "(encoder [V], radial acceleration [m/s²]).", svg_grid(rows))]


def _other_section(df, used, per_rev):
    pairs = [(c, "true_" + c[4:], c[4:]) for c in df.columns
             if c.startswith("est_") and not c.endswith("_sd") and c not in used
             and "true_" + c[4:] in df.columns]
    return [_grid_figure(df, used, pairs[k:k + 4], "", "Other estimates against truth (units "
                         "as in the column metadata).", per_rev) for k in range(0, len(pairs), 4)]


_SECTION_BUILDERS = (
    ("Longitudinal tyre forces", _fx_section),
    ("Lateral tyre forces", _fy_section),
    ("Vertical loads", _fz_section),
    ("Speed and slip", _speed_section),
    ("Friction peak", _friction_section),
    ("In-tyre signals", _raw_tyre_section),
    ("Other estimates", _other_section),
)
