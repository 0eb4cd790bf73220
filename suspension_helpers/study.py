"""Run the study: execute the numbered notebooks and collect their reports.

    python -m suspension_helpers.study [-n NOTEBOOK ...] [-p NAME VALUE ...]
        [-f params.yaml] [-o OUTPUT_DIR] [-j N] [--update-references] [--no-html] [-q]

Each ``notebooks/NN_name.ipynb`` is executed with papermill into
``<name>.ipynb`` and rendered to ``<name>.html`` (full) and
``<name>_review.html`` (no code cells). Both reports open offline (the
require.js and MathJax tags nbconvert loads from a CDN are removed) and start
with a link back to ``../index.html`` and a line naming the notebook, its
status and its finish time. ``OUTPUT_DIR/index.html`` links them all with
each notebook's status, finish time, run time, headline results, headline
finding (the first of results.json's ``"findings"``) and how many of the
paper's claims it reproduced (results.json's ``"claims"``: "2 of 3 reproduced
(1 partly)"). A failing notebook is reported and the others still run; the
exit status is non-zero if any failed. ``--list`` shows the selected
notebooks' parameters with default, type and allowed values.

``-j N`` runs up to N notebooks at a time (default: the number of cores), each
in one of N single-thread dask worker processes (a ``distributed.LocalCluster``,
see :mod:`suspension_helpers.engine`), whose notebook kernels are their own
processes; ``-j 1``, or a single notebook, runs them one after the other in this
process, without dask. The outputs are the same either way: the same folders
and reports, the summary table in notebook order, the same study_runs.json and
index.html. A notebook given ``designs_from="study"`` (07) reads the others'
results, so it starts only when every other selected notebook has finished.

A notebook's folder always holds exactly one run, its last. The notebook runs
in a fresh temporary folder ``OUTPUT_DIR/.<name>.running-XXXXXXXX/``
(``output_dir`` is that folder's absolute path, so its figures and
results.json land there); when it has finished, ok or failed, that folder
replaces ``OUTPUT_DIR/<name>/`` and the previous run's folder is deleted. A
failed run replaces the folder too (its partial notebook, figures and the
HTML with the traceback), rather than being put beside the last good results:
``index.html`` and ``study_runs.json`` describe the last run of each notebook,
and that is what its folder holds. Before the reports are rendered, mentions
of the temporary folder in the executed notebook (the injected ``output_dir``,
papermill's metadata, paths a cell printed) are rewritten to the final
folder, which is where those files are once the notebook has finished.

Faults. Before anything runs, and with exit status 2 and one ``error:`` line:
an unknown notebook or parameter (with the closest known name: "did you mean
'road_speed'?"), a value of the wrong type for its notebook (checked against
the default's literal type in the parameters cell, see
:func:`check_parameter`) or that the notebook's check cell would refuse
(:func:`check_inputs`), a ``-f`` file that is missing, not YAML or
not a mapping, a ``NN_name.ipynb`` that is not a readable notebook (other
files in the notebook folder are ignored), and an ``OUTPUT_DIR`` that is a
file or cannot be written. If ``OUTPUT_DIR/<name>`` is a file, that notebook
fails without running (the file is left alone) and the others run (exit
status 1). Ctrl-C stops the study: ``study_runs.json`` and ``index.html``
are written for the notebooks that finished and the interrupted one (failed,
error "interrupted", its partial notebook in its folder), then the exit
status is 130. With ``-j N`` every running notebook is interrupted so (the
workers ignore SIGINT; the runner asks each to stop its notebook, see
:class:`suspension_helpers.engine._Stop`), and the notebooks that had not started are not run.

Parameter values (``-p`` and the YAML file) are YAML scalars: ``-p seed 7`` is
an int, ``-p alpha 1e4`` a float, ``-p method lqr`` a string. A YAML file
holds overrides for all notebooks, plus optional sections keyed by notebook
name::

    seed: 7
    03_ga_cb_quarter_car:
      population_size: 50

Precedence: file (all notebooks) < file (notebook section) < ``-p``.
A parameter is passed only to the notebooks whose ``parameters`` cell
defines it; one that no selected notebook defines is an error. The value that
reaches a notebook must have its default's type: an int where the default is
an int (a bool is none), an int or a float where it is a float, a mapping or a
list where it is one; a parameter with a fixed set of values (the objectives'
``CHOICES``, ``rear_spring``) must take one of them, or None if its default
is None; a None default without such a set takes anything.
"""

from __future__ import annotations

import argparse
import contextlib
import ast
import difflib
import filecmp
import json
import logging
import os
import re
import secrets
import shutil
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from suspension_helpers.declarations import PARAMETERS
from suspension_helpers.engine import INTERRUPTED, MALLOC_ENVIRONMENT, STOP, default_jobs, one_line
from suspension_helpers.inputs import check_parameters
from suspension_helpers.notebook_tools import RESULTS_FILE, assignments, parameters_cells
from suspension_helpers.study_pages import (mark_unfinished, read_manifest, render_html, utc_now,
                                            write_index)

NOTEBOOK_PATTERN = re.compile(r"^(?P<number>\d+)_(?P<rest>.+)\.ipynb$")
SECTION_PATTERN = re.compile(r"^\d+_")
KERNEL_NAME = "python3"
# The kernel must draw inline (PNG outputs embedded in the notebook and the
# HTML). `make` exports MPLBACKEND=Agg for headless scripts and tests; the
# kernel would inherit it and then show no figures, so the kernel gets the
# (equally headless) inline backend instead.
KERNEL_MPLBACKEND = "module://matplotlib_inline.backend_inline"


def _find_repo_root() -> Path:
    here = Path(__file__).resolve().parents[1]
    if (here / "notebooks").is_dir() or (here / "pyproject.toml").is_file():
        return here
    return Path.cwd()  # pragma: no cover - non-editable install


REPO_ROOT = _find_repo_root()


class StudyError(Exception):
    """Bad selection or parameters: nothing was run."""


@dataclass
class Notebook:
    name: str  # file name without .ipynb, e.g. "03_ga_cb_quarter_car"
    number: str  # "03"
    path: Path
    parameters: list[str]
    # name -> the literal of its parameters cell (a NotALiteral if it is none)
    defaults: dict[str, Any] = field(default_factory=dict)
    # the car its check cell builds, notebook_inputs(globals(), "quarter"): "quarter" or
    # "full" (None: it has no such cell)
    model: str | None = None


@dataclass
class NotebookRun:
    name: str
    status: str  # "ok" or "failed"
    seconds: float
    error: str | None = None  # "ValueError: x must be positive"
    cell: str | None = None  # where it failed: 'In [3]: raise ValueError(...)'
    parameters: dict[str, Any] = field(default_factory=dict)  # overrides passed (not output_dir)
    headline: dict[str, Any] | None = None
    # Files of this run (its folder holds nothing else): output_dir, and those
    # that exist of notebook, html, review_html, results and figures (PNGs).
    paths: dict[str, Any] = field(default_factory=dict)
    finished: str | None = None  # UTC ISO time at which this notebook finished

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def interrupted(self) -> bool:
        """Stopped by Ctrl-C (KeyboardInterrupt) in the runner."""
        return self.error == INTERRUPTED


