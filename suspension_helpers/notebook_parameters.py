"""The study's notebooks and the parameters that reach them, checked before any kernel starts.

:func:`discover_notebooks` finds the numbered ``notebooks/NN_name.ipynb`` and reads each one's
``parameters`` cell (its literal defaults) and the car its check cell builds;
:func:`select_notebooks` picks them by number or name; :func:`resolve_parameters` takes the
overrides of ``-p`` and ``-f`` (YAML) and returns, per notebook, the values it accepts, each
checked against its declaration (``declarations.PARAMETERS``) and then all of them together as
the notebook's check cell will (:func:`inputs.check_parameters`). The study runner
(:mod:`suspension_helpers.study`) and the notebook sweeps (:mod:`suspension_helpers.sweep`)
both use it.

Faults, each a :class:`StudyError` of one line (the runner prints it as ``error:`` and exits
with status 2, before anything runs): an unknown notebook or parameter (with the closest known
name: "did you mean 'road_speed'?"), a value of the wrong type for its notebook (checked against
the default's literal type in the parameters cell, see :func:`check_parameter`), outside its
declared range, or that the notebook's check cell would refuse (:func:`check_inputs`), a ``-f``
file that is missing, not YAML or not a mapping, and a ``NN_name.ipynb`` that is not a readable
notebook (other files in the notebook folder are ignored).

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

import ast
import difflib
import json
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import nbformat
import yaml

from suspension_helpers.declarations import PARAMETERS
from suspension_helpers.engine import one_line
from suspension_helpers.inputs import check_parameters

NOTEBOOK_PATTERN = re.compile(r"^(?P<number>\d+)_(?P<rest>.+)\.ipynb$")
SECTION_PATTERN = re.compile(r"^\d+_")
PARAMETERS_TAG = "parameters"


# --------------------------------------------------------------------------
# the parameters cell
# --------------------------------------------------------------------------
# Read with ast rather than papermill.inspect_notebook: papermill reads the cell line by line
# (it drops ``a, b = 1, 2`` and takes ``x = (`` as the default "("), needs the notebook's
# kernel name, and reports no syntax error; the runner must refuse such a cell, naming the
# line, before any kernel starts.
def _notebook_node(notebook):
    """Return a NotebookNode for a path or a NotebookNode."""
    if isinstance(notebook, (str, os.PathLike)):
        return nbformat.read(os.fspath(notebook), as_version=4)
    return notebook


def parameters_cells(notebook) -> list:
    """All cells tagged ``parameters`` (there should be exactly one)."""
    nb = _notebook_node(notebook)
    return [
        cell
        for cell in nb.cells
        if PARAMETERS_TAG in cell.get("metadata", {}).get("tags", [])
    ]


def assignments(source: str) -> list[tuple[str, ast.expr]]:
    """(name, value node) for each top-level assignment in *source*."""
    tree = ast.parse(source)
    found: list[tuple[str, ast.expr]] = []
    for node in tree.body:
        if isinstance(node, ast.Assign):
            for target in node.targets:
                if isinstance(target, ast.Name):
                    found.append((target.id, node.value))
                elif isinstance(target, (ast.Tuple, ast.List)):
                    for elt in target.elts:
                        if isinstance(elt, ast.Name):
                            found.append((elt.id, None))
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            if node.value is not None:
                found.append((node.target.id, node.value))
    return found


def parameter_names(notebook_path) -> list[str]:
    """Names assigned in the notebook's ``parameters``-tagged cell, in order.

    *notebook_path* may also be an already-read NotebookNode. A notebook
    without a parameters cell has no parameters (empty list).
    """
    names: list[str] = []
    for cell in parameters_cells(notebook_path):
        for name, _ in assignments(cell.source):
            if name not in names:
                names.append(name)
    return names


def _find_repo_root() -> Path:
    here = Path(__file__).resolve().parents[1]
    if (here / "notebooks").is_dir() or (here / "pyproject.toml").is_file():
        return here
    return Path.cwd()  # pragma: no cover - non-editable install


REPO_ROOT = _find_repo_root()


class StudyError(Exception):
    """A bad selection, parameter or output folder (or references that cannot be updated): one
    line, and nothing was run."""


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
            defaults, model = _parameters_and_model(path)
            found.append(Notebook(path.stem, match["number"], path.resolve(), list(defaults), defaults,
                                  model))
    return found


class NotALiteral:
    """The default of a parameter whose value in the parameters cell is no literal."""

    def __init__(self, source: str):
        self.source = source

    def __repr__(self) -> str:
        return self.source


def _parameters_and_model(path: Path) -> tuple[dict[str, Any], str | None]:
    """``({name: default}, model)``: notebook *path*'s parameters cell, in order (a value that
    is no literal kept as a :class:`NotALiteral`), and the car its check cell builds
    (:func:`_checked_model`); StudyError if it is no notebook."""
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


def yaml_problem(exc: yaml.YAMLError) -> str:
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
        raise error(f"{label} {path}: not valid YAML: {yaml_problem(exc)}") from None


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
