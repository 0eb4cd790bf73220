"""What a sweep computes: its spec (a YAML file or a mapping), checked and expanded into points.

A spec names a GA problem (:data:`suspension_helpers.problems.PROBLEMS`) or a notebook
(:class:`NotebookTarget`: one papermill run a point), the parameters fixed for every point, a
grid (the cartesian product of lists) and/or a list of points. :func:`parse_spec` checks every
name against the target's parameters (with the closest name for a typo), and every point by its
owners before anything runs; a problem is a :class:`SweepError` naming it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from suspension_helpers import notebook_parameters, notebook_run
from suspension_helpers.engine import one_line
from suspension_helpers.notebook_parameters import StudyError
from suspension_helpers.problems import PROBLEMS, Target

RUNS_DIR = "runs"       # a notebook point's run: OUTPUT_DIR/runs/<key>/<name>/
MAX_POINTS = 100_000    # a bigger grid is more likely a typo than a plan


def describe_point(given: Mapping[str, Any], names: Sequence[str]) -> str:
    """``seed=3, road_speed=5.0``: a point by its swept values."""
    shown = [f"{k}={value_text(given[k])}" for k in names if k in given]
    return ", ".join(shown) or "no swept parameters"


def value_text(value: Any) -> str:
    """A value as a table cell: mappings and lists as JSON, the rest as str."""
    if isinstance(value, (dict, list, tuple)):
        return json.dumps(value, sort_keys=True)
    return str(value)


class SweepError(Exception):
    """A spec, an option or a cluster address that cannot be used: nothing was run."""


class NotebookTarget(Target):
    """One papermill run of a study notebook a point (:func:`notebook_run.run_notebook`)."""

    kind = "notebook"

    def __init__(self, notebook: notebook_parameters.Notebook, html: bool = True):
        self.notebook = notebook
        self.name = notebook.name
        self.description = f"notebook {notebook.name} ({notebook.path})"
        self.html = html
        self.digest = hashlib.sha256(notebook.path.read_bytes()).hexdigest()
        self.environment = notebook_run.runner_environment()  # for the kernels the workers start

    def defaults(self) -> dict[str, Any]:
        return {k: v for k, v in self.notebook.defaults.items() if k != "output_dir"}

    def values(self, given: Mapping[str, Any]) -> dict[str, Any]:
        """The values the spec gives (the papermill overrides; the notebook's own defaults
        are in its file, whose hash is in :meth:`identity`)."""
        return dict(given)

    def identity(self) -> dict[str, Any]:
        return {"kind": self.kind, "notebook": self.name, "notebook_sha256": self.digest}

    def check(self, values: dict[str, Any]) -> None:
        """Each value against its default's type and allowed set, then all of them as the
        notebook's check cell will (both as ``study -p``: :func:`notebook_parameters.check_parameter`,
        :func:`notebook_parameters.check_inputs`)."""
        for name, value in values.items():
            value, problem = notebook_parameters.check_parameter(self.notebook, name, value)
            if problem:
                raise ValueError(f"parameter {name!r} {problem}; got {value!r}")
        problem = notebook_parameters.check_inputs(self.notebook, values)
        if problem:
            raise ValueError(problem)

    def solve(self, values: dict[str, Any], out_dir: Path, key: str, stop: str | None) -> dict[str, Any]:
        if not out_dir.is_dir():
            raise RuntimeError(f"the sweep's output folder {out_dir} is not on this worker's file system "
                               "(a notebook sweep needs one that every worker shares)")
        root = out_dir / RUNS_DIR / key
        root.mkdir(parents=True, exist_ok=True)
        run = notebook_run.run_notebook_in_worker(self.notebook, values, root, self.html, self.environment, stop)
        status = "interrupted" if run.interrupted else run.status
        error = run.error and (f"{run.error} in {run.cell}" if run.cell else run.error)
        report = run.paths.get("html") or run.paths.get("notebook")
        return {"status": status, "error": error, "headline": run.headline or {},
                "report": Path(report).relative_to(out_dir).as_posix() if report else None}


SPEC_KEYS = ("problem", "notebook", "fixed", "grid", "points", "description")


@dataclasses.dataclass
class Point:
    index: int               # 1-based, in the order of the spec
    given: dict[str, Any]    # the values the spec gives (fixed and swept)
    values: dict[str, Any]   # what it computes with (Target.values: the defaults filled in)
    key: str = ""


@dataclasses.dataclass
class Sweep:
    """A checked spec: the target, its points in order, the swept parameter names."""

    target: Target
    points: list[Point]
    swept: list[str]
    fixed: dict[str, Any]
    spec: dict[str, Any]
    source: str


def load_spec(path: Path | str) -> dict[str, Any]:
    """The mapping in a spec file (YAML; ``1e4`` is a float); SweepError naming the file."""
    data = notebook_parameters.read_yaml_file(path, "spec", SweepError)
    if not isinstance(data, dict):
        raise SweepError(f"spec {path}: expected a mapping with problem: or notebook:, and grid: "
                         f"or points:; got {'nothing' if data is None else 'a ' + type(data).__name__}")
    return data


def _hint(word: str, known: Sequence[str]) -> str:
    match = notebook_parameters.did_you_mean(word, known)
    return f"; did you mean {match!r}?" if match else ""


def _normalised(value: Any, default: Any) -> Any:
    """*value* as its parameter's type, so that equal points get equal keys: an int where the
    default is a float becomes a float, and so does every int inside a mapping or a list
    (vehicle values, bounds, weights are all physical numbers)."""
    if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(default, dict) and isinstance(value, dict):
        return {str(k): _all_floats(v) for k, v in value.items()}
    return value


def _all_floats(value: Any) -> Any:
    if isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, (list, tuple)):
        return [_all_floats(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _all_floats(v) for k, v in value.items()}
    return value


def _resolve_target(spec: Mapping[str, Any], notebook_dir, html: bool, where: str) -> Target:
    has_problem, has_notebook = "problem" in spec, "notebook" in spec
    if has_problem == has_notebook:
        raise SweepError(f"{where}: give exactly one of problem: (one of {', '.join(PROBLEMS)}) or notebook:")
    if has_problem:
        name = spec["problem"]
        if not isinstance(name, str) or name not in PROBLEMS:
            hint = _hint(str(name), list(PROBLEMS))
            raise SweepError(f"{where}: unknown problem {name!r}{hint} (problems: {', '.join(PROBLEMS)})")
        return PROBLEMS[name]
    try:
        available = notebook_parameters.discover_notebooks(notebook_dir)
        chosen = notebook_parameters.select_notebooks(available, [str(spec["notebook"])])
    except StudyError as exc:
        raise SweepError(f"{where}: {exc}") from None
    if len(chosen) != 1:
        raise SweepError(f"{where}: notebook {spec['notebook']!r} names {len(chosen)} notebooks; give one")
    return NotebookTarget(chosen[0], html=html)


def _mapping(spec: Mapping[str, Any], key: str, where: str) -> dict[str, Any]:
    value = spec.get(key, {})
    if value is None:
        value = {}
    if not isinstance(value, dict):
        raise SweepError(f"{where}: {key}: must be a mapping of parameter: value; got {value!r}")
    return {str(k): v for k, v in value.items()}


def parse_spec(spec: Mapping[str, Any] | str | Path, *, notebook_dir=None, html: bool = True) -> Sweep:
    """Check a spec (a mapping, or the path of a YAML file) and expand its points, each with
    the target's defaults filled in and checked by its owners; SweepError on any problem."""
    if isinstance(spec, (str, Path)):
        where = f"spec {spec}"
        spec = load_spec(spec)
    else:
        where = "spec"
        if not isinstance(spec, Mapping):
            raise SweepError(f"{where}: expected a mapping; got a {type(spec).__name__}")
    spec = {str(k): v for k, v in spec.items()}
    unknown = [k for k in spec if k not in SPEC_KEYS]
    if unknown:
        raise SweepError(f"{where}: unknown key {unknown[0]!r}{_hint(unknown[0], SPEC_KEYS)} "
                         f"(keys: {', '.join(SPEC_KEYS)})")
    target = _resolve_target(spec, notebook_dir, html, where)
    defaults = target.defaults()
    label = f"{'problem' if target.kind != 'notebook' else 'notebook'} {target.name!r}"

    fixed = _mapping(spec, "fixed", where)
    grid = _mapping(spec, "grid", where)
    points = spec.get("points")
    if "grid" not in spec and points is None:
        raise SweepError(f"{where}: no points: give grid: (lists of values) and/or points: (a list of mappings)")
    if "grid" in spec and not grid:
        raise SweepError(f"{where}: the grid is empty: give each swept parameter a list of values")
    for name, values in grid.items():
        if not isinstance(values, list):
            raise SweepError(f"{where}: grid parameter {name!r} must be a list of values; got {values!r} "
                             "(a single value goes under fixed:)")
        if not values:
            raise SweepError(f"{where}: grid parameter {name!r} has no values: the grid is empty")
    if points is not None:
        if not isinstance(points, list) or not points:
            raise SweepError(f"{where}: points: must be a non-empty list of mappings; got {points!r}")
        for i, point in enumerate(points, start=1):
            if not isinstance(point, dict):
                raise SweepError(f"{where}: point {i} of points: must be a mapping of parameter: value; "
                                 f"got {point!r}")
    listed = [{str(k): v for k, v in p.items()} for p in (points or [{}])]

    # every name must be the target's, and given in one place only
    places = [("fixed", fixed), ("grid", grid)] + [(f"point {i}", p) for i, p in enumerate(listed, 1)]
    own = [k for k in defaults]
    for place, values in places:
        for name in values:
            if name == "output_dir":
                raise SweepError(f"{where}: output_dir is set by the sweep (one folder per point); use -o")
            if name not in defaults:
                hint = _hint(name, own) or f" (its parameters: {', '.join(own)})"
                raise SweepError(f"{where}: {place}: {label} has no parameter {name!r}{hint}")
    for name in fixed:
        if name in grid:
            raise SweepError(f"{where}: parameter {name!r} is both fixed and in the grid")
    for i, point in enumerate(listed, 1):
        for name in point:
            if name in fixed or name in grid:
                raise SweepError(f"{where}: point {i} sets {name!r}, which is also "
                                 f"{'fixed' if name in fixed else 'in the grid'}")

    count = len(listed) * math.prod(len(v) for v in grid.values())
    if count > MAX_POINTS:
        raise SweepError(f"{where}: {count} points; at most {MAX_POINTS} (a typo in the grid?)")
    swept = list(dict.fromkeys([*(k for p in listed for k in p), *grid]))
    expanded: list[Point] = []
    for point in listed:
        for combination in itertools.product(*grid.values()):
            given = {**fixed, **point, **dict(zip(grid, combination))}
            given = {k: _normalised(v, defaults[k]) for k, v in given.items()}
            expanded.append(Point(len(expanded) + 1, given, target.values(given)))

    _check_points(target, expanded, swept, f"{where}: {label}")
    return Sweep(target, expanded, swept, fixed, spec, where)


def _check_points(target: Target, points: list[Point], swept: list[str], where: str) -> None:
    """Each point checked by its target; one SweepError listing up to three problems."""
    problems: dict[str, list[Point]] = {}
    for point in points:
        try:
            target.check(dict(point.values))
        except (ValueError, TypeError) as exc:
            problems.setdefault(one_line(exc), []).append(point)
    if problems:
        shown = []
        for message, bad in list(problems.items())[:3]:
            more = f" (and {len(bad) - 1} more points)" if len(bad) > 1 else ""
            shown.append(f"point {bad[0].index} of {len(points)} ({describe_point(bad[0].given, swept)}): "
                         f"{message}{more}")
        others = sum(len(b) for b in list(problems.values())[3:])
        tail = f"; and {others} more points with other problems" if others else ""
        raise SweepError(f"{where}: " + "; ".join(shown) + tail)