# --------------------------------------------------------------------------
# notebooks and parameters
# --------------------------------------------------------------------------
def discover_notebooks(notebook_dir: Path | str | None = None) -> list[Notebook]:
    """The numbered notebooks ``NN_name.ipynb`` in *notebook_dir*, sorted.

    Other files are ignored. A numbered notebook that cannot be read as a
    notebook raises StudyError, with a one-line message naming it.
    """
    folder = Path(notebook_dir) if notebook_dir is not None else REPO_ROOT / "notebooks"
    found = []
    for path in sorted(folder.glob("*.ipynb")):
        match = NOTEBOOK_PATTERN.match(path.name)
        if match:
            defaults, model = _read_notebook(path)
            found.append(Notebook(path.stem, match["number"], path.resolve(), list(defaults), defaults,
                                  model))
    return found


class NotALiteral:
    """The default of a parameter whose value in the parameters cell is no literal."""

    def __init__(self, source: str):
        self.source = source

    def __repr__(self) -> str:
        return self.source


def _read_notebook(path: Path) -> tuple[dict[str, Any], str | None]:
    """``({name: default}, model)``: notebook *path*'s parameters cell, in order (a value that
    is no literal kept as a :class:`NotALiteral`), and the car its check cell builds
    (:func:`_checked_model`); StudyError if it is no notebook."""
    import nbformat

    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyError(f"cannot read notebook {path}: {one_line(exc)}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise StudyError(f"{path} is not a notebook: not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise StudyError(f"{path} is not a notebook: its JSON is a {type(data).__name__}, not an object")
    try:
        nb = nbformat.reads(text, as_version=4)
        nbformat.validate(nb)
    except Exception as exc:  # noqa: BLE001 - nbformat raises many kinds (ValidationError, TypeError, ...)
        raise StudyError(f"{path} is not a valid notebook: {one_line(exc)}") from None
    defaults: dict[str, Any] = {}
    try:
        for cell in parameters_cells(nb):
            for name, node in assignments(cell.source):
                defaults[name] = _literal(node)
    except SyntaxError as exc:
        raise StudyError(
            f"{path}: its parameters cell is not valid Python (line {exc.lineno}: {exc.msg})"
        ) from None
    return defaults, _checked_model(nb)


def _checked_model(nb) -> str | None:
    """The model of the notebook's check cell, ``P = notebook_inputs(globals(), "full")``
    (the notebook convention): "quarter" or "full", or None if no code cell makes that call
    with a literal model."""
    for cell in nb.cells:
        if cell.cell_type != "code" or "notebook_inputs" not in cell.source:
            continue
        try:
            tree = ast.parse(cell.source)
        except SyntaxError:
            continue
        for node in ast.walk(tree):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id == "notebook_inputs" and len(node.args) == 2
                    and isinstance(node.args[1], ast.Constant)
                    and node.args[1].value in ("quarter", "full")):
                return node.args[1].value
    return None


def _literal(node: ast.expr | None) -> Any:
    if node is None:  # a = b, c = ...: no value of its own
        return NotALiteral("?")
    try:
        return ast.literal_eval(node)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        return NotALiteral(ast.unparse(node))


def did_you_mean(word: str, candidates: Sequence[str]) -> str | None:
    """The candidate closest to *word* (difflib), or None if none is close."""
    close = difflib.get_close_matches(word, list(candidates), n=1)
    return close[0] if close else None


def _closest_notebook(key: str, available: Sequence[Notebook]) -> str | None:
    """The notebook name closest to *key*: by whole name, else by the name without its number
    (so ``ga_cb_quater_car`` finds ``03_ga_cb_quarter_car``)."""
    names = [nb.name for nb in available]
    match = did_you_mean(key, names)
    if match is None:
        rests = {SECTION_PATTERN.sub("", nb.name, count=1): nb.name for nb in available}
        rest = did_you_mean(SECTION_PATTERN.sub("", key, count=1), list(rests))
        match = rests[rest] if rest is not None else None
    return match


def _unknown_notebook(problem: str, key: str, available: Sequence[Notebook]) -> str:
    """*problem* (about the name *key*), the closest notebook name and the available ones:
    ``unknown notebook '03_ga_cb'; did you mean '03_ga_cb_quarter_car'? (available: ...)``."""
    match = _closest_notebook(key, available)
    hint = f"; did you mean {match!r}?" if match else ""
    listing = ", ".join(nb.name for nb in available) or "none"
    return f"{problem}{hint} (available: {listing})"


def select_notebooks(available: Sequence[Notebook], selectors: Sequence[str] | None) -> list[Notebook]:
    """Notebooks chosen by number ("01", "1") or name (with or without .ipynb).

    An unknown selector is a StudyError (one line) that suggests the closest name and lists
    the available ones.
    """
    if not selectors:
        return list(available)
    chosen: list[Notebook] = []
    unknown: list[str] = []
    for selector in selectors:
        key = Path(str(selector)).name.removesuffix(".ipynb")
        matches = [
            nb
            for nb in available
            if key == nb.name or key == nb.number or (key.isdigit() and int(key) == int(nb.number))
        ]
        if not matches:
            unknown.append(_unknown_notebook(f"unknown notebook {key!r}", key, available))
        for nb in matches:
            if nb not in chosen:
                chosen.append(nb)
    if unknown:
        raise StudyError("; ".join(unknown))
    return sorted(chosen, key=lambda nb: nb.name)


# --------------------------------------------------------------------------
# what each parameter accepts
# --------------------------------------------------------------------------
# what --list adds to a parameter's fixed set of values
_CHOICE_NOTES = {"rear_spring": "in N/m, also given as the numbers 3800 or 38000",
                 "road": "the bump, or an ISO 8608 class", "road_class": "ISO 8608",
                 "random_class": "ISO 8608"}


def _allowed_values(name: str) -> tuple[tuple, str] | None:
    """``(allowed values, note)`` of a parameter whose values are a fixed set (its declaration,
    ``declarations.PARAMETERS``), else None."""
    declared = PARAMETERS.get(name)
    if declared is None or declared.kind != "choice":
        return None
    notes = [_CHOICE_NOTES[name]] if name in _CHOICE_NOTES else []
    if declared.none:
        notes.append(f"None: {declared.none}")
    return declared.choices, "; ".join(notes)


def _normalised_choice(name: str, value: Any) -> tuple[bool, Any]:
    """(value is allowed, the value to pass) for a parameter with a fixed set."""
    try:
        return True, PARAMETERS[name].check(value)
    except ValueError:
        return False, value


def _value_range(name: str) -> str | None:
    """``[low, high] unit`` of a numeric parameter, from its declaration."""
    declared = PARAMETERS.get(name)
    if declared is None or declared.kind != "float" or declared.owner is None:
        return None
    return f"[{declared.low:g}, {declared.high:g}] {declared.unit}"


def _type_name(value: Any) -> str:
    return "None" if value is None else type(value).__name__


def _fits_type(default: Any, value: Any) -> bool:
    """Whether *value* has the type of the literal *default* (int is fine for a float; a
    bool is no number; a None default takes anything)."""
    if default is None or isinstance(default, NotALiteral):
        return True
    if isinstance(default, bool) or isinstance(value, bool):
        return isinstance(default, bool) and isinstance(value, bool)
    if isinstance(default, float):
        return isinstance(value, (int, float))
    if isinstance(default, (list, tuple)):
        return isinstance(value, (list, tuple))
    return isinstance(value, type(default))


