"""What the notebooks show a reader: readable tables, the run's parameters, and sentences
generated from the computed values (so that a re-run with other parameters never contradicts
its own numbers).

* :func:`readable`: a metrics table (``metrics.response_metrics``) with names, units and
  angles in degrees, the unit every table and figure of the study uses.
* :func:`parameters_table`: the run's parameters, those that differ from the study's defaults
  (their declarations, ``declarations.PARAMETERS``) marked, with units and meanings.
* :func:`worse_than_passive`, :func:`on_bounds`: findings as sentences.
* :func:`markdown`: sentences as Markdown output of a code cell.
"""
from __future__ import annotations

import json
import math
from html import escape
from pathlib import Path

import numpy as np
import pandas as pd
from IPython import get_ipython
from IPython.display import HTML, Markdown, display

from .declarations import PARAMETERS
from .models import MIN_DAMPING_RATIO, MIN_MODE_DECAY_RATE
from .parameters import DATA_DIR, published_designs
from .random_roads import OUTSIDE_MODEL_SHARE, TRAVEL_LIMIT

# metric column -> (label, unit, factor from SI); angles shown in degrees everywhere
_DEG = 180.0 / math.pi
METRICS = {
    "stable": ("stable", "", None),
    "rms_sprung_acc": ("RMS body acceleration", "m/s²", 1.0),
    "peak_sprung_acc": ("peak body acceleration", "m/s²", 1.0),
    "peak_jerk": ("peak body jerk", "m/s³", 1.0),
    "peak_sprung_disp": ("peak body displacement", "m", 1.0),
    "peak_sprung_vel": ("peak body velocity", "m/s", 1.0),
    "a_w": ("Wk-weighted RMS acceleration a_w", "m/s²", 1.0),
    "mtvv": ("MTVV (1 s running RMS, max)", "m/s²", 1.0),
    "vdv": ("VDV", "m/s^1.75", 1.0),
    "peak_travel": ("peak suspension travel", "m", 1.0),
    "peak_tyre_deflection": ("peak tyre deflection", "m", 1.0),
    "peak_unsprung_disp": ("peak wheel displacement", "m", 1.0),
    "peak_unsprung_vel": ("peak wheel velocity", "m/s", 1.0),
    "peak_unsprung_acc": ("peak wheel acceleration", "m/s²", 1.0),
    "rms_unsprung_acc": ("RMS wheel acceleration", "m/s²", 1.0),
    "peak_force": ("peak actuator force", "N", 1.0),
    "settling_time": ("settling time (body, from the start)", "s", 1.0),
    "peak_pitch": ("peak pitch", "deg", _DEG),
    "peak_roll": ("peak roll", "deg", _DEG),
    "peak_pitch_rate": ("peak pitch rate", "deg/s", _DEG),
    "peak_roll_rate": ("peak roll rate", "deg/s", _DEG),
    "peak_pitch_acc": ("peak pitch acceleration", "deg/s²", _DEG),
    "peak_roll_acc": ("peak roll acceleration", "deg/s²", _DEG),
    "rms_pitch_acc": ("RMS pitch acceleration", "deg/s²", _DEG),
    "rms_roll_acc": ("RMS roll acceleration", "deg/s²", _DEG),
    "settling_time_pitch": ("settling time (pitch, from the start)", "s", 1.0),
    "settling_time_roll": ("settling time (roll, from the start)", "s", 1.0),
    "settling_time_pitch_acc": ("settling time (pitch acceleration, from the start)", "s", 1.0),
    "energy_after_horizon": ("share of the a_w energy after the horizon", "", 1.0),
    "slowest_decay_rate": ("slowest decay rate of a mode", "1/s", 1.0),
    "smallest_damping_ratio": ("smallest damping ratio of a mode", "", 1.0),
    "near_boundary": ("near the stability boundary", "", None),
    "travel_to_limit": ("peak travel over its 0.127 m limit (worst corner)", "", 1.0),
    "tyre_rise_to_static": ("greatest wheel rise over the tyre's static deflection (above 1: off the ground)", "", 1.0),
    "force_to_limit": ("peak actuator force over the paper's limit (worst corner)", "", 1.0),
    "within_model": ("within the linear model (each of the three at most 1)", "", None),
}
CORNER_NAMES = {"fl": "front left", "fr": "front right", "rl": "rear left", "rr": "rear right"}
UNITS = {"ks": "N/m", "cs": "N s/m", "kp": "N/m", "ki": "N/(m s)", "kd": "N s/m"}


