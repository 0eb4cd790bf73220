"""What a study notebook writes into its ``output_dir``: ``results.json`` and its figures.

Conventions (see README.md): a notebook writes its figures with :func:`save_figure` and its
results with :func:`write_results`; ``results.json`` holds at least
``{"notebook": name, "headline": {label: value, ...}}``, plus the run's metadata
(:func:`run_metadata`) under ``"run"``. The study runner reads it (:data:`RESULTS_FILE`) for the
index and the references.
"""

from __future__ import annotations

import base64
import datetime as _dt
import json
import math
import os
import platform
import sys
from collections.abc import Mapping
from html import escape
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy
from IPython.display import HTML

from suspension_helpers.ga import OPTIMISER_TIME

RESULTS_FILE = "results.json"
FIGURE_DPI = 150

# --------------------------------------------------------------------------
# results.json
# --------------------------------------------------------------------------
def to_jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays, tuples, paths ... into plain JSON types.

    Floats are kept as Python floats, which ``json`` writes with ``repr`` —
    the shortest text that reads back to the identical double.
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return float(value)
    if isinstance(value, Mapping):
        return {_json_key(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, (set, frozenset)):
        return [to_jsonable(v) for v in sorted(value)]
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, numpy.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, numpy.generic):  # np.float64, np.int32, np.bool_, ...
        return to_jsonable(value.item())
    if isinstance(value, (_dt.datetime, _dt.date)):
        return value.isoformat()
    # pandas Series/DataFrame and similar
    if hasattr(value, "to_dict") and callable(value.to_dict):
        return to_jsonable(value.to_dict())
    raise TypeError(f"cannot store {type(value).__name__} in results.json: {value!r}")


def _json_key(key: Any) -> str:
    key = to_jsonable(key)
    return key if isinstance(key, str) else json.dumps(key)


def run_metadata() -> dict[str, Any]:
    """Where and when a result was produced (stored under ``"run"``)."""
    meta: dict[str, Any] = {
        "timestamp": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "python": platform.python_version(),
    }
    meta["numpy"] = numpy.__version__
    for module in ("scipy", "pandas", "matplotlib"):
        if module in sys.modules:
            meta[module] = getattr(sys.modules[module], "__version__", None)
    # where this run's time went (make bench)
    meta["optimiser_seconds"] = round(OPTIMISER_TIME["seconds"], 3)
    meta["optimiser_designs"] = OPTIMISER_TIME["designs"]
    meta["optimiser_seconds_on_workers"] = round(OPTIMISER_TIME["seconds_on_workers"], 3)
    return meta


def ga_summary(objective, run, unstable: float = 1e12) -> dict[str, Any]:
    """What results.json records of one GA run: the optimum by variable name, its cost, the
    run's history (best, and median of the stable designs, per generation) and stop reason;
    after a local polish (``GAOptions.polish``) also the GA's own cost, the polish's gain
    (GA cost - polished cost) and evaluations."""
    stable = numpy.where(run.score_history < unstable, run.score_history, numpy.nan)
    summary = {
        "optimised": objective.as_dict(run.x),
        "cost": run.fun,
        "n_evaluations": run.n_evaluations,
        "stop_reason": run.stop_reason,
        "best_per_generation": run.best_per_generation,
        "median_of_stable_per_generation": numpy.nanmedian(stable, axis=1),
    }
    if run.polish_evaluations:            # (its seconds are no result: make quality times it)
        summary.update(ga_cost=run.ga_fun, polish_gain=run.ga_fun - run.fun,
                       polish_evaluations=run.polish_evaluations)
    return summary


def write_results(output_dir, notebook: str, results: Mapping[str, Any], runs=None,
                  inputs=None) -> Path:
    """Write ``output_dir/results.json`` for *notebook* and return its path.

    *results* must contain ``"headline"``: a mapping ``label -> value`` with
    the few numbers shown on the study's index page. Everything else in
    *results* is stored as well. ``runs`` (``{stage: (objective, GAResult)}``) adds
    ``"optimised"``, ``"cost"`` and ``"ga"`` per stage (see :func:`ga_summary`; a single
    stage is stored without the stage level); ``inputs`` (the notebook's
    ``NotebookInputs``) adds ``"parameters"``. ``"notebook"`` and ``"run"`` (versions and a
    UTC timestamp) are added here.
    """
    if "headline" not in results or not isinstance(results["headline"], Mapping):
        raise ValueError('results must contain "headline": {label: value, ...}')
    content: dict[str, Any] = {"notebook": notebook}
    if inputs is not None:
        content["parameters"] = inputs.values
    if runs:
        summaries = {stage: ga_summary(objective, run) for stage, (objective, run) in runs.items()}
        if len(summaries) == 1:
            (summary,) = summaries.values()
            content["optimised"], content["cost"] = summary.pop("optimised"), summary.pop("cost")
            content["ga"] = summary
        else:
            content["optimised"] = {k: v.pop("optimised") for k, v in summaries.items()}
            content["cost"] = {k: v.pop("cost") for k, v in summaries.items()}
            content["ga"] = summaries
    content.update({k: v for k, v in results.items() if k not in ("notebook", "run")})
    content = to_jsonable(content)
    content["run"] = run_metadata()
    _check_finite(content["headline"], "headline")
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / RESULTS_FILE
    text = json.dumps(content, indent=2, ensure_ascii=False) + "\n"
    path.write_text(text, encoding="utf-8")
    return path


def _check_finite(value: Any, where: str) -> None:
    """NaN/inf would make non-standard JSON; refuse them in the headline."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{where} is {value!r}; headline values must be finite")
    if isinstance(value, dict):
        for k, v in value.items():
            _check_finite(v, f"{where}[{k!r}]")
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _check_finite(v, f"{where}[{i}]")


# --------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------
def save_figure(fig, output_dir, name: str, alt: str = ""):
    """Save *fig* as ``output_dir/<name>.png`` (150 dpi) and return it for display with the
    alternative text ``alt``; the figure is closed, so it is shown once, as this image.

    Fixed dpi and no "Software" tag, so the same figure gives the same bytes
    with the pinned matplotlib (matplotlib writes no date into PNGs).
    """
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    stem = name[:-4] if name.lower().endswith(".png") else name
    if not stem or os.sep in stem or (os.altsep and os.altsep in stem):
        raise ValueError(f"figure name must be a plain file name, got {name!r}")
    path = out / f"{stem}.png"
    fig.savefig(path, dpi=FIGURE_DPI, format="png", metadata={"Software": None})
    width = int(round(fig.get_figwidth() * 100))       # shown at the size of 100 dpi
    plt.close(fig)
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return HTML(f'<img src="data:image/png;base64,{data}" alt="{escape(alt or stem)}" '
                f'width="{width}" style="max-width: 100%">')


# --------------------------------------------------------------------------
# stripping outputs
# --------------------------------------------------------------------------