_EXPECTED = {bool: "a bool (true or false)", int: "an int", float: "a number (int or float)",
             str: "a string", dict: "a mapping (dict)", list: "a list", tuple: "a list"}


def _expected(name: str, default: Any) -> str:
    """What parameter *name* with literal *default* accepts, for an error message."""
    choices = _allowed_values(name)
    if choices is not None:
        listed = ", ".join(repr(c) for c in choices[0])
        return f"one of {listed}" + (" or None" if default is None or PARAMETERS[name].none else "")
    return _EXPECTED.get(type(default), f"a {_type_name(default)}")


def check_parameter(notebook: Notebook, name: str, value: Any) -> tuple[Any, str | None]:
    """``(value to pass, problem)`` for overriding *name* of *notebook* with *value*.

    The value must have the type of the default in the parameters cell (see
    :func:`_fits_type`) and, for a parameter with a fixed set of values, be one of them
    (None too if the default is None). *problem* is None if it is fine.
    """
    default = notebook.defaults.get(name)
    choices = _allowed_values(name)
    if choices is not None and not isinstance(default, NotALiteral):
        if value is None and (default is None or PARAMETERS[name].none):
            return value, None
        ok, value = _normalised_choice(name, value)
        if ok:
            return value, None
    elif _fits_type(default, value):
        declared = PARAMETERS.get(name)
        if declared is None or isinstance(default, NotALiteral):
            return value, None
        try:                       # the declared range too, before any kernel starts
            declared.check(value)
            return value, None
        except ValueError as exc:
            if declared.kind == "mapping":   # a mapping's entries, in their own words
                return value, str(exc).removeprefix(f"parameter {name!r} ")
            return value, f"must be {declared.allowed()} (its default is {default!r})"
    return value, f"must be {_expected(name, default)} (its default is {default!r})"


def describe_parameter(name: str, default: Any) -> str:
    """``seed = 2024  (int)``: a parameter's default, type and allowed values, for --list."""
    if isinstance(default, NotALiteral):
        return f"{name} = {default!r}  (not a literal: not checked)"
    details = [_type_name(default)]
    notes = []
    choices = _allowed_values(name)
    if choices is not None:
        allowed, note = choices
        text = "one of " + ", ".join(repr(c) for c in allowed)
        if default is None:
            details = [f"None or {text}"]
        else:
            details.append(text)
        if note:
            notes.append(note)
    value_range = _value_range(name)
    if value_range:
        details.append(f"in {value_range}")
    if name == "vehicle":
        notes.append("Table 2 overrides by name, each within parameters.RANGES")
    if name == "output_dir":
        notes.append("set by the runner: use -o")
    return f"{name} = {default!r}  ({'; '.join([', '.join(details), *notes])})"


def list_notebooks(selected: Sequence[Notebook]) -> str:
    """The ``--list`` text: each notebook and its parameters (default, type, allowed values),
    each with its declared meaning and what it takes on the next line."""
    lines = []
    for nb in selected:
        lines.append(nb.name)
        for k, v in nb.defaults.items():
            lines.append(f"    {describe_parameter(k, v)}")
            if k in PARAMETERS:
                lines.append(f"        {PARAMETERS[k].meaning}; {PARAMETERS[k].allowed()}")
        if not nb.defaults:
            lines.append("    (no parameters)")
    return "\n".join(lines)


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads 1e4 / 2E-3 as floats (PyYAML needs a dot)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def parse_value(text: str) -> Any:
    """A ``-p`` value as a YAML scalar: "7" -> 7, "1e4" -> 10000.0, "lqr" -> "lqr"."""
    return yaml.load(text, Loader=_Loader) if text.strip() else text


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """One line for a YAML error: what is wrong and where (PyYAML's own text spans lines)."""
    problem = getattr(exc, "problem", None) or str(exc)
    mark = getattr(exc, "problem_mark", None)
    where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
    return " ".join(f"{problem}{where}".split())


def read_yaml_file(path: Path | str, label: str, error: type[Exception] = StudyError) -> Any:
    """The YAML document in *path* (``1e4`` is a float); *error* ("``label`` path: ...") if
    the file is missing, unreadable or not YAML."""
    try:
        with open(path, encoding="utf-8") as handle:
            return yaml.load(handle, Loader=_Loader)
    except FileNotFoundError:
        raise error(f"{label} {path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{label} {path}: cannot read it: {one_line(exc)}") from None
    except yaml.YAMLError as exc:
        raise error(f"{label} {path}: not valid YAML: {_yaml_problem(exc)}") from None


def load_parameter_file(path: Path | str) -> dict[str, Any]:
    """The mapping in a ``-f`` YAML file; StudyError naming the file if it cannot be used."""
    data = read_yaml_file(path, "parameters file")
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise StudyError(
            f"parameters file {path}: expected a mapping of parameter: value, got a {type(data).__name__}"
        )
    return data


def resolve_parameters(
    selected: Sequence[Notebook],
    available: Sequence[Notebook],
    overrides: Mapping[str, Any] | Sequence[Mapping[str, Any]] | None,
) -> dict[str, dict[str, Any]]:
    """Per selected notebook, the overrides it accepts; raise StudyError on any problem.

    *overrides* is one mapping or a list of mappings applied in order (later
    wins). In each, a key that names a notebook holds that notebook's own
    overrides (which beat the same mapping's global ones). Each value that
    reaches a notebook must fit its parameter (:func:`check_parameter`). The
    StudyError is one line: its problems joined by "; ", an unknown name with
    the closest known one.
    """
    if overrides is None:
        layers: list[Mapping[str, Any]] = []
    elif isinstance(overrides, Mapping):
        layers = [overrides]
    else:
        layers = list(overrides)
    by_name = {nb.name: nb for nb in available}
    errors: list[str] = []
    globals_seen: dict[str, None] = {}
    resolved: dict[str, dict[str, Any]] = {nb.name: {} for nb in selected}

    for layer in layers:
        global_values = {}
        sections = {}
        for key, value in layer.items():
            key = str(key)
            if key in by_name:
                if not isinstance(value, Mapping):
                    errors.append(f"section {key!r} must be a mapping of parameter: value")
                    continue
                sections[key] = value
            elif SECTION_PATTERN.match(key):
                errors.append(_unknown_notebook(f"section {key!r} names no notebook", key, available))
            else:
                global_values[key] = value
                globals_seen[key] = None
        for name, section in sections.items():
            for param in section:
                param = str(param)
                if param == "output_dir":
                    errors.append(f"{name}: output_dir is set by the runner; use -o/--output-dir")
                elif param not in by_name[name].parameters:
                    own = [p for p in by_name[name].parameters if p != "output_dir"]
                    match = did_you_mean(param, own)
                    hint = (f"; did you mean {match!r}?" if match
                            else f" (its parameters: {', '.join(own) or 'none'})")
                    errors.append(f"{name} has no parameter {param!r}{hint}")
        for nb in selected:
            for param, value in global_values.items():
                if param in nb.parameters and param != "output_dir":
                    resolved[nb.name][param] = value
            for param, value in sections.get(nb.name, {}).items():
                if param in nb.parameters and param != "output_dir":
                    resolved[nb.name][param] = value

    for param in globals_seen:
        if param == "output_dir":
            errors.append("output_dir is set by the runner; use -o/--output-dir")
        elif not any(param in nb.parameters for nb in selected):
            errors.append(_unknown_parameter(param, selected, available))

    # the values that reach each notebook (after precedence) against its parameters cell
    wrong: dict[tuple[str, str, str], list[str]] = {}
    for nb in selected:
        for param, value in resolved[nb.name].items():
            value, problem = check_parameter(nb, param, value)
            if problem is None:
                resolved[nb.name][param] = value
            else:
                shown = f"{value!r} ({_type_name(value)})"
                wrong.setdefault((param, problem, shown), []).append(nb.name)
    for (param, problem, shown), names in wrong.items():
        errors.append(f"{', '.join(names)}: parameter {param!r} {problem}; got {shown}")
    # then what the notebook's check cell judges together (the horizon against the road, the
    # vehicle's overrides, the random road's length at its speed, ...), before any kernel too
    failed = {name for names in wrong.values() for name in names}
    together: dict[str, list[str]] = {}
    for nb in selected:
        problem = None if nb.name in failed else check_inputs(nb, resolved[nb.name])
        if problem:
            together.setdefault(problem, []).append(nb.name)
    for problem, names in together.items():
        errors.append(f"{', '.join(names)}: {problem}")
    if errors:
        raise StudyError("; ".join(errors))
    return resolved


