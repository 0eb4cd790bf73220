"""One plotting style and the study's figures (in the manner of the paper's Figures 6-9).

Call :func:`use_style` once, in a notebook's first cell. The style is fixed (DejaVu Sans, which
ships with matplotlib; 100 dpi; fixed sizes) so figures are reproducible for the figure
regression tests (``matplotlib.testing.compare.compare_images``).
"""
from __future__ import annotations

import matplotlib

import matplotlib.pyplot as plt
import numpy as np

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
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "figure.constrained_layout.use": True,
    "axes.prop_cycle": matplotlib.cycler(color=["#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                                "#ff7f0e", "#8c564b"]),
    "path.simplify": False,
    "svg.hashsalt": "suspension-study",
}

PASSIVE = {"color": "#1f77b4", "linestyle": "-", "label": "passive"}
ACTIVE = {"color": "#d62728", "linestyle": "--", "label": "active"}
CORNER_LABELS = {"fl": "front left", "fr": "front right", "rl": "rear left", "rr": "rear right",
                 "qc": "quarter car"}


def use_style() -> None:
    """Apply the study's fixed matplotlib style."""
    matplotlib.rcParams.update(STYLE)


def _pair(ax, t, passive, active, labels):
    ax.plot(t, passive, **{**PASSIVE, "label": labels[0]})
    if active is not None:
        ax.plot(t, active, **{**ACTIVE, "label": labels[1]})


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
        ax.legend(loc="upper right")
    _finish(fig, axes, title)
    return fig


def full_car_figures(passive, active=None, labels=("passive", "active"), title=""):
    """Figure 8/9 layout as two figures: body motion and the four wheels.

    Returns (body, wheels): body has (a) road under each wheel, (c) pitch, (d) roll and
    (e) heave; wheels has, per corner, (b) suspension travel and (f) unsprung displacement.
    """
    t = passive["t"]
    body, axes = plt.subplots(2, 2, figsize=(8, 5.2), sharex=True)
    ax = axes[0, 0]
    for c in ("fl", "fr", "rl", "rr"):
        ax.plot(t, passive[f"zr_{c}"], label=CORNER_LABELS[c])
    ax.set_title("(a) road under each wheel")
    ax.set_ylabel("road height [m]")
    ax.legend(loc="upper right")
    for ax, (col, head, ylabel, scale) in zip(
            [axes[0, 1], axes[1, 0], axes[1, 1]],
            [("theta", "(c) pitch angle", "pitch [deg]", 180 / np.pi),
             ("phi", "(d) roll angle", "roll [deg]", 180 / np.pi),
             ("z", "(e) sprung mass (heave) displacement", "Z [m]", 1.0)]):
        _pair(ax, t, passive[col] * scale, None if active is None else active[col] * scale,
              labels)
        ax.set_title(head)
        ax.set_ylabel(ylabel)
        ax.legend(loc="upper right")
    _finish(body, axes, title)

    wheels, axes = plt.subplots(4, 2, figsize=(8, 8.5), sharex=True)
    for row, c in enumerate(("fl", "fr", "rl", "rr")):
        for ax, (col, head, ylabel) in zip(
                axes[row], [(f"travel_{c}", "(b) suspension travel", "travel [m]"),
                            (f"zu_{c}", "(f) unsprung mass displacement", "Zu [m]")]):
            _pair(ax, t, passive[col], None if active is None else active[col], labels)
            ax.set_title(f"{head}, {CORNER_LABELS[c]}")
            ax.set_ylabel(ylabel)
            ax.legend(loc="upper right")
    _finish(wheels, axes, title)
    return body, wheels


def convergence_figure(results: dict, title="GA convergence"):
    """Best and mean cost per generation, one line pair per GA run (log scale)."""
    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    for k, (name, res) in enumerate(results.items()):
        color = f"C{k}"
        gens = np.arange(res.best_per_generation.size)
        ax.semilogy(gens, res.best_per_generation, color=color, label=f"{name}: best")
        ax.semilogy(gens, res.mean_per_generation, color=color, linestyle=":",
                    label=f"{name}: mean")
    ax.set_xlabel("generation")
    ax.set_ylabel("cost J")
    ax.set_title(title)
    ax.legend(loc="upper right")
    return fig
