"""The summary page of a sweep, ``summary.html``: the points' counts, the fixed parameters, each
headline metric against each swept parameter (every point as a dot, and the median with its
min-max over the other parameters), the failed points and the whole table. Self-contained:
PNGs embedded, no scripts (``templates/sweep_summary.html.j2``).
"""

from __future__ import annotations

import base64
import io
import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from suspension_helpers.engine import utc_now
from suspension_helpers.study_pages import templates
from suspension_helpers.sweep_spec import describe_point, value_text


def _metric_columns(sweep, table) -> list[str]:
    ok = table[table["status"] == "ok"]
    if sweep.target.metrics is not None:
        return [m for m in sweep.target.metrics if m in table.columns]
    skip = set(sweep.swept) | {"status", "seconds", "error", "cached", "key", "report"}
    return [c for c in table.columns if c not in skip and len(ok)
            and pd.api.types.is_numeric_dtype(ok[c]) and not pd.api.types.is_bool_dtype(ok[c])][:8]


def _figure_png(table, parameter: str, metrics: Sequence[str]) -> str:
    """A PNG (base64) of each metric against *parameter*: every point as a dot, min-max bars
    and the median over the other parameters (seeds, ...) at each value."""
    ok = table[table["status"] == "ok"]
    values = list(dict.fromkeys(ok[parameter].tolist()))
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
    if numeric:
        values = sorted(values)
    positions = {v: (v if numeric else i) for i, v in enumerate(values)}
    columns = min(len(metrics), 3)
    rows = math.ceil(len(metrics) / columns)
    # fixed margins, whatever the style in use sets: a layout engine would cost more than
    # drawing the figure
    fig = Figure(figsize=(4.2 * columns, 3.2 * rows), layout="none")
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.14 if rows == 1 else 0.08, top=0.9 if rows == 1 else 0.94,
                        wspace=0.3, hspace=0.45)
    for i, metric in enumerate(metrics):
        ax = fig.add_subplot(rows, columns, i + 1)
        data = pd.to_numeric(ok[metric], errors="coerce")
        x = np.array([positions[v] for v in ok[parameter]], dtype=float)
        ax.plot(x, data, "o", color="0.35", markerfacecolor="none", markersize=4, zorder=3, label="points")
        stats = [(positions[v], data[ok[parameter] == v].dropna()) for v in values]
        stats = [(p, d) for p, d in stats if len(d)]
        if stats:
            xs = np.array([p for p, _ in stats], dtype=float)
            med = np.array([d.median() for _, d in stats])
            low = np.array([d.min() for _, d in stats])
            high = np.array([d.max() for _, d in stats])
            ax.errorbar(xs, med, yerr=[med - low, high - med], fmt="s-", color="C0", capsize=3,
                        label="median, min-max")
            finite = data.dropna()
            if len(finite) and (finite > 0).all() and finite.max() / finite.min() > 100:
                ax.set_yscale("log")
        if not numeric:
            ax.set_xticks(range(len(values)), [value_text(v)[:24] for v in values], rotation=20, fontsize=7)
        ax.set_xlabel(parameter)
        ax.set_title(metric, fontsize=10)
        if i == 0:
            ax.legend(fontsize=7)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def summary_html(sweep, table, code: str) -> str:
    """The sweep's summary page (a :class:`suspension_helpers.sweep_spec.Sweep` and its results
    table): self-contained (embedded PNGs, no scripts)."""
    metrics = _metric_columns(sweep, table)
    ok = table[table["status"] == "ok"]
    plotted = [p for p in sweep.swept if p != "seed" and ok[p].nunique() > 1] if len(ok) and metrics else []
    figures = [{"parameter": parameter, "png": _figure_png(table, parameter, metrics),
                "alt": f"{', '.join(metrics)} against {parameter}: every point, and the median with "
                       "min-max over the others"} for parameter in plotted]
    failed = table[table["status"] == "failed"]
    shown = table.astype(object).where(table.notna(), "")
    return templates().get_template("sweep_summary.html.j2").render(
        title=f"Sweep of {sweep.target.name}", description=sweep.target.description, points=len(table),
        counts=", ".join(f"{n} {status}" for status, n in table["status"].value_counts().items()),
        code=code, generated=utc_now(), spec_description=sweep.spec.get("description"),
        fixed=[(name, value_text(value)) for name, value in (sweep.fixed or {}).items()],
        figures=figures,
        failed=[(describe_point(dict(row), sweep.swept), str(row["error"])) for _, row in failed.iterrows()],
        table=shown.to_html(index=False, float_format=lambda v: f"{v:.6g}", escape=True, border=0))