def check_inputs(notebook: Notebook, overrides: Mapping[str, Any]) -> str | None:
    """What the notebook's check cell would stop at with these *overrides*: the message of
    :func:`inputs.check_parameters` on its declared parameters (its defaults, with the
    overrides) for the car the cell names, or None if they pass or it has no such cell."""
    if notebook.model is None:
        return None
    values = {name: value for name, value in {**notebook.defaults, **overrides}.items()
              if name in PARAMETERS and not isinstance(value, NotALiteral)}
    try:
        check_parameters(values, notebook.model)
    except (ValueError, TypeError) as exc:
        return one_line(exc)
    return None


def _unknown_parameter(param: str, selected: Sequence[Notebook], available: Sequence[Notebook]) -> str:
    """The error for a global override no selected notebook defines, with a hint."""
    text = f"no selected notebook has a parameter {param!r}"
    elsewhere = [nb.name for nb in available if param in nb.parameters and nb not in selected]
    if elsewhere:
        return f"{text} (it is a parameter of {', '.join(elsewhere)}; select with -n)"
    known = list(dict.fromkeys(p for nb in selected for p in nb.parameters if p != "output_dir"))
    match = did_you_mean(param, known)
    if match:
        return f"{text}; did you mean {match!r}?"
    return f"{text} (their parameters: {', '.join(known) or 'none'})"


# --------------------------------------------------------------------------
# execution and reports
# --------------------------------------------------------------------------
@contextlib.contextmanager
def environment_variables(values: Mapping[str, str | None]):
    """Set (or, for None, unset) these variables of ``os.environ`` for the block; a worker
    runs one task at a time, so nothing else sees them."""
    saved = {name: os.environ.get(name) for name in values}
    try:
        _set_environment(values)
        yield
    finally:
        _set_environment(saved)


def _set_environment(values: Mapping[str, str | None]) -> None:
    for name, value in values.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value


def _kernel_environment():
    """The kernels' matplotlib backend and malloc setting (``engine.MALLOC_ENVIRONMENT``,
    unless this process has its own), for the block that starts them."""
    malloc = {name: os.environ.get(name, value) for name, value in MALLOC_ENVIRONMENT.items()}
    return environment_variables({"MPLBACKEND": KERNEL_MPLBACKEND, **malloc})


def _kernel_python_warning() -> str | None:
    """A message if the ``python3`` kernel would not run this interpreter."""
    try:
        from jupyter_client.kernelspec import KernelSpecManager

        argv = KernelSpecManager().get_kernel_spec(KERNEL_NAME).argv
    except Exception as exc:  # noqa: BLE001 - reported, then papermill reports properly
        return f"cannot find the {KERNEL_NAME!r} kernel: {exc}"
    if not argv:
        return f"the {KERNEL_NAME!r} kernel spec has an empty argv"
    exe = argv[0]
    # jupyter_client replaces a bare "python"/"python3"/"python3.X" by sys.executable.
    if exe in {"python", f"python{sys.version_info[0]}", "python{}.{}".format(*sys.version_info[:2])}:
        return None
    if os.path.realpath(shutil.which(exe) or exe) != os.path.realpath(sys.executable):
        return (
            f"warning: the {KERNEL_NAME!r} kernel runs {exe}, not this environment's "
            f"{sys.executable}; notebooks may see other package versions"
        )
    return None


def _engine_options(connection_dir: Path | None = None) -> dict[str, Any]:
    """Extra options for papermill's nbclient engine; the kernel's connection file is written
    in *connection_dir* (the run's folder) rather than jupyter_client's /tmp/tmpXXXX.json, so
    that a killed run leaves it where the next run removes it (:func:`remove_leftovers`).

    The kernel and the runner talk over local TCP; with CurveZMQ available the
    kernel manager provisions keys ("auto"), which encrypts that channel and
    avoids ipykernel's "running over TCP without encryption" warning on every
    notebook. The kernel manager class is the one of :func:`_kernel_manager_class`.
    """
    import zmq
    from traitlets.config import Config

    options: dict[str, Any] = {"kernel_manager_class": _kernel_manager_class(connection_dir)}
    if zmq.has("curve"):
        options["config"] = Config({"KernelManager": {"transport_encryption": "auto"}})
    return options


def _kernel_manager_class(connection_dir: Path | None = None) -> type:
    """nbclient's kernel manager, except that Ctrl-C kills the kernel at once and no
    shutdown interrupts the kernel first.

    On Ctrl-C the KeyboardInterrupt reaches nbclient while a cell runs, and
    nbclient shuts the kernel down in a ``finally``. The usual graceful
    shutdown (interrupt, then a shutdown request) races with the interrupted
    cell's reply, and ipykernel prints a traceback for it. So a shutdown that
    happens while a KeyboardInterrupt unwinds kills the kernel instead; every
    other shutdown stays graceful (the kernel runs its exit handlers).

    jupyter_client sends SIGINT to every kernel it shuts down, to break it out of
    running code. Here a kernel is shut down only once its notebook has stopped
    (finished, failed or killed), so that signal can only land in the handler that
    is still finishing the last reply, and ipykernel then logs "KeyboardInterrupt
    caught in kernel." on the runner's terminal. A shutdown sends no interrupt; a
    kernel that does not answer the shutdown request is still killed after
    jupyter_client's wait.
    """
    from jupyter_client.manager import AsyncKernelManager

    class KernelManager(AsyncKernelManager):
        def write_connection_file(self, **kwargs: Any) -> None:
            if connection_dir is not None and not self.connection_file:
                self.connection_file = str(Path(connection_dir) / f"kernel-{secrets.token_hex(4)}.json")
            super().write_connection_file(**kwargs)

        async def shutdown_kernel(self, now: bool = False, restart: bool = False) -> None:
            interrupted = isinstance(sys.exc_info()[1], KeyboardInterrupt)
            await super().shutdown_kernel(now=now or interrupted, restart=restart)

        async def _async_interrupt_kernel(self) -> None:
            if not self.shutting_down:
                await super()._async_interrupt_kernel()

    return KernelManager


