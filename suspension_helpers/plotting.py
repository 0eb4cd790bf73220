"""One plotting style and the study's figures (in the manner of the paper's Figures 6-9).

Call :func:`use_style` once, in a notebook's first cell. The style is fixed (DejaVu Sans, which
ships with matplotlib; 100 dpi; fixed sizes) so figures are reproducible for the figure
regression tests (``matplotlib.testing.compare.compare_images``).
"""
from __future__ import annotations

import textwrap

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.lines import Line2D

from . import report
from .report import UNITS

STYLE = {
    "font.family": "DejaVu Sans",
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "lines.linewidth": 1.2,
    "figure.dpi": 150,
    "savefig.dpi": 150,
    "figure.constrained_layout.use": True,
    "axes.prop_cycle": matplotlib.cycler(color=["#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                                "#ff7f0e", "#8c564b"]),
    "path.simplify": False,
    "svg.hashsalt": "suspension-study",
}

# One colour, marker and line style per design for the whole study: every figure that shows a
# design draws it so (:func:`design_style`). Colour: the design; line style: where it comes from
# (solid the passive car and the printed variant, dashed the physical variant, dotted the
# paper's published designs).
DESIGN_STYLES = {
    "passive (Table 2)": {"color": "#1f77b4", "marker": "o", "linestyle": "-"},
    "paper GA-LQR": {"color": "#ff7f0e", "marker": "s", "linestyle": ":"},
    "paper GA-CB": {"color": "#8c564b", "marker": "D", "linestyle": ":"},
    "GA-LQR printed": {"color": "#d62728", "marker": "^", "linestyle": "-"},
    "GA-LQR physical": {"color": "#e377c2", "marker": "v", "linestyle": "--"},
    "GA-CB passive printed": {"color": "#2ca02c", "marker": "<", "linestyle": "-"},
    "GA-CB passive physical": {"color": "#17becf", "marker": ">", "linestyle": "--"},
    "GA-CB printed": {"color": "#9467bd", "marker": "X", "linestyle": "-"},
    "GA-CB physical": {"color": "#bcbd22", "marker": "P", "linestyle": "--"},
    "GA random road": {"color": "#7f7f7f", "marker": "*", "linestyle": "-."},
    "semi-active skyhook": {"color": "#1f77b4", "marker": "o", "linestyle": "-."},
    "semi-active groundhook": {"color": "#2ca02c", "marker": "s", "linestyle": "-."},
    "semi-active hybrid": {"color": "#9467bd", "marker": "D", "linestyle": "-."},
}
OTHER = {"color": "#555555", "marker": ".", "linestyle": "-."}


def design_key(label: str) -> str | None:
    """The :data:`DESIGN_STYLES` key of a design label as the notebooks write it ("GA-LQR
    printed (this study)", "paper GA-CB (Tables 3, 5)", "GA-CB (paper)", "passive", ...), or
    None for a label that names no design of the study."""
    text = label.lower()
    if "random road" in text:
        return "GA random road"
    for law in ("skyhook", "groundhook", "hybrid"):
        if law in text:
            return f"semi-active {law}"
    if "paper" in text:
        return "paper GA-LQR" if "lqr" in text else "paper GA-CB" if "cb" in text else None
    if text.startswith("passive"):
        return "passive (Table 2)"
    variant = "physical" if "physical" in text else "printed" if "printed" in text else None
    if variant is None:
        return None
    if "ga-lqr" in text:
        return f"GA-LQR {variant}"
    if "ga-cb" in text:
        stage = "passive " if ("passive" in text or "stage 1" in text) else ""
        return f"GA-CB {stage}{variant}"
    return None


def design_style(label: str) -> dict:
    """Colour, marker and line style of a design (:data:`DESIGN_STYLES`)."""
    return dict(DESIGN_STYLES.get(design_key(label), OTHER))


PASSIVE = {**{k: v for k, v in DESIGN_STYLES["passive (Table 2)"].items() if k != "marker"},
           "label": "passive"}
ACTIVE = {"color": "#d62728", "linestyle": "--", "label": "active"}
CORNER_LABELS = {"fl": "front left", "fr": "front right", "rl": "rear left", "rr": "rear right",
                 "qc": "quarter car"}


def use_style() -> None:
    """Apply the study's fixed matplotlib style, and show every table by the study's one
    formatter (``report.table_html``), whole (no truncated cells)."""
    matplotlib.rcParams.update(STYLE)
    report.use_tables()
    pd.set_option("display.precision", 4)
    pd.set_option("display.max_colwidth", None)
    pd.set_option("display.max_rows", 200)
    pd.set_option("display.max_columns", 50)
    pd.set_option("display.width", 200)


def _line(label: str, fallback: dict) -> dict:
    """Line keywords of a design: its study style, or ``fallback`` for a label of no design."""
    style = DESIGN_STYLES.get(design_key(label))
    line = {k: v for k, v in (style or fallback).items() if k in ("color", "linestyle")}
    return {**line, "label": label}


def _pair(ax, t, passive, active, labels):
    ax.plot(t, passive, **_line(labels[0], PASSIVE))
    if active is not None:
        ax.plot(t, active, **_line(labels[1], ACTIVE))


def _caption(fig, text: str, width: int = 150) -> None:
    """``text`` under the figure's axes, wrapped to ``width`` characters; the constrained
    layout keeps the room it needs (the figure grows by the caption's height)."""
    lines = textwrap.wrap(text, width)
    height = 0.16 * len(lines) + 0.1                              # inches at 7 pt
    w, h = fig.get_size_inches()
    fig.set_size_inches(w, h + height)
    fig.get_layout_engine().set(rect=(0, height / (h + height), 1, h / (h + height)))
    fig.text(0.01, 0.01, "\n".join(lines), fontsize=7, ha="left", va="bottom")


def _finish(fig, axes, title):
    """Time axis label on the bottom row, and the figure's title if any."""
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    if title:
        fig.suptitle(title)


def quarter_car_figure(passive, active=None, labels=("passive", "active"), title=""):
    """Figure 6/7 layout: (a) road, (b) travel, (c) sprung and (d) unsprung displacement.

    ``passive`` and ``active`` are single-design DataFrames from ``simulate_frame``.
    """
    fig, axes = plt.subplots(2, 2, figsize=(8, 5.2), sharex=True)
    t = passive["t"]
    panels = [("zr_qc", "(a) road profile", "road height [m]"),
              ("travel_qc", "(b) suspension travel", "Zs - Zu [m]"),
              ("zs", "(c) sprung mass displacement", "Zs [m]"),
              ("zu", "(d) unsprung mass displacement", "Zu [m]")]
    for ax, (col, head, ylabel) in zip(axes.flat, panels):
        if col == "zr_qc":
            ax.plot(t, passive[col], color="k", label="road")
        else:
            _pair(ax, t, passive[col], None if active is None else active[col], labels)
        ax.set_title(head)
        ax.set_ylabel(ylabel)
        ax.legend(loc="best")
    _finish(fig, axes, title)
    return fig


def full_car_figures(passive, active=None, labels=("passive", "active"), title=""):
    """Figure 8/9 layout as two figures: body motion and the four wheels, (body, wheels)
    (:func:`full_car_body_figure`, :func:`full_car_wheels_figure`)."""
    return (full_car_body_figure(passive, active, labels, title),
            full_car_wheels_figure(passive, active, labels, title))


def full_car_body_figure(passive, active=None, labels=("passive", "active"), title=""):
    """The full car's body motion, its panels lettered in order: (a) road under each wheel,
    (b) pitch, (c) roll, (d) heave (the paper's Figure 8/9 a, c, d, e)."""
    t = passive["t"]
    body, axes = plt.subplots(2, 2, figsize=(8, 5.2), sharex=True)
    ax = axes[0, 0]
    for c in ("fl", "fr", "rl", "rr"):
        ax.plot(t, passive[f"zr_{c}"], label=CORNER_LABELS[c])
    ax.set_title("(a) road under each wheel")
    ax.set_ylabel("road height [m]")
    ax.legend(loc="best")
    for ax, (col, head, ylabel, scale) in zip(
            [axes[0, 1], axes[1, 0], axes[1, 1]],
            [("theta", "(b) pitch angle", "pitch [deg]", 180 / np.pi),
             ("phi", "(c) roll angle", "roll [deg]", 180 / np.pi),
             ("z", "(d) sprung mass (heave) displacement", "Z [m]", 1.0)]):
        _pair(ax, t, passive[col] * scale, None if active is None else active[col] * scale,
              labels)
        ax.set_title(head)
        ax.set_ylabel(ylabel)
        ax.legend(loc="best")
    _finish(body, axes, title)
    return body


def full_car_wheels_figure(passive, active=None, labels=("passive", "active"), title=""):
    """The full car's four wheels: per corner, the suspension travel and the unsprung
    displacement (the paper's Figure 8/9 b and f), lettered in order."""
    t = passive["t"]
    wheels, axes = plt.subplots(4, 2, figsize=(8, 8.5), sharex=True)
    letters = iter("abcdefgh")
    for row, c in enumerate(("fl", "fr", "rl", "rr")):
        for ax, (col, head, ylabel) in zip(
                axes[row], [(f"travel_{c}", "suspension travel", "travel [m]"),
                            (f"zu_{c}", "unsprung mass displacement", "Zu [m]")]):
            _pair(ax, t, passive[col], None if active is None else active[col], labels)
            ax.set_title(f"({next(letters)}) {head}, {CORNER_LABELS[c]}")
            ax.set_ylabel(ylabel)
            ax.legend(loc="best")
    _finish(wheels, axes, title)
    return wheels


def convergence_figure(results: dict, title="GA convergence", unstable=1e12):
    """Per GA run: (a) how far the best cost of each generation lies above the run's final
    best, relative, log scale (so a 3 % improvement is as visible as a factor of 100; the line
    ends where the final best is reached); (b) the median cost of the generation's stable
    designs (those below ``unstable``, the objectives' cost of a design that fails the
    stability rule), log scale. Under a penalised objective the population often splits into
    designs that meet the constraints and designs that pay a penalty; the median then jumps
    between the two groups."""
    fig, (best_ax, median_ax) = plt.subplots(1, 2, figsize=(9, 3.6))
    for k, (name, res) in enumerate(results.items()):
        gens = np.arange(res.best_per_generation.size)
        best = res.best_per_generation
        above = (best - best[-1]) / abs(best[-1])
        best_ax.semilogy(gens, np.where(above > 0, above, np.nan), color=f"C{k}",
                         marker=".", markersize=3, label=f"{name} (final {best[-1]:.4g})")
        scores = np.where(res.score_history < unstable, res.score_history, np.nan)
        median_ax.semilogy(gens, np.nanmedian(scores, axis=1), color=f"C{k}", label=name)
    best_ax.set_ylabel("(best - final best) / final best [-]")
    best_ax.set_title("(a) best of each generation, above the final best")
    median_ax.set_ylabel("cost J [-]")
    median_ax.set_title("(b) median of the stable designs")
    for ax in (best_ax, median_ax):
        ax.set_xlabel("generation")
        ax.legend(loc="best", fontsize=7)
    fig.suptitle(title)
    return fig


def transmissibility_figure(f, responses: dict, invariant=None, title="", note=""):
    """Transmissibility from road displacement, 0.1-30 Hz, log-log: one row per wheel, one
    column per quantity (weighted body acceleration, travel, tyre deflection), each design in
    its study style (:func:`design_style`).

    ``responses``: {wheel: {design label: {quantity: magnitude (len(f),)}}}, as from
    ``frequency.transmissibility`` per design. ``invariant``: the passive quarter car's
    invariant points (``frequency.invariant_points``), marked where their quantity is drawn,
    and explained under the figure with ``note`` (e.g. which designs of a table it shows).
    """
    wheels = list(responses)
    quantities = ("body acceleration", "travel", "tyre deflection")
    units = {"body acceleration": "(m/s²)/m, Wk-weighted", "travel": "m/m",
             "tyre deflection": "m/m"}
    fig, axes = plt.subplots(len(wheels), 3, figsize=(10, 2.6 * len(wheels) + 0.6),
                             squeeze=False, sharex=True)
    for row, wheel in enumerate(wheels):
        for col, quantity in enumerate(quantities):
            ax = axes[row, col]
            for label, curves in responses[wheel].items():
                ax.loglog(f, curves[quantity], **_line(label, OTHER))
            if invariant and quantity in invariant:
                fi, value = invariant[quantity]
                ax.axvline(fi, color="0.5", linewidth=0.8, linestyle=":")
                ax.plot([fi], [value], "ko", markersize=4, label=f"invariant point {fi:.2f} Hz")
            ax.set_title(f"{quantity}, {CORNER_LABELS.get(wheel, wheel)}")
            ax.set_ylabel(units[quantity])
    for ax in axes[-1]:
        ax.set_xlabel("frequency [Hz]")
    axes[0, 0].legend(loc="lower left", fontsize=6)
    caption = [note] if note else []
    if invariant:
        caption.append("Invariant points (dots): the frequencies at which the passive quarter car's "
                       "transmissibility is the same whatever its damper, the wheel-hop frequency "
                       "sqrt(Kt/Mu) for body acceleration and sqrt(Kt/(Ms+Mu)) for travel "
                       "(tyre damping neglected): no passive damper can lower them there.")
    if caption:
        _caption(fig, " ".join(caption))
    if title:
        fig.suptitle(title)
    return fig


def pareto_figure(fronts: dict, placed: dict | None = None, title=""):
    """Pareto fronts in the plane of their first two objectives, the third (if any) as the
    colour; ``fronts``: {label: pareto.Front} drawn as point sets with distinct markers;
    ``placed``: {label: objective vector} of designs, each marked in its study style
    (:func:`design_style`). An axis whose points span more than a factor of 20 is
    logarithmic, so that one far design does not squash the front into a corner (the axis
    label says so)."""
    fronts = dict(fronts)
    problem = next(iter(fronts.values())).problem
    names = problem.objectives

    def axis_label(name):
        return f"{problem.labels[name]} [{problem.units[name]}]"

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    markers = ("o", "s", "^", "D")
    scatter = None
    for k, (label, front) in enumerate(fronts.items()):
        colour = front.F[:, 2] if len(names) > 2 else f"C{k}"
        scatter = ax.scatter(front.F[:, 0], front.F[:, 1], c=colour, s=14,
                             marker=markers[k % len(markers)], cmap="viridis", label=label)
    for label, f in (placed or {}).items():
        style = design_style(label)
        ax.plot(f[0], f[1], style["marker"], color=style["color"], markersize=8,
                markeredgecolor="black", markeredgewidth=0.6, label=label)
    if len(names) > 2 and scatter is not None:
        fig.colorbar(scatter, ax=ax, label=axis_label(names[2]))
    points = np.vstack([front.F[:, :2] for front in fronts.values()]
                       + [np.atleast_2d(np.asarray(f, float)[:2]) for f in (placed or {}).values()])
    for k, (set_label, set_scale) in enumerate(((ax.set_xlabel, ax.set_xscale),
                                                (ax.set_ylabel, ax.set_yscale))):
        values = points[:, k][np.isfinite(points[:, k]) & (points[:, k] > 0)]
        wide = values.size and values.max() / values.min() > 20
        if wide:
            set_scale("log")
        set_label(axis_label(names[k]) + (", log scale" if wide else ""))
    ax.legend(fontsize=7, loc="best")
    if title:
        ax.set_title(title)
    return fig


# ISO 2631-1 Annex C comfort bands, by their lower edges (m/s²), for colouring a_w
COMFORT_EDGES = (0.0, 0.315, 0.63, 1.0, 1.6, 2.5, 10.0)
COMFORT_NAMES = ("not uncomfortable", "a little uncomfortable", "fairly uncomfortable",
                 "uncomfortable", "very uncomfortable", "extremely uncomfortable")


def comfort_heatmaps(table, designs, classes, speeds, title=""):
    """One small heat map per design: a_w (m/s², annotated) over road class (rows) and speed
    (columns), coloured by the ISO 2631-1 comfort band it falls in (bands taken at their
    lower edges 0.315, 0.63, 1, 1.6, 2.5 m/s², where the standard's overlapping bands begin).
    ``table``: rows with columns design, road class, speed [m/s], a_w [m/s²]."""
    cmap = ListedColormap(plt.get_cmap("RdYlGn_r")(np.linspace(0.05, 0.95, len(COMFORT_NAMES))))
    norm = BoundaryNorm(COMFORT_EDGES, cmap.N)
    columns = min(3, len(designs))
    rows = -(-len(designs) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(3.3 * columns, 2.3 * rows + 0.8),
                             squeeze=False)
    image = None
    for ax, design in zip(axes.ravel(), designs):
        part = table[table["design"] == design].pivot(index="road class", columns="speed [m/s]",
                                                     values="a_w [m/s²]")
        part = part.loc[list(classes), list(speeds)]
        image = ax.imshow(part.to_numpy(dtype=float), cmap=cmap, norm=norm, aspect="auto")
        for (i, j), value in np.ndenumerate(part.to_numpy(dtype=float)):
            ax.text(j, i, f"{value:.2f}", ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(speeds)), [f"{s:g}" for s in speeds])
        ax.set_yticks(range(len(classes)), list(classes))
        ax.set_title(design, fontsize=8)
        ax.grid(False)
    for ax in axes.ravel()[len(designs):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("speed [m/s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("ISO 8608 class")
    bar = fig.colorbar(image, ax=axes, ticks=[(a + b) / 2 for a, b in zip(COMFORT_EDGES, COMFORT_EDGES[1:])],
                       shrink=0.9)
    bar.ax.set_yticklabels([f"{name}\n({low:g}-{high:g} m/s²)" if high < 10 else f"{name}\n(above {low:g} m/s²)"
                            for name, low, high in zip(COMFORT_NAMES, COMFORT_EDGES, COMFORT_EDGES[1:])],
                           fontsize=6)
    fig.suptitle((title + "\n" if title else "") + "each cell: a_w [m/s²] at that class and speed")
    return fig


def random_road_curves(table, designs, road_class, title=""):
    """a_w, the RMS dynamic tyre load ratio and the RMS travel against speed on one road class,
    one line per design in its study style (:func:`design_style`), on log axes (one design far
    above the others must not flatten the rest into a line at 0), with the ISO 2631-1 comfort
    thresholds marked on the a_w panel. ``table`` as for :func:`comfort_heatmaps`, with the
    columns "tyre load / static load" and "RMS travel [m]"."""
    part = table[table["road class"] == road_class]
    columns = {"a_w [m/s²]": "(a) a_w [m/s²]", "tyre load / static load":
               "(b) RMS dynamic tyre load / static load [-]", "RMS travel [m]": "(c) RMS travel [m]"}
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.6))
    for design in designs:
        rows = part[part["design"] == design].sort_values("speed [m/s]")
        style = design_style(design)
        for ax, column in zip(axes, columns):
            ax.plot(rows["speed [m/s]"], rows[column].astype(float), markersize=3,
                    label=design, **style)
    for ax, (column, label) in zip(axes, columns.items()):
        ax.set_xlabel("speed [m/s]")
        ax.set_yscale("log")
        ax.set_title(label)
    for edge in COMFORT_EDGES[1:5]:
        axes[0].axhline(edge, color="0.6", linestyle=":", linewidth=0.8)
    axes[0].text(0.02, 0.98, "dotted: ISO 2631-1 comfort thresholds\n0.315, 0.63, 1, 1.6 m/s²",
                 transform=axes[0].transAxes, fontsize=6, va="top")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside right upper", fontsize=6)
    fig.suptitle(title or f"ISO 8608 class {road_class}")
    return fig


def robustness_figure(runs, variables, title=""):
    """The optimal cost J and each optimal variable against bump speed: one line per bump
    height (colour) and objective variant (solid printed, dashed physical), the median over
    the seeds with a bar from their min to their max. ``runs``: one row per GA run with the
    columns variant, road_speed, road_height, J and the variables (a sweep's table)."""
    quantities = ["J"] + list(variables)
    columns = 3
    rows = -(-len(quantities) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(10, 2.9 * rows + 0.4), squeeze=False)
    heights = sorted(runs["road_height"].unique())
    styles = {"printed": "-", "physical": "--"}
    for ax, quantity in zip(axes.ravel(), quantities):
        for k, height in enumerate(heights):
            for variant, style in styles.items():
                part = runs[(runs["road_height"] == height) & (runs["variant"] == variant)]
                if part.empty:
                    continue
                stats = part.groupby("road_speed")[quantity].agg(["min", "median", "max"])
                ax.errorbar(stats.index, stats["median"],
                            yerr=[stats["median"] - stats["min"], stats["max"] - stats["median"]],
                            color=f"C{k % 6}", linestyle=style, marker="o", markersize=3,
                            capsize=2, label=f"{height:g} m, {variant}")
        ax.set_yscale("log")
        unit = "-" if quantity == "J" else UNITS.get(quantity[:2], "-")
        ax.set_title(f"({chr(97 + quantities.index(quantity))}) optimal {quantity}")
        ax.set_ylabel(f"{quantity} [{unit}], log scale")
        ax.set_xlabel("bump speed [m/s]")
    for ax in axes.ravel()[len(quantities):]:
        ax.set_visible(False)
    handles = ([Line2D([], [], color=f"C{k % 6}", marker="o", markersize=3, label=f"bump {h:g} m")
                for k, h in enumerate(heights)]
               + [Line2D([], [], color="0.3", linestyle=style, label=f"{variant} variant")
                  for variant, style in styles.items()])
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=7)
    fig.suptitle((title + "\n" if title else "")
                 + "points: median over the seeds; bars: from their minimum to their maximum")
    return fig


