"""Metric tables on the terminal: compact by default (fits 100 columns), ``--wide`` for all.

A :class:`~contactpatch.evaluate.tables.MetricTable` can hold 20 columns (the friction table,
the per-wheel speed errors, the force baselines). The command line prints, by default, the
**compact** table: the label columns that say what a row is (scenario, run, wheel, method,
status) and the headline numbers of its kind (:data:`HEADLINES`), as many as fit
:data:`COMPACT_WIDTH` columns; ``--wide`` prints every column (split into parts that repeat the
labels on a narrow terminal, never cut); ``--json`` prints the tables as data. Under each table:
the abbreviations it uses, spelled out once (:data:`ABBREVIATIONS`), then its notes, each once.

Numbers are printed to 4 significant digits; a header is made unique when two columns would
print the same name (the second ``status`` becomes ``status (2)``).
"""

from __future__ import annotations

import re

__all__ = ["ABBREVIATIONS", "COMPACT_WIDTH", "HEADLINES", "compact_columns", "explain",
           "render", "unique_names"]

COMPACT_WIDTH = 100
"""[characters] Width the compact tables fit (a common terminal; a wider one keeps it)."""

HEADLINES: dict[str, tuple[str, ...]] = {
    # Khaknejad et al. 2012 report the maximum error; NRMSE beside it, the published maxima
    "forces": (r"^(Fx|Fy)[^%]*e_max %$", r"^e_max %$", r"^NRMSE %$", r"^published e_max %$",
               r"^(Fx|Fy)[^%]*NRMSE %$"),
    # Savaresi & Tanelli Tables 8.4/8.5: lambda* and its estimate, the error; mu* likewise;
    # the interval (sd) and the validity beside every estimate
    "friction": (r"^lambda\*_hat$", r"^lambda sd %$", r"^valid$", r"^lambda %$", r"^mu %$",
                 r"^mu\*_hat$", r"^mu sd %$", r"^true lambda\*$", r"^true mu\*$"),
    # the speed target is stated in % of speed during ABS braking
    "speed": (r"^rms v error \[%\]$", r"^max \|v error\| \[%\]$",
              r"^rms slip error \[-\], worst wheel$", r"^rms v error \[m/s\]$",
              r"^max \|v error\| \[m/s\]$"),
    # acceptance: Fz RMS in % of the static load, Fx RMS in % of the peak
    "smart_tyre": (r"^fz_rms_pct_static$", r"^fx_rms_pct_peak$", r"^revolutions$"),
}
"""Kind -> regular expressions of its headline number columns, in order of importance."""

_LABELS: dict[str, tuple[str, ...]] = {
    "forces": ("scenario", "force", "channel"),
    "friction": ("scenario", "run", "v", "wheel", "method", "status"),
    "speed": ("scenario", "phase"),
    "smart_tyre": ("scenario", "wheel"),
}

ABBREVIATIONS: dict[str, str] = {
    "[K]": "[K] = Khaknejad et al. 2012, the VEF-RLS tyre-force estimator's paper",
    "[ST]": "[ST] = Savaresi & Tanelli, Active Braking Control Systems Design for Vehicles, "
            "Springer 2010, §8.3",
    "VEF": "VEF = variable exponential forgetting (the RLS of [K])",
    "RML+ML": "RML+ML = recursive maximum likelihood of the slip curve plus a maximum-"
              "likelihood peak (the second method of [ST])",
    "NRMSE": "NRMSE = RMS error normalised by the channel's RMS",
}
"""Token -> its explanation, printed once under a table that uses the token."""


def _is_label(data, col) -> bool:
    return data[col].dtype.kind not in "iufb"


def unique_names(columns) -> list[str]:
    """Column headers with repeats numbered: ``status``, ``status (2)``.

    Parameters
    ----------
    columns : iterable
        The column names.

    Returns
    -------
    list of str
        Unique headers, in order.
    """
    seen: dict[str, int] = {}
    out = []
    for c in map(str, columns):
        seen[c] = seen.get(c, 0) + 1
        out.append(c if seen[c] == 1 else f"{c} ({seen[c]})")
    return out