def _describe_cell(exc) -> str:
    source = (exc.source or "").strip().splitlines()
    first = source[0] if source else ""
    if len(first) > 80:
        first = first[:77] + "..."
    return f"In [{exc.exec_count}]: {first}" if first else f"In [{exc.exec_count}]"


def _fail(run: NotebookRun, error: str) -> None:
    """Mark *run* failed, keeping an earlier error first."""
    run.status = "failed"
    run.error = f"{run.error}; {error}" if run.error else error


class _RepeatedKernelDeath(logging.Filter):
    """Drops the two log lines a kernel that died (or was shut down by a Ctrl-C) under a
    running cell leaves besides the run's own failure: nbclient's "Kernel died while waiting
    for execute reply." and, when the cell's task was abandoned by the interrupt, asyncio's
    "Task exception was never retrieved" with its DeadKernelError traceback. The run records
    that failure itself ("DeadKernelError: Kernel died", or "interrupted")."""

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        if message == "Kernel died while waiting for execute reply.":
            return False
        exc = record.exc_info[1] if record.exc_info else None
        return not (message.startswith("Task exception was never retrieved")
                    and type(exc).__name__ == "DeadKernelError")


def _quiet_repeated_kernel_death() -> None:
    """:class:`_RepeatedKernelDeath` on the loggers that write those lines, once a process."""
    for name in ("papermill", "asyncio"):
        logger = logging.getLogger(name)
        if not any(isinstance(f, _RepeatedKernelDeath) for f in logger.filters):
            logger.addFilter(_RepeatedKernelDeath())


def run_notebook(
    notebook: Notebook,
    parameters: Mapping[str, Any],
    output_root: Path,
    html: bool = True,
    quiet: bool = False,
    stop: str | None = None,
) -> NotebookRun:
    """Execute one notebook and render its HTML; its files end up in ``output_root/<name>/``.

    It runs in a fresh temporary folder beside that one, which then replaces
    it (see the module docstring). Nothing is run if ``output_root/<name>`` is
    a file. A Ctrl-C while the notebook runs or its HTML is rendered stops it:
    the run is returned failed with ``error == INTERRUPTED`` (``run.interrupted``),
    and so does :func:`suspension_helpers.engine.request_stop` of the run token *stop* from
    another thread.
    """
    import papermill
    from papermill.exceptions import PapermillExecutionError

    name = notebook.name
    output_root = Path(output_root).resolve()
    final_dir = output_root / name
    run = NotebookRun(name, "ok", 0.0, parameters=dict(parameters))
    _quiet_repeated_kernel_death()
    if final_dir.exists() and not final_dir.is_dir():
        _fail(run, f"{final_dir} is a file, not a folder: the notebook was not run (move the file away)")
        run.finished = utc_now()
        return run
    work_dir = output_root / f".{name}.running-{secrets.token_hex(4)}"
    try:
        work_dir.mkdir()
    except OSError as exc:
        _fail(run, f"cannot create {work_dir}: {one_line(exc)}")
        run.finished = utc_now()
        return run
    executed = work_dir / f"{name}.ipynb"

    start = time.perf_counter()
    try:
        with _kernel_environment(), STOP.interruptible(stop):
            papermill.execute_notebook(
                str(notebook.path),
                str(executed),
                parameters={**parameters, "output_dir": str(work_dir)},
                kernel_name=KERNEL_NAME,
                language="python",
                cwd=str(notebook.path.parent),
                progress_bar=not quiet,
                **_engine_options(work_dir),
            )
    except PapermillExecutionError as exc:
        run.status, run.error, run.cell = "failed", f"{exc.ename}: {exc.evalue}", _describe_cell(exc)
    except Exception as exc:  # noqa: BLE001 - kernel died, timeout, missing kernel, ...
        run.status, run.error = "failed", f"{type(exc).__name__}: {exc}"
    except KeyboardInterrupt:
        run.status, run.error, run.cell = "failed", INTERRUPTED, None
    run.seconds = time.perf_counter() - start
    run.finished = utc_now()  # shown in its reports and in the index

    if executed.is_file():
        _point_to_final_folder(executed, work_dir, final_dir)
        if html and not run.interrupted:
            try:
                with STOP.interruptible(stop):
                    render_html(executed, work_dir, name, notebook.path.parent,
                                finished=run.finished, status=run.status, error=run.error,
                                cell=run.cell, parameters=run.parameters)
            except Exception as exc:  # noqa: BLE001
                _fail(run, f"HTML export failed: {type(exc).__name__}: {exc}")
            except KeyboardInterrupt:
                run.status, run.error, run.cell = "failed", INTERRUPTED, None
    if run.error:
        run.error = run.error.replace(str(work_dir), str(final_dir))

    problem = _replace_folder(work_dir, final_dir)
    if problem:
        _fail(run, problem)
        _collect_outputs(run, work_dir)
    else:
        _collect_outputs(run, final_dir)
    return run


def _point_to_final_folder(executed: Path, work_dir: Path, final_dir: Path) -> None:
    """Rewrite the mentions of *work_dir* in the executed notebook as *final_dir*.

    The notebook ran with ``output_dir`` set to its temporary folder, which
    papermill records (injected-parameters cell, metadata) and cells may
    print; once the notebook has finished, its files are in *final_dir*. The
    paths are inside JSON strings, so their JSON-escaped forms are replaced.
    """
    old = json.dumps(str(work_dir), ensure_ascii=False)[1:-1]
    new = json.dumps(str(final_dir), ensure_ascii=False)[1:-1]
    text = executed.read_text(encoding="utf-8")
    if old in text:
        executed.write_text(text.replace(old, new), encoding="utf-8")


def _replace_folder(new_dir: Path, final_dir: Path) -> str | None:
    """Rename *new_dir* to *final_dir*, deleting the folder that was there.

    Returns None, or what went wrong (then the run stays in *new_dir*).
    """
    previous = final_dir.with_name(f".{final_dir.name}.previous-{secrets.token_hex(4)}")
    if final_dir.exists() and not final_dir.is_dir():  # appeared while the notebook ran
        return f"{final_dir} is a file, not a folder: this run is in {new_dir}"
    try:
        if final_dir.exists():
            final_dir.rename(previous)
        new_dir.rename(final_dir)
    except OSError as exc:
        if previous.exists() and not final_dir.exists():
            previous.rename(final_dir)
        return f"cannot move this run to {final_dir} ({one_line(exc)}): it is in {new_dir}"
    if previous.exists():
        try:
            shutil.rmtree(previous)
        except OSError as exc:
            print(f"warning: cannot delete the previous run {previous}: {one_line(exc)}", file=sys.stderr)
    return None