def actuator_sweeps(sweeps: dict, designs, passive: float, passive_label: str, title=""):
    """a_w on the bump against each actuator setting (``sweeps``: setting column -> the table
    of ``actuators.actuator_sweep``), one line per design in its study style, on log axes; a
    design whose sampled loop diverged at a setting has no point there (marked x on the axis).
    The optimised passive car's a_w (``passive``) is the dashed line the active designs must
    stay under to be worth their actuator."""
    fig, axes = plt.subplots(1, len(sweeps), figsize=(10, 3.6), squeeze=False)
    for ax, (column, table) in zip(axes[0], sweeps.items()):
        for k, design in enumerate(designs):
            rows = table[table["design"] == design].sort_values(column)
            style = design_style(design)
            ax.plot(rows[column], rows["a_w [m/s²]"].astype(float), markersize=3, label=design, **style)
            lost = rows[~rows["stable"].astype(bool)]
            if len(lost):
                ax.plot(lost[column], np.full(len(lost), passive * 0.5 * 0.93 ** k), "x",
                        color=style.get("color", "k"), markersize=5)
        ax.axhline(passive, color="0.3", linestyle="--", linewidth=0.9)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(column)
        ax.set_title(f"a_w [m/s²] against {column.split(' [')[0]}")
    axes[0][0].text(0.02, 0.02, f"dashed: {passive_label}\nx: the sampled loop diverged",
                    transform=axes[0][0].transAxes, fontsize=6, va="bottom")
    fig.legend(*axes[0][0].get_legend_handles_labels(), loc="outside right upper", fontsize=6)
    fig.suptitle(title)
    return fig


def energy_figure(table, designs, road_class: str, title=""):
    """Energy the actuators draw (kWh/100 km, no regeneration) against speed on one ISO 8608
    class, one line per design, log axes; dampers draw none and are left out."""
    part = table[table["road class"] == road_class]
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for design in designs:
        rows = part[part["design"] == design].sort_values("speed [m/s]")
        values = rows["energy drawn [kWh/100 km]"].astype(float)
        if np.all(values > 0):
            ax.plot(rows["speed [m/s]"], values, markersize=3, label=design, **design_style(design))
    ax.set_xlabel("speed [m/s]")
    ax.set_ylabel("energy drawn [kWh/100 km]")
    ax.set_yscale("log")
    fig.legend(*ax.get_legend_handles_labels(), loc="outside right upper", fontsize=6)
    fig.suptitle(title or f"Actuator energy on ISO 8608 class {road_class}")
    return fig