def compact_columns(mt, width: int = COMPACT_WIDTH, cells: dict | None = None) -> list:
    """The columns of the compact table: its labels and headline numbers that fit ``width``.

    Parameters
    ----------
    mt : MetricTable
        The table.
    width : int [characters]
        The width to fit.
    cells : dict or None
        Column -> printed cells (computed when None).

    Returns
    -------
    list
        Column keys of ``mt.data`` (repeated names numbered), in the table's order.
    """
    mt = _with_unique_names(mt)
    data = mt.data
    cells = cells or {c: [_cell(v) for v in data[c]] for c in data.columns}
    cols = list(data.columns)
    wanted_labels = _LABELS.get(mt.kind)
    labels = [c for c in cols if _is_label(data, c)
              and (wanted_labels is None or str(c) in wanted_labels)]
    if not labels:
        labels = [c for c in cols if _is_label(data, c)][:2]
    numbers = [c for c in cols if not _is_label(data, c)]
    patterns = HEADLINES.get(mt.kind)
    if patterns:
        ranked = []
        for pat in patterns:
            ranked += [c for c in numbers if re.search(pat, str(c)) and c not in ranked]
    else:
        ranked = numbers
    # labels wrap at spaces down to their longest word; numbers never shrink
    used = 4 + sum(_need(c, cells, label=True) for c in labels)
    chosen = []
    for c in ranked:
        need = _need(c, cells, label=False)
        if used + need > width and chosen:
            break
        chosen.append(c)
        used += need
    keep = set(labels) | set(chosen)
    return [c for c in cols if c in keep]


LABEL_WIDTH = 30
"""[characters] A compact table's label column is at least this wide (or its longest value):
a scenario name wraps to two or three lines, not to five."""