def _collect_outputs(run: NotebookRun, folder: Path) -> None:
    """Fill ``run.paths`` and ``run.headline`` from *folder*, which holds only this run."""
    run.paths["output_dir"] = folder
    for key, file_name in (
        ("notebook", f"{run.name}.ipynb"),
        ("html", f"{run.name}.html"),
        ("review_html", f"{run.name}_review.html"),
        ("results", RESULTS_FILE),
    ):
        if (folder / file_name).is_file():
            run.paths[key] = folder / file_name
    run.paths["figures"] = sorted(folder.glob("*.png"))
    if "results" in run.paths:
        try:
            headline = json.loads(run.paths["results"].read_text(encoding="utf-8")).get("headline")
            run.headline = headline if isinstance(headline, dict) else None
        except (OSError, ValueError, AttributeError) as exc:
            run.status = "failed"
            run.error = run.error or f"unreadable {RESULTS_FILE}: {exc}"


def prepare_output_root(output_root: Path) -> None:
    """Create OUTPUT_DIR if needed; StudyError if it is a file or cannot be written."""
    if output_root.exists() and not output_root.is_dir():
        raise StudyError(f"output folder {output_root} is a file, not a folder")
    try:
        output_root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise StudyError(f"cannot create output folder {output_root}: {one_line(exc)}") from None
    try:
        probe = tempfile.mkdtemp(prefix=".write-test-", dir=output_root)
    except OSError as exc:
        raise StudyError(f"output folder {output_root} is not writable: {one_line(exc)}") from None
    os.rmdir(probe)


DASK_SCRATCH = ".dask-scratch"   # the workers' temporary folders during a -j run
_HELD: set[Path] = set()   # the output folders this process holds (output_lock is re-entrant)


@contextlib.contextmanager
def output_lock(output_root: Path):
    """Hold *output_root* for one run: a second run into the same folder is refused with a
    StudyError instead of silently replacing the first one's files. An advisory lock
    (``fcntl.flock``) on the folder itself, so it leaves no file behind, and the system
    releases it when the process ends, even by SIGKILL: a killed run never leaves it held."""
    import fcntl

    output_root = Path(output_root).resolve()
    if output_root in _HELD:              # main() holds it across its passes already
        yield
        return
    folder = os.open(output_root, os.O_RDONLY)
    try:
        fcntl.flock(folder, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(folder)
        raise StudyError(f"output folder {output_root} is in use by another study run; wait "
                         "for it to finish or give another -o") from None
    _HELD.add(output_root)
    try:
        yield
    finally:
        _HELD.discard(output_root)
        os.close(folder)                 # closing releases the lock


def remove_leftovers(output_root: Path) -> list[str]:
    """Remove what a killed run left in *output_root*: its ``.NN_name.running-*`` folders (the
    partial run, with its kernel's connection file), the dask workers' ``.dask-scratch``, a
    ``.NN_name.previous-*`` folder (the
    run before, put back if the kill came between the two renames of :func:`_replace_folder`
    and ``NN_name/`` is missing) and half-written ``.*.writing`` files. A ``.running-*``
    folder that study_runs.json names (a run that could not be moved into place) is kept.
    Called under :func:`output_lock`, so no running study owns them. Returns their names."""
    named = {Path(str(rec.get(key))).parts[0] for rec in read_manifest(output_root).values()
             for key in ("html", "review_html", "results") if rec.get(key)}
    removed = []
    for path in sorted(output_root.glob(".*.previous-*")):
        final = output_root / path.name[1:].split(".previous-")[0]
        if path.is_dir() and not final.exists():
            path.rename(final)
            continue
        shutil.rmtree(path, ignore_errors=True)
        removed.append(path.name)
    for path in sorted(output_root.glob(".*.running-*")):
        if path.name in named:
            continue
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
        removed.append(path.name)
    for path in sorted(output_root.glob(".*.writing")):
        path.unlink(missing_ok=True)
        removed.append(path.name)
    if (output_root / DASK_SCRATCH).exists():
        shutil.rmtree(output_root / DASK_SCRATCH, ignore_errors=True)
        removed.append(DASK_SCRATCH)
    return removed


def run_study(
    notebooks: Sequence[str] | None = None,
    overrides: Mapping[str, Any] | Sequence[Mapping[str, Any]] | None = None,
    output_dir: Path | str | None = None,
    html: bool = True,
    quiet: bool = False,
    notebook_dir: Path | str | None = None,
    jobs: int = 1,
) -> list[NotebookRun]:
    """Run the selected notebooks (default: all) and write ``output_dir/index.html``.

    Raises StudyError, before running anything, for an unknown notebook, a
    parameter that no selected notebook accepts, an unreadable notebook, an
    output folder that cannot be written or a *jobs* that is not a positive int.
    A failing notebook does not raise: it is returned with ``status == "failed"``.
    On Ctrl-C the index is written for the notebooks that finished and the
    interrupted ones, then KeyboardInterrupt is raised. ``jobs > 1`` runs up to
    that many notebooks at a time on a dask LocalCluster (see the module
    docstring); the runs are returned in notebook order either way.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise StudyError(f"jobs (-j) must be a whole number of notebooks at a time, at least 1; got {jobs!r}")
    available = discover_notebooks(notebook_dir)
    folder = Path(notebook_dir) if notebook_dir is not None else REPO_ROOT / "notebooks"
    if not available:
        raise StudyError(f"no notebooks named NN_name.ipynb in {folder}")
    selected = select_notebooks(available, notebooks)
    parameters = resolve_parameters(selected, available, overrides)
    output_root = Path(output_dir).resolve() if output_dir is not None else REPO_ROOT / "output"
    prepare_output_root(output_root)
    with output_lock(output_root):
        remove_leftovers(output_root)
        mark_unfinished(output_root, [nb.name for nb in selected])
        return _run_selected(selected, parameters, output_root, html, quiet, jobs)


def _run_selected(selected, parameters, output_root: Path, html: bool, quiet: bool,
                  jobs: int) -> list[NotebookRun]:
    """:func:`run_study`'s runs, under its lock; the index is written however they end (a
    kill aside), and the notebooks that did not run lose their "unfinished" mark."""
    def not_run(runs):
        return [nb.name for nb in selected if nb.name not in {r.name for r in runs}]

    warning = _kernel_python_warning()
    if warning:
        print(warning, file=sys.stderr)

    runs: list[NotebookRun] = []
    total = len(selected)
    started = time.perf_counter()
    if jobs > 1 and total > 1:
        try:
            _run_parallel(selected, parameters, output_root, html, quiet, jobs, runs)
        finally:
            order = {nb.name: i for i, nb in enumerate(selected)}
            runs.sort(key=lambda run: order[run.name])
            write_index(output_root, runs, time.perf_counter() - started, not_run(runs))
        return runs
    try:
        for i, nb in enumerate(selected, start=1):
            label = f"[{i}/{total}] {nb.name}"
            if not quiet:
                extra = " ".join(f"{k}={v!r}" for k, v in parameters[nb.name].items())
                print(f"{label} ...{' ' + extra if extra else ''}", flush=True)
            run = run_notebook(nb, parameters[nb.name], output_root, html=html, quiet=quiet)
            runs.append(run)
            _report_finished(label, run, quiet)
            if run.interrupted:
                raise KeyboardInterrupt
    finally:
        write_index(output_root, runs, time.perf_counter() - started, not_run(runs))
    return runs


# a notebook given this parameter value reads the other notebooks' results (07_designs_compared)
READS_THE_STUDY = ("designs_from", "study")


def _report_finished(label: str, run: NotebookRun, quiet: bool) -> None:
    """The line printed when a notebook has finished (always, if it failed)."""
    if run.ok:
        if not quiet:
            print(f"{label} ok in {run.seconds:.1f} s", flush=True)
    else:
        where = f" in {run.cell}" if run.cell else ""
        print(f"{label} FAILED after {run.seconds:.1f} s{where}: {run.error}", flush=True)
        if "html" in run.paths:
            print(f"    traceback: {run.paths['html']}", flush=True)


def _run_parallel(selected: Sequence[Notebook], parameters: Mapping[str, Mapping[str, Any]],
                  output_root: Path, html: bool, quiet: bool, jobs: int,
                  runs: list[NotebookRun]) -> None:
    """Run *selected* on a LocalCluster of up to *jobs* single-thread worker processes,
    appending each finished run to *runs*. The notebooks that read the study's results
    (:data:`READS_THE_STUDY`) start after all the others have finished. On Ctrl-C, or a
    notebook interrupted in its worker, every running notebook is stopped (its run is
    recorded as interrupted), the others do not start, and KeyboardInterrupt is raised."""
    from suspension_helpers import engine

    key, value = READS_THE_STUDY
    later = [nb for nb in selected if parameters[nb.name].get(key) == value]
    phases = [phase for phase in ([nb for nb in selected if nb not in later], later) if phase]
    total = len(selected)
    workers = min(jobs, max(len(phase) for phase in phases))
    if not quiet:
        print(f"running {total} notebooks, up to {workers} at a time (-j {jobs})", flush=True)

    environment = runner_environment()

    def finished(nb: Notebook, run: Any) -> bool:
        if isinstance(run, engine.Lost):  # its worker died, or the task failed outside run_notebook
            run = NotebookRun(nb.name, "failed", 0.0, error=run.error,
                              parameters=dict(parameters[nb.name]), finished=utc_now())
        runs.append(run)
        _report_finished(f"[{len(runs)}/{total}] {nb.name}", run, quiet)
        return run.interrupted  # stops the study, as in the serial runner

    # the workers' scratch folders in the output folder, not dask's /tmp/dask-scratch-space:
    # removed when the run ends, and by the next run (remove_leftovers) if this one is killed
    with engine.local_client(workers, scratch=output_root / DASK_SCRATCH) as client:
        for phase in phases:
            calls = [(nb, _notebook_task, (nb, dict(parameters[nb.name]), output_root, html,
                                           environment)) for nb in phase]
            engine.run_calls(client, calls, finished)


def _notebook_task(notebook: Notebook, parameters: dict[str, Any], output_root: Path, html: bool,
                   environment: Mapping[str, str | None] | None = None,
                   stop: str | None = None) -> NotebookRun:
    """:func:`run_notebook` in a dask worker (no progress bar; *stop*: see ``engine.STOP``),
    its kernel given the runner's *environment* (:func:`runner_environment`)."""
    try:
        with environment_variables(environment or {}):
            return run_notebook(notebook, parameters, output_root, html=html, quiet=True, stop=stop)
    finally:
        close_thread_event_loop()