def metric_label(column: str) -> tuple[str, str, float | None]:
    """(readable name, unit, factor from SI) of a metrics column, corners spelled out."""
    if column in METRICS:
        return METRICS[column]
    base, corner = column.rsplit("_", 1)
    label, unit, factor = METRICS[base]
    return f"{label}, {CORNER_NAMES[corner]}", unit, factor


def readable(table):
    """A metrics table (designs as rows) as designs in columns and readable metric rows
    with their units, angles in degrees."""
    rows = {}
    for column in table.columns:
        label, unit, factor = metric_label(column)
        name = f"{label} [{unit}]" if unit else label
        rows[name] = table[column] if factor is None else table[column].astype(float) * factor
    return pd.DataFrame(rows).T


# ---------------------------------------------------------------------------------------------
# one formatter for every table a report shows

FLOOR = 1e-6          # magnitudes below this (and not zero) are shown as "< 1e-6"
DIGITS = 4            # significant figures


def cell_text(value, digits: int = DIGITS, floor: float = FLOOR) -> str:
    """A table cell as a reader should see it: "-" for a missing value (None, NaN), yes/no for
    a truth value, integers as integers, a number to ``digits`` significant figures without an
    exponent between 1e-4 and 1e7, "< 1e-6" (``floor``) for a magnitude below the floor, and
    text as it is."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        value = float(value)
        if math.isinf(value):
            return "∞" if value > 0 else "-∞"
        if value == 0:
            return "0"
        if abs(value) < floor:
            return f"< {_scientific(floor, 1)}" if value > 0 else f"> -{_scientific(floor, 1)}"
        if value == round(value) and abs(value) < 1e7:
            return str(int(round(value)))
        if 1e-4 <= abs(value) < 1e7:
            return np.format_float_positional(value, precision=digits, unique=False,
                                              fractional=False, trim="-")
        return _scientific(value, digits)
    return str(value)


def _scientific(value: float, digits: int) -> str:
    """1.235e-5, 1e-6, 1.000e12: the mantissa to ``digits`` figures, the exponent unpadded."""
    mantissa, exponent = f"{value:.{digits - 1}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def titled(frame, title: str, index: str | None = None):
    """``frame`` with the title its report table shows (and the header of its index column)."""
    frame = frame.copy()
    frame.attrs.update(title=title, index=index)
    return frame


def table_html(frame) -> str:
    """The study's one table formatter, registered for every DataFrame a notebook displays
    (:func:`use_tables`): a title (``frame.attrs["title"]``, :func:`titled`), one header row
    (the index becomes the first column, headed by ``attrs["index"]`` or the index's name), no
    pandas index or name rows, every cell by :func:`cell_text`, text left-aligned and numbers
    right-aligned. (pandas' own ``Styler`` could format the cells, but writes a CSS block keyed
    by a random id for every table and keeps the index rows: a plain table keeps the reports
    stable and readable.)"""
    flat = frame.copy()
    if flat.columns.nlevels > 1:
        flat.columns = [" · ".join(str(part) for part in column) for column in flat.columns]
    index_header = frame.attrs.get("index") or " · ".join(str(n) for n in flat.index.names if n) or ""
    # a row number is not shown: an unnamed integer index (a default one, or the rows a filter
    # kept of it) says nothing a reader needs
    show_index = not (flat.index.nlevels == 1 and flat.index.name is None
                      and pd.api.types.is_integer_dtype(flat.index))
    head = ([escape(index_header)] if show_index else []) + [escape(str(c)) for c in flat.columns]
    rows = []
    for key, row in zip(flat.index, flat.itertuples(index=False)):
        cells = []
        if show_index:
            label = " · ".join(map(str, key)) if isinstance(key, tuple) else str(key)
            cells.append(f'<td class="text">{escape(label)}</td>')
        for value in row:
            text = cell_text(value)
            numeric = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
            cells.append(f'<td class="{"number" if numeric else "text"}">{escape(text)}</td>')
        rows.append("<tr>" + "".join(cells) + "</tr>")
    title = frame.attrs.get("title")
    caption = f"<caption>{escape(title)}</caption>" if title else ""
    return ('<table class="study-table">' + caption + "<thead><tr>"
            + "".join(f"<th>{h}</th>" for h in head) + "</tr></thead><tbody>"
            + "".join(rows) + "</tbody></table>")


TABLE_STYLE = """<style>
table.study-table { border-collapse: collapse; margin: 0.5em 0 1em 0; font-size: 0.9em; }
table.study-table caption { caption-side: top; text-align: left; font-weight: bold; padding: 0.3em 0; }
table.study-table th { text-align: left; border-bottom: 1px solid #888; padding: 0.2em 0.6em; vertical-align: bottom; }
table.study-table td { padding: 0.15em 0.6em; border-bottom: 1px solid #e4e4e4; vertical-align: top; }
table.study-table td.number { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
table.study-table td.text { text-align: left; }
</style>"""


def use_tables() -> None:
    """Show every pandas DataFrame of this IPython session with :func:`table_html` (IPython's
    own display-formatter registry; no-op outside IPython)."""
    shell = get_ipython()
    if shell is None:
        return
    shell.display_formatter.formatters["text/html"].for_type(pd.DataFrame, table_html)
    display(HTML(TABLE_STYLE))


def parameters_table(inputs):
    """The run's parameters (``NotebookInputs.values``) beside the study's defaults; the
    column ``changed`` marks those this run set otherwise."""
    rows = {}
    for name, value in inputs.values.items():
        declared = PARAMETERS[name]
        rows[name] = {"value": _text(value, declared.none), "default": _text(declared.default, declared.none),
                      "unit": declared.unit, "changed": "yes" if value != declared.default else "no",
                      "meaning": declared.meaning}
    return titled(pd.DataFrame(rows).T, "This run's parameters against the study's defaults",
                  "parameter")


def _text(value, none: str = "") -> str:
    """A parameter's value in words; None says what the declaration gives it to mean
    (``Parameter.none``, up to its first colon)."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:g}"
    if value is None:
        return none.split(":")[0] or "none"
    if isinstance(value, dict) and not value:
        return "none"
    return str(value)


# columns for which a larger value is not worse (flags, and margins where larger is better)
NOT_WORSE_WHEN_LARGER = ("stable", "near_boundary", "slowest_decay_rate",
                         "smallest_damping_ratio", "energy_after_horizon",
                         # the model's range (metrics.outside_model): reported on its own
                         "travel_to_limit", "tyre_rise_to_static", "force_to_limit", "within_model")


def worse_than_passive(table, passive: str, active: str, tolerance: float = 0.01) -> list[str]:
    """Sentences naming every metric on which design ``active`` is worse (larger) than
    ``passive`` by more than ``tolerance``, with both values and the factor. A metrics table
    as from ``metrics.compare_designs`` (designs as rows)."""
    sentences = []
    for column in table.columns:
        if column in NOT_WORSE_WHEN_LARGER or column.startswith("peak_force"):
            continue                              # a passive car has no actuator
        p, a = float(table.loc[passive, column]), float(table.loc[active, column])
        if not (np.isfinite(p) and np.isfinite(a)) or p <= 0 or a <= p * (1 + tolerance):
            continue
        label, unit, factor = metric_label(column)
        factor = 1.0 if factor is None else factor
        sentences.append(f"{label}: {a * factor:.4g} {unit} against {p * factor:.4g} {unit} "
                         f"passive ({a / p:.2f} times)")
    if not sentences:
        return [f"{active} is no worse than {passive} on any reported metric."]
    return [f"{active} is worse than {passive} on {len(sentences)} reported "
            f"metric{'s' if len(sentences) > 1 else ''}: " + "; ".join(sentences) + "."]


def on_bounds(objective, x, label: str) -> list[str]:
    """Sentences naming the variables of design ``x`` that lie on a bound of the objective's
    search box (within 1e-6 of its width), and what that means for a PID."""
    lower, upper = objective.bounds()
    x = np.asarray(x, dtype=float)
    width = upper - lower
    low = [v for v, xi, lo, w in zip(objective.variables, x, lower, width)
           if abs(xi - lo) <= 1e-6 * w]
    high = [v for v, xi, hi, w in zip(objective.variables, x, upper, width)
            if abs(xi - hi) <= 1e-6 * w]
    if not low and not high:
        return [f"No variable of {label} lies on a bound of the search box."]
    values = objective.as_dict(x)
    parts = [f"{side} {', '.join(f'{v} = {values[v]:g}' for v in names)}"
             for side, names in (("at the lower bound", low), ("at the upper bound", high)) if names]
    n = len(low) + len(high)
    text = [f"{label[:1].upper() + label[1:]} has {n} variable{'s' if n > 1 else ''} on a bound "
            f"of the search box ({'; '.join(parts)}): the optimum lies at the edge of the box, "
            "so a wider box could lower the cost further, and the values there are the box's, "
            "not the car's."]
    gains = {v[:2]: v for v in low}
    if {"kp", "ki", "kd"} <= set(gains) and len(objective.variables) <= 5:
        text.append(f"With all three gains at their floor the PID of {label} does almost "
                    "nothing: the optimum is in effect a passive suspension.")
    elif "kp" in gains and "ki" in gains and not any(v[:2] == "kd" for v in low):
        text.append(f"With Kp and Ki at their floor the PID of {label} degenerates to a "
                    "damper between body and wheel (Kd alone).")
    if "kd" in gains and any(v[:2] == "kp" for v in high):
        text.append(f"With Kd at its floor and Kp at its ceiling the PID of {label} acts as an "
                    "added spring, which stiffens the closed loop's body mode.")
    return text


def markdown(sentences):
    """Sentences as a Markdown display object (one paragraph, or a bulleted list)."""
    sentences = [s for s in sentences if s]
    if len(sentences) == 1:
        return Markdown(sentences[0])
    return Markdown("\n".join(f"* {s}" for s in sentences))


STUDY_NOTEBOOKS = ("02_ga_lqr_quarter_car", "03_ga_cb_quarter_car", "05_ga_lqr_full_car",
                   "06_ga_cb_full_car")


def study_designs(designs_from: str, output_dir) -> dict:
    """The optimised designs of notebooks 02, 03, 05 and 06 (``results.json``'s
    ``"optimised"``, by notebook): from the committed references (``"references"``) or from
    the latest study run, the notebooks' folders beside ``output_dir`` (``"study"``)."""
    if designs_from not in ("references", "study"):
        raise ValueError(f"parameter 'designs_from' must be one of ('references', 'study'); "
                         f"got {designs_from!r}")
    found = {}
    for name in STUDY_NOTEBOOKS:
        path = (DATA_DIR / "reference" / f"{name}.json" if designs_from == "references"
                else Path(output_dir).parent / name / "results.json")
        if not path.is_file():
            raise ValueError(f"parameter 'designs_from' = {designs_from!r}: no results of "
                             f"{name} at {path.name} (run that notebook first)")
        found[name] = json.loads(path.read_text(encoding="utf-8"))["optimised"]
    return found


def named_designs(optimised: dict, model: str) -> dict:
    """Every design of the study for one model, by label: the passive car of Table 2, the
    paper's (Tables 3-5) and this study's optima (``study_designs``) under each variant."""
    paper = published_designs()["quarter_car" if model == "quarter" else "full_car"]
    lqr, cb = (("02_ga_lqr_quarter_car", "03_ga_cb_quarter_car") if model == "quarter"
               else ("05_ga_lqr_full_car", "06_ga_cb_full_car"))
    passive_stage, active_stage = (("1 passive (Ks, Cs)", "3 Ks, Cs and PID") if model == "quarter"
                                   else ("passive (Ksf, Ksr, Csf, Csr)", "springs, dampers and PID"))
    tables = "Tables 3, 5" if model == "quarter" else "Tables 4, 5"
    designs = {"passive (Table 2)": {},
               f"paper GA-LQR (Table {3 if model == 'quarter' else 4})": paper["ga_lqr"],
               f"paper GA-CB ({tables})": paper["ga_cb"]}
    for v in ("printed", "physical"):
        designs[f"GA-LQR {v}"] = optimised[lqr][f"GA-LQR {v}"]
    for v in ("printed", "physical"):
        designs[f"GA-CB passive {v}"] = optimised[cb][f"{v}: {passive_stage}"]
    for v in ("printed", "physical"):
        designs[f"GA-CB {v}"] = optimised[cb][f"{v}: {active_stage}"]
    return designs


def mode_table(table):
    """The closed loop's margins of every design of a metrics table (``metrics.compare_designs``):
    the slowest decay rate of a mode, the smallest damping ratio, the share of the a_w energy
    that comes after the horizon, and whether the design is near the stability boundary by the
    study's thresholds (``models.mode_margins``)."""
    return pd.DataFrame({
        "slowest decay rate [1/s]": table["slowest_decay_rate"].astype(float),
        "smallest damping ratio": table["smallest_damping_ratio"].astype(float),
        "a_w energy after the horizon [%]": 100 * table["energy_after_horizon"].astype(float),
        "near the stability boundary": np.where(table["near_boundary"], "yes", "no"),
    }, index=table.index)


def near_boundary(table, where: str = "") -> list[str]:
    """One sentence per design of a metrics table that is near the stability boundary (its
    numbers shown with the caveat), or one saying that none is; ``where`` (e.g. "On the full
    car,") opens each sentence."""
    opening = f"{where} " if where else ""
    flagged = [label for label in table.index if bool(table.loc[label, "near_boundary"])]
    if not flagged:
        every = f"{opening}every" if where else "Every"
        return [f"{every} design here has each mode damped (damping ratio at least "
                f"{MIN_DAMPING_RATIO:g}) and decaying (at least {MIN_MODE_DECAY_RATE:g} /s)."]
    sentences = []
    for label in flagged:
        row = table.loc[label]
        decay, zeta = float(row["slowest_decay_rate"]), float(row["smallest_damping_ratio"])
        sentences.append(
            f"{opening}{label} is near the stability boundary: its slowest mode decays at "
            f"{decay:.2g} /s (a time constant of {_duration(1 / decay)}) and its least damped mode "
            f"has a damping ratio of {zeta:.2g} (thresholds {MIN_MODE_DECAY_RATE:g} /s and "
            f"{MIN_DAMPING_RATIO:g}); {100 * float(row['energy_after_horizon']):.2g} % of its a_w "
            "energy comes after the horizon. Its numbers are shown with that caveat.")
    return sentences


def outside_model_on_the_bump(table, where: str = "") -> list[str]:
    """One sentence per design of a metrics table (``metrics.compare_designs``) that leaves the
    linear model's range on the bump (``metrics.outside_model``), with how far; none if every
    design stays within it. ``where`` (e.g. "On the full car,") opens each sentence."""
    opening = f"{where} " if where else ""
    sentences = []
    for label in table.index:
        row = table.loc[label]
        if not bool(row["stable"]) or bool(row["within_model"]):
            continue
        reasons = []
        if row["travel_to_limit"] > 1:
            reasons.append(f"its peak travel is {row['travel_to_limit']:.3g} times the 0.127 m "
                           "limit (the bump stops)")
        if row["tyre_rise_to_static"] > 1:
            reasons.append(f"its wheel rises {row['tyre_rise_to_static']:.3g} times the tyre's "
                           "static deflection above the road (a real tyre leaves it)")
        if row["force_to_limit"] > 1:
            reasons.append(f"its peak actuator force is {row['force_to_limit']:.3g} times the "
                           "paper's limit")
        sentences.append(f"{opening}{label} leaves the linear model's range on the bump: "
                         f"{'; '.join(reasons)}. Its numbers are shown with that caveat.")
    return sentences


def outside_model(table, where: str) -> list[str]:
    """One sentence on the rows of a random-road table (notebook 08: one row per design, class
    and speed) whose design leaves the linear model's range there
    (``ride_response.RideResponse.within_model``), or none if every row stays within it."""
    stable = table[np.isfinite(table["RMS travel [m]"].astype(float))]   # unstable: no numbers
    outside = stable[~stable["within the linear model"].astype(bool)]
    if outside.empty:
        return []
    designs = list(dict.fromkeys(outside["design"]))
    worst = outside.loc[outside["RMS travel [m]"].astype(float).idxmax()]
    return [f"{where}: {len(outside)} of {len(stable)} results leave the linear model's range "
            f"(travel beyond the {TRAVEL_LIMIT:g} m limit, where the bump stops are, or the tyre "
            f"off the ground, more than {100 * OUTSIDE_MODEL_SHARE:g} % of the time), for "
            f"{', '.join(designs)}; the worst, {worst['design']} on class {worst['road class']} at "
            f"{float(worst['speed [m/s]']):g} m/s, has {float(worst['RMS travel [m]']):.3g} m of RMS "
            "travel. Their numbers are shown, but a real car there would hit its bump stops or "
            "leave the ground, which the linear model cannot."]


def _duration(seconds: float) -> str:
    """A time constant in s, min or h."""
    if seconds < 120:
        return f"{seconds:.3g} s"
    if seconds < 7200:
        return f"{seconds / 60:.3g} min"
    return f"{seconds / 3600:.3g} h"


def ga_runs_table(runs: dict, designs: dict | None = None):
    """One row per GA run (``runs``: label -> ``ga.GAResult``, a (variant, stage) label written
    "variant: stage"): the optimum's variables (``designs``: label -> {variable: value}, if
    given), the GA's cost J, the cost after the local polish (MATLAB's HybridFcn; the physical
    variant's runs), the polish's gain and why the GA stopped."""
    def name(label):
        return ": ".join(label) if isinstance(label, tuple) else str(label)

    rows = {name(label): {**((designs or {}).get(label, {})), "J of the GA": run.ga_fun,
                          "J after the local polish": run.fun,
                          "gain of the polish": run.ga_fun - run.fun, "stop": run.stop_reason}
            for label, run in runs.items()}
    return titled(pd.DataFrame(rows).T, "Each GA run: its optimum, the GA's cost J, the cost after "
                  "the local polish (the physical variant; MATLAB's HybridFcn) and why the GA "
                  "stopped", "run")