def _need(c, cells: dict, label: bool) -> int:
    """Width a column takes in the compact table, padding and separator included."""
    words = [w for v in cells[c] for w in (v.split() if label else [v])]
    header = str(c)
    # a header of up to 12 characters stays on one line; a longer one wraps to two
    head = len(header) if len(header) <= 12 else max(
        max((len(w) for w in header.split()), default=1), -(-len(header) // 2))
    longest_word = max((len(w) for w in words), default=1)
    if label:
        longest = max((len(v) for v in cells[c]), default=1)
        return max(head, longest_word, min(longest, LABEL_WIDTH)) + 3
    return max(head, longest_word) + 3


def explain(mt, columns=None) -> list[str]:
    """The abbreviations the table uses (title, headers, cells, notes), spelled out once each.

    Parameters
    ----------
    mt : MetricTable
        The table.
    columns : list or None
        The columns printed (all when None).

    Returns
    -------
    list of str
        One line per abbreviation used.
    """
    columns = list(mt.data.columns) if columns is None else columns
    text = " ".join([mt.title, *map(str, columns), *mt.notes,
                     *(str(v) for c in columns if _is_label(mt.data, c) for v in mt.data[c])])
    lines = []
    for token, line in ABBREVIATIONS.items():
        pattern = re.escape(token) if token.startswith("[") else rf"\b{re.escape(token)}"
        if re.search(pattern, text):
            lines.append(line)
    return lines


def render(tables, console, *, wide: bool = True) -> int:
    """Print metric tables with rich (module docstring).

    Parameters
    ----------
    tables : sequence of MetricTable
        The tables.
    console : rich.console.Console
        Where to print (standard output).
    wide : bool
        Every column (True) or the compact table (False).

    Returns
    -------
    int
        The number of columns left out (0 when ``wide``).
    """
    from rich.console import Console
    from rich.measure import Measurement

    hidden = 0
    for mt in tables:
        mt = _with_unique_names(mt)
        cells = {c: [_cell(v) for v in mt.data[c]] for c in mt.data.columns}
        cols = list(mt.data.columns) if wide else compact_columns(mt, COMPACT_WIDTH, cells)
        hidden += len(mt.data.columns) - len(cols)
        target = console
        if wide and not console.is_terminal:
            table = _rich_table(mt, cols, cells, mt.title)
            natural = Measurement.get(console, console.options.update_width(400), table).maximum
            target = Console(file=console.file, width=max(console.width, natural),
                             highlight=False, markup=False)
            target.print(table)
        else:
            width = console.width - 1 if wide else min(console.width - 1, COMPACT_WIDTH)
            parts = _column_parts(mt, cols, cells, width)
            for k, part in enumerate(parts):
                title = mt.title if len(parts) == 1 else f"{mt.title} ({k + 1}/{len(parts)})"
                if wide:
                    target.print(_rich_table(mt, part, cells, title))
                else:  # the title on its own line, whole (a long one is not wrapped)
                    target.print(title, soft_wrap=True, highlight=False, markup=False)
                    # labels at least their compact width, numbers at most theirs (a header
                    # wraps to two lines): the layout compact_columns counted
                    widths = {c: _need(c, cells, label=_is_label(mt.data, c)) - 3 for c in part}
                    target.print(_rich_table(mt, part, cells, None, widths), width=width + 1)
        shown = list(dict.fromkeys([*explain(mt, cols), *mt.notes]))
        for note in shown:
            if wide:
                target.print(f"  {note}", highlight=False, markup=False,
                             soft_wrap=not console.is_terminal)
            else:  # wrapped to the compact width, continuation lines indented
                import textwrap

                for line in textwrap.wrap(note, COMPACT_WIDTH - 4, initial_indent="  ",
                                          subsequent_indent="    "):
                    target.print(line, highlight=False, markup=False)
        target.print()
    return hidden


def _with_unique_names(mt):
    """The table itself, or a copy whose repeated column names are numbered."""
    names = unique_names(mt.data.columns)
    if names == list(map(str, mt.data.columns)):
        return mt
    import dataclasses

    data = mt.data.copy()
    data.columns = names
    return dataclasses.replace(mt, data=data)


def _column_parts(mt, cols: list, cells: dict, width: int) -> list[list]:
    """The columns split into parts whose narrowest layout fits ``width``; the leading label
    columns (before the first number) start every part."""
    n_keys = next((k for k, c in enumerate(cols) if not _is_label(mt.data, c)), len(cols))
    keys, rest = cols[:n_keys], cols[n_keys:]

    def need(c) -> int:
        return _min_width(mt, c, cells) + 3  # padding and separator

    base = sum(need(c) for c in keys) + 2
    parts, cur, used = [], [], base
    for c in rest:
        if cur and used + need(c) > width:
            parts.append(keys + cur)
            cur, used = [], base
        cur.append(c)
        used += need(c)
    if cur or not parts:
        parts.append(keys + cur)
    return parts


def _min_width(mt, c, cells: dict) -> int:
    """Narrowest readable column: a number whole, a label and the header by their longest word."""
    label = _is_label(mt.data, c)
    words = [w for v in cells[c] for w in (v.split() if label else [v])]
    words += str(c).split()
    return max((len(w) for w in words), default=1)


def _rich_table(mt, cols: list, cells: dict, title: str | None, widths: dict | None = None):
    from rich import box
    from rich.table import Table
    from rich.text import Text

    # Text, not str: rich reads "[m/s]" in a header as a markup tag and drops it (units lost)
    table = Table(title=Text(title) if title else None, title_justify="left",
                  box=box.SIMPLE_HEAD)
    for c in cols:  # never narrower than its longest number or word: nothing is cut
        label = _is_label(mt.data, c)
        fixed = (widths or {}).get(c)
        table.add_column(Text(str(c)), justify="left" if label else "right",
                         overflow="fold",
                         min_width=fixed if fixed is not None and label else _min_width(
                             mt, c, cells),
                         max_width=fixed if fixed is not None and not label else None,
                         # nothing to wrap (a number, a one-word label): rich's collapse
                         # must not pick it, it would re-expand to min_width and overflow
                         no_wrap=_min_width(mt, c, cells) >= max(
                             [len(v) for v in cells[c]] + [len(str(c))]))
    for k in range(len(mt.data)):
        table.add_row(*(Text(cells[c][k]) for c in cols))
    return table


def _cell(v) -> str:
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if v != v:
            return "–"
        return f"{v:.4g}" if abs(v) < 1e5 else f"{v:.0f}"
    return str(v)