def runner_environment() -> dict[str, str | None]:
    """This process's values (None: unset) of the variables a dask nanny sets in its workers
    (``distributed.nanny.pre-spawn-environ`` and ``environ``: one BLAS thread,
    MALLOC_TRIM_THRESHOLD_, PYTHONHASHSEED), so that a kernel started by a worker runs in
    the environment a kernel started here would: same thread counts, same results."""
    import dask
    import distributed  # noqa: F401 - loads distributed's configuration

    names = {"PYTHONHASHSEED"}
    for key in ("distributed.nanny.pre-spawn-environ", "distributed.nanny.environ"):
        names |= set(dask.config.get(key, default={}) or {})
    return {name: os.environ.get(name) for name in sorted(names)}




def close_thread_event_loop() -> None:
    """Close the asyncio loop that nbclient left set in this thread (a worker's task thread
    is reused; the next notebook gets a new loop), so no loop is left unclosed at exit."""
    import asyncio

    from jupyter_core.utils import ensure_event_loop  # the loop nbclient runs on, per thread

    loop = ensure_event_loop()
    if loop.is_running():
        return
    # an interrupted run leaves nbclient's polling tasks pending: cancel them first, so that
    # closing the loop does not report each as "destroyed but pending"
    pending = [task for task in asyncio.all_tasks(loop) if not task.done()]
    for task in pending:
        task.cancel()
    with contextlib.suppress(Exception):
        loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
    loop.close()


def _format_value(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (dict, list)):
        return json.dumps(value)
    return str(value)




# --------------------------------------------------------------------------
# references
# --------------------------------------------------------------------------
RUN_ONLY_KEYS = ("run", "run_time_s")   # where/when/how long: not part of a result


def _without_run_metadata(data: Any) -> Any:
    if not isinstance(data, dict):
        return data
    return {k: v for k, v in data.items() if k not in RUN_ONLY_KEYS}


def update_references(runs: Sequence[NotebookRun], repo_root: Path | str | None = None) -> list[str]:
    """Copy each run's results.json and PNGs into data/reference/ and figures/.

    Only results that differ (ignoring the ``run`` metadata) are rewritten,
    and only PNGs whose bytes differ are replaced, so an unchanged result
    leaves git clean. Returns a description of every change.
    """
    root = Path(repo_root) if repo_root is not None else REPO_ROOT
    problems = [f"{r.name}: {r.status}" for r in runs if not r.ok]
    problems += [f"{r.name}: wrote no {RESULTS_FILE} in this run" for r in runs if r.ok and "results" not in r.paths]
    if problems:
        raise StudyError("not updating references:\n  " + "\n  ".join(problems))

    # Decide every change first and only then touch the files, so that an error on the way
    # (an unreadable figure, say) leaves the references as they were.
    changes: list[str] = []
    copies: list[tuple[Path, Path]] = []
    removals: list[Path] = []
    ref_dir = root / "data" / "reference"
    for run in runs:
        src = Path(run.paths["results"])
        dest = ref_dir / f"{run.name}.json"
        new = json.loads(src.read_text(encoding="utf-8"))
        if dest.is_file():
            old = json.loads(dest.read_text(encoding="utf-8"))
            if _without_run_metadata(old) != _without_run_metadata(new):
                copies.append((src, dest))
                changes.append(f"updated {dest.relative_to(root)}{_headline_diff(old, new)}")
        else:
            copies.append((src, dest))
            changes.append(f"added {dest.relative_to(root)}")

        figures = {Path(p).name: Path(p) for p in run.paths.get("figures", [])}
        fig_dir = root / "figures" / run.name
        existing = {p.name: p for p in fig_dir.glob("*.png")} if fig_dir.is_dir() else {}
        for fname in sorted(set(existing) - set(figures)):
            removals.append(existing[fname])
            changes.append(f"removed {(fig_dir / fname).relative_to(root)}")
        for fname, src_png in sorted(figures.items()):
            dest_png = fig_dir / fname
            if fname not in existing:
                copies.append((src_png, dest_png))
                changes.append(f"added {dest_png.relative_to(root)}")
            elif _figure_changed(src_png, dest_png):
                copies.append((src_png, dest_png))
                changes.append(f"updated {dest_png.relative_to(root)}")
    for path in removals:
        path.unlink()
    for src, dest in copies:
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dest)
    return changes


FIGURE_UNCHANGED_RMS = 0.05     # 0-255 scale: anti-aliasing of last-bit changes, not a change


def _figure_changed(new: Path, old: Path) -> bool:
    """True unless the two PNGs are identical or differ by at most FIGURE_UNCHANGED_RMS (a
    result that moved in its last bits redraws a few edge pixels; the tests' tolerance is
    40 times larger), so that an unchanged figure is not rewritten."""
    if filecmp.cmp(new, old, shallow=False):
        return False
    from matplotlib.image import imread
    from matplotlib.testing.compare import compare_images

    if imread(new).shape != imread(old).shape:      # another size (dpi): changed
        return True
    return compare_images(str(old), str(new), tol=FIGURE_UNCHANGED_RMS, in_decorator=True) is not None


def _headline_diff(old: dict, new: dict) -> str:
    a, b = old.get("headline") or {}, new.get("headline") or {}
    diffs = [
        f"{k}: {_format_value(a[k]) if k in a else '-'} -> {_format_value(b[k]) if k in b else '-'}"
        for k in dict.fromkeys([*a, *b])
        if a.get(k, object()) != b.get(k, object())
    ]
    if diffs:
        return " (headline " + "; ".join(diffs) + ")"
    return " (details changed, headline unchanged)"


# --------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------
def _print_summary(runs: Sequence[NotebookRun]) -> None:
    width = max([len("notebook"), *(len(r.name) for r in runs)])
    print()
    print(f"{'notebook':<{width}}  {'status':<6}  {'seconds':>8}")
    for r in runs:
        print(f"{r.name:<{width}}  {r.status:<6}  {r.seconds:>8.1f}")
    failed = sum(not r.ok for r in runs)
    print(f"{len(runs) - failed} ok, {failed} failed, {sum(r.seconds for r in runs):.1f} s in notebooks")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m suspension_helpers.study",
        description="Execute the study notebooks with papermill and collect HTML reports.",
    )
    parser.add_argument(
        "-n", "--notebook", action="append", metavar="NOTEBOOK",
        help="run only this notebook, by number (01) or name (03_ga_cb_quarter_car); repeatable",
    )
    parser.add_argument(
        "-p", "--parameter", action="append", nargs=2, metavar=("NAME", "VALUE"),
        help="override a parameter (value read as YAML: 7, 1e4, 0.08, lqr); repeatable",
    )
    parser.add_argument(
        "-f", "--parameters-file", type=Path, metavar="PARAMS.yaml",
        help="YAML mapping of overrides, optionally with sections keyed by notebook name",
    )
    parser.add_argument(
        "-o", "--output-dir", type=Path, metavar="OUTPUT_DIR",
        help="where executed notebooks and reports go (default: output/ in the repo root)",
    )
    parser.add_argument(
        "--update-references", action="store_true",
        help="after a fully successful run at default parameters, copy results.json to "
        "data/reference/<name>.json and PNGs to figures/<name>/",
    )
    parser.add_argument(
        "--notebook-dir", type=Path, metavar="DIR",
        help="folder holding the NN_name.ipynb notebooks (default: notebooks/ in the repo root)",
    )
    parser.add_argument(
        "-j", "--jobs", type=_jobs, default=None, metavar="N",
        help=f"run up to N notebooks at a time, in single-thread dask worker processes "
        f"(default: the number of cores, {default_jobs()}); -j 1 runs them one by one in this process",
    )
    parser.add_argument("--no-html", action="store_true", help="skip the HTML reports")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    parser.add_argument(
        "--list", action="store_true",
        help="list the notebooks (those of -n, default all) and their parameters with default, "
        "type and allowed values; run nothing"
    )
    return parser


def _jobs(text: str) -> int:
    """``-j N``: a whole number of notebooks at a time, at least 1."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number of notebooks at a time, at least 1; got {text!r}")
    return value


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    index = (Path(args.output_dir).resolve() if args.output_dir else REPO_ROOT / "output") / "index.html"
    began = utc_now()     # the runs that finish after it are this command's
    try:
        if args.list:
            print(list_notebooks(select_notebooks(discover_notebooks(args.notebook_dir), args.notebook)))
            return 0
        layers: list[Mapping[str, Any]] = []
        if args.parameters_file is not None:
            layers.append(load_parameter_file(args.parameters_file))
        if args.parameter:
            command_line = {}
            for name, text in args.parameter:
                try:
                    command_line[name] = parse_value(text)
                except yaml.YAMLError as exc:
                    raise StudyError(f"-p {name} {text}: not a YAML value: {_yaml_problem(exc)}") from None
            layers.append(command_line)
        if args.update_references and layers:
            raise StudyError(
                "--update-references needs a run at default parameters; drop -p/-f "
                "(references are changed only on purpose)"
            )
        passes = [args.notebook]
        if args.update_references:
            # the notebooks that read the others' committed results (designs_from) run after
            # those results are the new references, so that one `make references` is consistent
            selected = select_notebooks(discover_notebooks(args.notebook_dir), args.notebook)
            readers = [nb.name for nb in selected if READS_THE_STUDY[0] in nb.parameters]
            passes = [p for p in ([nb.name for nb in selected if nb.name not in readers], readers) if p]
        runs, changes = [], []
        with contextlib.ExitStack() as held:
            if args.update_references:      # one lock over both passes and the copies
                prepare_output_root(index.parent)
                held.enter_context(output_lock(index.parent))
            for chosen in passes:
                done = run_study(
                    notebooks=chosen,
                    overrides=layers,
                    output_dir=args.output_dir,
                    html=not args.no_html,
                    quiet=args.quiet,
                    notebook_dir=args.notebook_dir,
                    jobs=args.jobs if args.jobs is not None else default_jobs(),
                )
                runs += done
                if args.update_references and all(r.ok for r in done):
                    try:
                        changes += update_references(done)
                    except StudyError as exc:                  # a run's files, not a user error
                        print(f"error: {exc}", file=sys.stderr)
                        return 1
                elif args.update_references:
                    break
    except StudyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        if index.is_file():
            # the records written since this command began, the interrupted ones aside (a run
            # holds the folder's lock while it writes them, so they are this command's)
            finished = sum(rec.get("finished", "") >= began and rec.get("error") != INTERRUPTED
                           for rec in read_manifest(index.parent).values() if "status" in rec)
            print(f"interrupted: study stopped; {finished} notebook{'s' if finished != 1 else ''} "
                  f"of this run finished; every notebook's last run is in {index}", file=sys.stderr)
        else:
            print("interrupted: study stopped before any notebook finished", file=sys.stderr)
        return 130

    _print_summary(runs)
    print(f"index: {index}")
    failed = [r for r in runs if not r.ok]
    if failed:
        if args.update_references:
            print("references not updated: not every notebook succeeded.", file=sys.stderr)
        return 1
    if args.update_references:
        print("references:" if changes else "references unchanged.")
        for change in changes:
            print(f"  {change}")
    return 0


if __name__ == "__main__":
    # run the imported module, not this __main__ copy: dask pickles its functions by
    # reference, which the worker processes import
    from suspension_helpers import study as _module

    sys.exit(_module.main())
