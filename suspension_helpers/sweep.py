"""Parameter sweeps on dask.distributed: GA problems or notebooks over a grid or a list of points.

    python -m suspension_helpers.sweep SPEC.yaml [-o OUTPUT_DIR] [-j WORKERS]
        [--scheduler ADDRESS] [--connect-timeout S] [--no-html] [-q] [--dry-run]
    python -m suspension_helpers.sweep --list-problems

In Python: ``run_sweep(spec, output_dir, ...)`` returns the results as a pandas DataFrame,
one row per point. A spec (a YAML file, or the same as a mapping) names what each point
computes, then the points::

    problem: qc_cb            # a GA problem of PROBLEMS (--list-problems; qc_random and
                              # fc_random: on an ISO 8608 road_class at random_speed) ...
    # notebook: 03            # ... or a notebook, by number or name: one papermill run a point
    fixed:                    # the same for every point
      population_size: 30
      generations: 10
    grid:                     # the cartesian product of these lists ...
      seed: [1, 2, 3, 4]
      road_speed: [2.5, 5.0]
    points:                   # ... and/or a list of points (with a grid: each at every grid point)
      - {vehicle: {}}
      - {vehicle: {ms: 300.0}}

Parameter names are the notebooks' (``road_speed``, ``population_size``, ``vehicle``, ...),
and every point is checked before anything runs the way the notebooks check theirs
(:func:`suspension_helpers.inputs.check_parameters`, then the objective's constructor; a
notebook's parameters against its parameters cell as the study runner does): an unknown
problem, notebook or parameter, an empty grid, a value out of range or of the wrong type, or
a point given twice is a :class:`SweepError` naming it (exit status 2).

A GA point runs the GA on its problem and evaluates the optimum with
:func:`suspension_helpers.metrics.compare_designs`. Its row: the swept parameters, ``status``
(``ok``, ``failed``, or ``not run`` after a Ctrl-C), ``J``, the headline metrics
(:data:`METRICS`), the optimum's variables, the GA's generations, evaluations and stop reason,
``seconds`` (the point's run time in its worker), ``error``, ``cached`` (taken from an earlier
run) and ``key``. A notebook point runs the notebook through the study runner
(:func:`suspension_helpers.study.run_notebook`) into ``OUTPUT_DIR/runs/<key>/<name>/``; its row
holds its results.json headline and the path of its report.

Resumable. Each finished point is stored as ``OUTPUT_DIR/points/<key>.json``; the key hashes
what the point computes, its parameters (defaults filled in) and the code version
(:func:`code_version`: the package's source files, the vehicle table, numpy's and scipy's
versions; a notebook's own file too). A stored ``ok`` point is never computed again, so
running the same spec again does no work and starts no cluster. A failed point is stored
with its error, reported, and retried on the next run, while the other points go on. A
worker process killed mid-sweep loses no finished point (each is stored as soon as it is
done, by its worker when the output folder is on the worker's file system and by the
client), and dask runs the killed point again on another worker.

Engine: a ``distributed.LocalCluster`` of one single-thread worker process per core (``-j``
to choose), or ``--scheduler ADDRESS`` for a running cluster (an unreachable address is an
error within ``--connect-timeout`` seconds). The local workers keep their temporary folders in
``OUTPUT_DIR/.dask-scratch`` (``engine.local_client``'s *scratch*), removed when the sweep
ends. Workers of a running cluster must have this
package installed at the same code version (a point computed by a worker whose code
differs fails, naming both versions), and notebook sweeps need the output folder on a file
system they share. The engine itself (the cluster, the calls, Ctrl-C) is
:mod:`suspension_helpers.engine`, which the study runner's ``-j`` uses too.

Outputs in OUTPUT_DIR (default ``output/sweeps/<spec name>/``): ``points/``, ``results.csv``
(and ``results.parquet`` if pyarrow is installed), ``summary.html`` (counts, the fixed
parameters, J and the headline metrics against each swept parameter, min/median/max over
the other parameters, every point as a dot, the failed points and the whole table; PNGs
embedded, no scripts) and ``spec.yaml`` (the spec as read).
"""

from __future__ import annotations

import argparse
import base64
import contextlib
import dataclasses
import datetime as _dt
import hashlib
import io
import itertools
import json
import math
import os
import secrets
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from html import escape
from pathlib import Path
from typing import Any

import yaml

from suspension_helpers import study, study_pages
from suspension_helpers.engine import (CONNECT_TIMEOUT, INTERRUPTED, STOP, ClusterError, Lost, check_workers,
                                       default_workers, local_client, one_line, remote_client, run_calls)
from suspension_helpers.ga import OPTIMISER_TIME
from suspension_helpers.study import StudyError

PACKAGE_DIR = Path(__file__).resolve().parent
POINTS_DIR = "points"
RUNS_DIR = "runs"
MAX_POINTS = 100_000    # a bigger grid is more likely a typo than a plan
METRICS = ("a_w", "peak_sprung_acc", "peak_travel", "peak_tyre_deflection")


class SweepError(Exception):
    """A spec, an option or a cluster address that cannot be used: nothing was run."""


# --------------------------------------------------------------------------
# the cluster a sweep runs on (suspension_helpers.engine)
# --------------------------------------------------------------------------
def _check_workers(workers: Any) -> int:
    try:
        return check_workers(workers)
    except ClusterError as exc:
        raise SweepError(str(exc)) from None


@contextlib.contextmanager
def _client_for(workers=None, scheduler=None, client=None, timeout=CONNECT_TIMEOUT, scratch=None):
    """The given client, one of the running scheduler, or one of a new LocalCluster (its
    workers' temporary files in *scratch*); a scheduler that cannot be reached is a
    SweepError (nothing ran)."""
    if client is not None:
        yield client
    elif scheduler:
        try:
            connected = remote_client(scheduler, timeout)
        except ClusterError as exc:
            raise SweepError(str(exc)) from None
        with connected:
            yield connected
    else:
        with local_client(workers, scratch=scratch) as local:
            yield local


# --------------------------------------------------------------------------
# what a point computes: GA problems and notebooks
# --------------------------------------------------------------------------
class Target:
    """What each point of a sweep computes. Subclasses define:

    * ``kind`` (``"ga"``, ``"notebook"``), ``name`` and ``description``;
    * :meth:`defaults`: every parameter a point may set, with its default;
    * :meth:`values`: what a point computes with, from the values the spec gives (by
      default those with the defaults filled in: they make the point's key);
    * :meth:`check`: raise ValueError naming the parameter if a point's values are wrong;
    * :meth:`identity`: what, besides the parameters and the code version, the result depends on;
    * :meth:`solve`: compute a point (in a worker), return its result fields;
    * ``metrics``: the result fields to plot (None: every numeric one).
    """

    kind = "target"
    name = ""
    description = ""
    metrics: tuple[str, ...] | None = None

    def defaults(self) -> dict[str, Any]:
        raise NotImplementedError

    def values(self, given: Mapping[str, Any]) -> dict[str, Any]:
        return {**self.defaults(), **given}

    def check(self, values: dict[str, Any]) -> None:
        """Raise ValueError if a point of these :meth:`values` cannot be computed."""

    def identity(self) -> dict[str, Any]:
        return {"kind": self.kind, "name": self.name}

    def solve(self, values: dict[str, Any], out_dir: Path, key: str, stop: str | None) -> dict[str, Any]:
        raise NotImplementedError


def _declared(*names) -> dict[str, Any]:
    """The notebooks' defaults of ``names`` (declarations.PARAMETERS)."""
    from suspension_helpers.declarations import PARAMETERS

    return {name: PARAMETERS[name].default for name in names}


# notebook parameters every GA problem takes, with the notebooks' defaults
_GA_DEFAULTS = _declared("seed", "population_size", "generations", "elite_count",
                         "crossover_fraction", "log_genes", "polish", "polish_evaluations")
_ROAD_DEFAULTS = _declared("road_height", "road_length", "road_speed", "road_spacing", "road_start",
                           "road_shape", "horizon", "dt")
_FULL_CAR_DEFAULTS = _declared("left_right_delay", "rear_spring")
# the objectives' own options (variant and the options it sets are the objectives')
_CB_DEFAULTS = {**_declared("alpha", "comfort", "wheel_constraint", "bounds"), "variant": "printed",
                "frequencies": None}
_LQR_DEFAULTS = {**_declared("lqr_weights", "bounds"), "variant": "printed", "cost_horizon": None}
# what inputs.check_parameters builds and checks (the rest goes to the objective)
_CHECKED = (set(_GA_DEFAULTS) | set(_ROAD_DEFAULTS) | set(_FULL_CAR_DEFAULTS)
            | {"vehicle", "alpha", "comfort", "wheel_constraint", "frequencies", "cost_horizon"})


def _check_seed(seed: Any) -> None:
    """A sweep's seed is an int: a stored point must be reproducible (GAOptions takes None)."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 32:
        raise ValueError(f"parameter 'seed' must be an integer in [0, {2 ** 32 - 1}] (a stored point "
                         f"must be reproducible); got {seed!r}")


class GAProblem(Target):
    """A GA run on an objective of :mod:`suspension_helpers.objectives`.

    ``model`` is the car of :func:`~suspension_helpers.inputs.check_parameters` (``"quarter"``
    or ``"full"``), ``options`` the objective's own parameters with their defaults, and
    ``objective(inputs, values)`` builds the objective from the checked inputs and the point's
    values (its constructor checks its own options).
    """

    kind = "ga"
    metrics = ("J", "penalty") + METRICS

    def __init__(self, name: str, description: str, model: str,
                 objective: Callable[[Any, dict], Any], options: Mapping[str, Any] | None = None):
        self.name, self.description, self.model = name, description, model
        self.objective = objective
        self.options = dict(options or {})

    def defaults(self) -> dict[str, Any]:
        full = _FULL_CAR_DEFAULTS if self.model == "full" else {}
        return {**_GA_DEFAULTS, **_ROAD_DEFAULTS, **full, "vehicle": {}, **self.options}

    def identity(self) -> dict[str, Any]:
        return {"kind": self.kind, "problem": self.name}

    def build(self, values: dict[str, Any]):
        """``(inputs, objective)`` of a point, each value checked by its owner."""
        from suspension_helpers.inputs import check_parameters

        _check_seed(values["seed"])
        inputs = check_parameters({k: v for k, v in values.items() if k in _CHECKED}, model=self.model)
        return inputs, self.objective(inputs, values)

    def check(self, values: dict[str, Any]) -> None:
        self.build(values)

    def solve(self, values: dict[str, Any], out_dir: Path, key: str, stop: str | None) -> dict[str, Any]:
        from suspension_helpers.metrics import compare_designs

        inputs, objective = self.build(values)
        with STOP.interruptible(stop):
            run = objective.optimise(inputs.ga, log_gains=inputs.log_genes)
            optimum = objective.as_dict(run.x)
            table = compare_designs(objective, {"optimum": optimum})
        row = table.iloc[0]
        evaluation = objective.evaluate(run.x)
        # the constraint part of J (J - f): zero when the optimum meets every limit
        fields: dict[str, Any] = {"J": float(run.fun),
                                  "penalty": float(evaluation.J[0] - evaluation.f[0])}
        for metric in METRICS:  # the full car's per corner: the largest corner
            if metric in table.columns:
                fields[metric] = float(row[metric])
            else:
                corners = [c for c in table.columns if c.startswith(f"{metric}_")]
                fields[metric] = float(row[corners].max()) if corners else float("nan")
        fields.update({"stable": bool(row["stable"]), "generations": int(run.n_generations),
                       "evaluations": int(run.n_evaluations), "stop_reason": run.stop_reason,
                       "optimum": optimum})
        return fields


def _variables(values: dict[str, Any], default: tuple[str, ...]) -> tuple[str, ...]:
    variables = values.get("variables", default)
    if not isinstance(variables, (list, tuple)) or not all(isinstance(v, str) for v in variables):
        raise ValueError(f"parameter 'variables' must be a list of names from {list(default)}; got {variables!r}")
    return tuple(variables)


def _qc_cb(P, v):
    from suspension_helpers.objectives import QuarterCarCB

    return QuarterCarCB(_variables(v, QuarterCarCB.allowed), P.params, P.road, alpha=v["alpha"],
                        variant=v["variant"], comfort=v["comfort"], frequencies=v["frequencies"],
                        wheel_constraint=v["wheel_constraint"], bounds=v["bounds"])


def _fc_cb(P, v):
    from suspension_helpers.objectives import FullCarCB

    return FullCarCB(_variables(v, FullCarCB.allowed), P.params, P.road, alpha=v["alpha"],
                     variant=v["variant"], comfort=v["comfort"], frequencies=v["frequencies"],
                     wheel_constraint=v["wheel_constraint"], bounds=v["bounds"])


def _qc_lqr(P, v):
    from suspension_helpers.objectives import QuarterCarLQR

    return QuarterCarLQR(P.params, P.road, weights=v["lqr_weights"], bounds=v["bounds"],
                         variant=v["variant"], cost_horizon=v["cost_horizon"])


def _fc_lqr(P, v):
    from suspension_helpers.objectives import FullCarLQR

    return FullCarLQR(P.params, P.road, weights=v["lqr_weights"], bounds=v["bounds"],
                      variant=v["variant"], cost_horizon=v["cost_horizon"])


class RandomRoadProblem(GAProblem):
    """A GA run on a random-road objective (``random_roads.QuarterCarRandomRoad`` or
    ``FullCarRandomRoad``: the exact stationary a_w under RMS tyre-load and travel limits) on
    the ISO 8608 class ``road_class`` at ``random_speed`` (notebook 08's names). The bump's
    parameters are not its own; the optimum's metrics are its exact RMS values (the worst
    corner on the full car) and the share of time the travel exceeds 0.127 m."""

    metrics = ("J", "a_w", "rms_tyre_load", "rms_travel", "travel_exceedance")

    def defaults(self) -> dict[str, Any]:
        full = {"rear_spring": "3800"} if self.model == "full" else {}
        return {**_GA_DEFAULTS, **full, "vehicle": {}, **self.options}

    def solve(self, values: dict[str, Any], out_dir: Path, key: str, stop: str | None) -> dict[str, Any]:
        from suspension_helpers.random_roads import stationary_response

        inputs, objective = self.build(values)
        with STOP.interruptible(stop):
            run = objective.optimise(inputs.ga, log_gains=inputs.log_genes)
        r = stationary_response(objective.system(run.x[None]), objective.road_class, objective.speed,
                                **objective._road_options())
        return {"J": float(run.fun), "a_w": float(r.a_w[0]), "rms_tyre_load": float(r.tyre_load[0].max()),
                "rms_travel": float(r.travel[0].max()), "travel_exceedance": float(r.travel_exceedance[0].max()),
                "stable": bool(r.stable[0]), "generations": int(run.n_generations),
                "evaluations": int(run.n_evaluations), "stop_reason": run.stop_reason,
                "optimum": objective.as_dict(run.x)}


def _random_road(cls, P, v, **options):
    """A random-road objective of the point's values; the road's two checked first, so that
    an error names them as the spec does (``random_speed``, not the objective's ``speed``)."""
    from suspension_helpers.random_roads import check_class, check_speed

    check_class(v["road_class"]), check_speed(v["random_speed"], "random_speed")
    return cls(_variables(v, cls.allowed), P.params, road_class=v["road_class"], speed=v["random_speed"],
               alpha=v["alpha"], bounds=v["bounds"], **options)


def _qc_random(P, v):
    from suspension_helpers.random_roads import QuarterCarRandomRoad

    return _random_road(QuarterCarRandomRoad, P, v)


def _fc_random(P, v):
    from suspension_helpers.random_roads import FullCarRandomRoad

    return _random_road(FullCarRandomRoad, P, v, coherence=v["coherence"])


_RANDOM_DEFAULTS = _declared("road_class", "random_speed", "alpha", "bounds")
_QC_VARIABLES = ["ks", "cs", "kp", "ki", "kd"]
_FC_VARIABLES = ["ksf", "ksr", "csf", "csr"] + [f"{g}_{c}" for c in ("fl", "fr", "rl", "rr")
                                               for g in ("kp", "ki", "kd")]

# The GA problems a spec can name. A new one is one entry: a model, an objective builder
# and the objective's own parameters with their defaults.
PROBLEMS: dict[str, Target] = {
    "qc_cb": GAProblem("qc_cb", "quarter car, GA-CB (objectives.QuarterCarCB) over ks, cs, kp, ki, kd",
                       "quarter", _qc_cb, {**_CB_DEFAULTS, "variables": _QC_VARIABLES}),
    "qc_lqr": GAProblem("qc_lqr", "quarter car, GA-LQR (objectives.QuarterCarLQR) over kp, ki, kd",
                        "quarter", _qc_lqr, dict(_LQR_DEFAULTS)),
    "fc_cb": GAProblem("fc_cb", "full car, GA-CB (objectives.FullCarCB) over springs, dampers and 12 gains",
                       "full", _fc_cb, {**_CB_DEFAULTS, "variables": _FC_VARIABLES}),
    "fc_lqr": GAProblem("fc_lqr", "full car, GA-LQR (objectives.FullCarLQR) over the 12 PID gains",
                        "full", _fc_lqr, dict(_LQR_DEFAULTS)),
    "qc_random": RandomRoadProblem(
        "qc_random", "quarter car on an ISO 8608 road (random_roads.QuarterCarRandomRoad: exact a_w "
        "under RMS tyre-load and travel limits) over ks, cs, kp, ki, kd", "quarter", _qc_random,
        {**_RANDOM_DEFAULTS, "variables": _QC_VARIABLES}),
    "fc_random": RandomRoadProblem(
        "fc_random", "full car on an ISO 8608 road (random_roads.FullCarRandomRoad: exact heave a_w, "
        "worst corner's RMS tyre load and travel) over the springs and dampers", "full", _fc_random,
        {**_RANDOM_DEFAULTS, "coherence": "independent", "variables": ["ksf", "ksr", "csf", "csr"]}),
}


class NotebookTarget(Target):
    """One papermill run of a study notebook a point (:func:`study.run_notebook`)."""

    kind = "notebook"

    def __init__(self, notebook: study.Notebook, html: bool = True):
        self.notebook = notebook
        self.name = notebook.name
        self.description = f"notebook {notebook.name} ({notebook.path})"
        self.html = html
        self.digest = hashlib.sha256(notebook.path.read_bytes()).hexdigest()
        self.environment = study.runner_environment()  # for the kernels the workers start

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
        notebook's check cell will (both as ``study -p``: :func:`study.check_parameter`,
        :func:`study.check_inputs`)."""
        for name, value in values.items():
            value, problem = study.check_parameter(self.notebook, name, value)
            if problem:
                raise ValueError(f"parameter {name!r} {problem}; got {value!r}")
        problem = study.check_inputs(self.notebook, values)
        if problem:
            raise ValueError(problem)

    def solve(self, values: dict[str, Any], out_dir: Path, key: str, stop: str | None) -> dict[str, Any]:
        if not out_dir.is_dir():
            raise RuntimeError(f"the sweep's output folder {out_dir} is not on this worker's file system "
                               "(a notebook sweep needs one that every worker shares)")
        root = out_dir / RUNS_DIR / key
        root.mkdir(parents=True, exist_ok=True)
        try:
            with study.environment_variables(self.environment):
                run = study.run_notebook(self.notebook, values, root, html=self.html, quiet=True, stop=stop)
        finally:
            study.close_thread_event_loop()
        status = "interrupted" if run.interrupted else run.status
        error = run.error and (f"{run.error} in {run.cell}" if run.cell else run.error)
        report = run.paths.get("html") or run.paths.get("notebook")
        return {"status": status, "error": error, "headline": run.headline or {},
                "report": Path(report).relative_to(out_dir).as_posix() if report else None}


# --------------------------------------------------------------------------
# the spec
# --------------------------------------------------------------------------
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
    data = study.read_yaml_file(path, "spec", SweepError)
    if not isinstance(data, dict):
        raise SweepError(f"spec {path}: expected a mapping with problem: or notebook:, and grid: "
                         f"or points:; got {'nothing' if data is None else 'a ' + type(data).__name__}")
    return data


def _hint(word: str, known: Sequence[str]) -> str:
    match = study.did_you_mean(word, known)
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


def _describe(given: Mapping[str, Any], names: Sequence[str]) -> str:
    """``seed=3, road_speed=5.0``: a point by its swept values."""
    shown = [f"{k}={_text(given[k])}" for k in names if k in given]
    return ", ".join(shown) or "no swept parameters"


def _text(value: Any) -> str:
    """A value as a table cell: mappings and lists as JSON, the rest as str."""
    if isinstance(value, (dict, list, tuple)):
        return json.dumps(value, sort_keys=True)
    return str(value)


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
        available = study.discover_notebooks(notebook_dir)
        chosen = study.select_notebooks(available, [str(spec["notebook"])])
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
            shown.append(f"point {bad[0].index} of {len(points)} ({_describe(bad[0].given, swept)}): "
                         f"{message}{more}")
        others = sum(len(b) for b in list(problems.values())[3:])
        tail = f"; and {others} more points with other problems" if others else ""
        raise SweepError(f"{where}: " + "; ".join(shown) + tail)


# --------------------------------------------------------------------------
# storage: one file per finished point
# --------------------------------------------------------------------------
def code_version() -> str:
    """A hash of what a GA point's result depends on besides its parameters: the package's
    source files, the vehicle table, and numpy's and scipy's versions."""
    import numpy
    import scipy

    digest = hashlib.sha256()
    files = sorted(PACKAGE_DIR.glob("*.py")) + [PACKAGE_DIR.parent / "data" / "vehicle_parameters.csv"]
    for path in files:
        if path.is_file():
            digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    digest.update(f"numpy {numpy.__version__} scipy {scipy.__version__}".encode())
    return digest.hexdigest()[:16]


def git_describe() -> str | None:
    """``git describe --always --dirty`` of the package's repository, if there is one."""
    try:
        done = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=PACKAGE_DIR,
                              capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() or None if done.returncode == 0 else None


def point_key(target: Target, values: Mapping[str, Any], code: str) -> str:
    """The name a point is stored under: a hash of its target, parameters and code version."""
    text = json.dumps({"target": target.identity(), "parameters": values, "code": code},
                      sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def read_point(path: Path) -> dict[str, Any] | None:
    """A stored point, or None if there is none (or it is unreadable: computed again)."""
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and record.get("status") in ("ok", "failed") else None


def write_point(path: Path, record: Mapping[str, Any]) -> None:
    """Store a point whole (through a temporary file)."""
    temporary = path.with_name(f".{path.name}.{secrets.token_hex(4)}.writing")
    temporary.write_text(json.dumps(record, indent=1, default=_json_default) + "\n",
                         encoding="utf-8")
    os.replace(temporary, path)


def _json_default(value: Any) -> Any:
    if isinstance(value, Path):
        return str(value)
    if hasattr(value, "item"):  # numpy scalars
        return value.item()
    return str(value)


def _compute_point(target: Target, values: dict[str, Any], key: str, out_dir: Path, code: str,
                   git: str | None = None, stop: str | None = None) -> dict[str, Any]:
    """Compute one point in a worker and return its record; stored there too when the
    output folder is on this worker's file system. A point stored ok already (its worker
    died after finishing it, and dask runs it again) is returned as stored."""
    path = out_dir / POINTS_DIR / f"{key}.json"
    if path.parent.is_dir():
        stored = read_point(path)
        if stored is not None and stored["status"] == "ok":
            return stored
    record: dict[str, Any] = {"key": key, "target": target.identity(), "parameters": values,
                              "code_version": code, "git": git, "host": socket.gethostname(),
                              "pid": os.getpid()}
    start, spent = time.perf_counter(), OPTIMISER_TIME["seconds"]
    try:
        mine = _worker_code_version()
        if mine != code:
            raise RuntimeError(f"this worker runs code version {mine}, the sweep {code}: "
                               "install the same suspension_helpers on every worker")
        result = target.solve(values, out_dir, key, stop)
        record.update(status=result.pop("status", "ok"), error=result.pop("error", None), result=result)
    except KeyboardInterrupt:
        record.update(status="interrupted", error=INTERRUPTED, result={})
    except Exception as exc:  # noqa: BLE001 - a failed point is reported, the others go on
        record.update(status="failed", error=f"{type(exc).__name__}: {one_line(exc)}", result={})
    record["seconds"] = time.perf_counter() - start
    record["optimiser_seconds"] = OPTIMISER_TIME["seconds"] - spent
    record["finished"] = _utc_now()
    if record["status"] in ("ok", "failed") and path.parent.is_dir():
        with contextlib.suppress(OSError):
            write_point(path, record)
    return record


_CODE_VERSION: list[str] = []


def _worker_code_version() -> str:
    """:func:`code_version` as it was when this process first computed a point (the code it
    has loaded, not what may have been edited on disk since)."""
    if not _CODE_VERSION:
        _CODE_VERSION.append(code_version())
    return _CODE_VERSION[0]


def _utc_now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


# --------------------------------------------------------------------------
# running a sweep
# --------------------------------------------------------------------------
def default_output_dir(spec: Any) -> Path | None:
    """``output/sweeps/<spec file name>/`` in the repository, for a spec given as a file."""
    if isinstance(spec, (str, Path)):
        return study.REPO_ROOT / "output" / "sweeps" / Path(spec).stem
    return None


def _prepare(out_dir: Path) -> None:
    try:
        study.prepare_output_root(out_dir)
        (out_dir / POINTS_DIR).mkdir(exist_ok=True)
    except StudyError as exc:
        raise SweepError(str(exc)) from None
    except OSError as exc:
        raise SweepError(f"cannot create {out_dir / POINTS_DIR}: {one_line(exc)}") from None


def run_sweep(
    spec: Mapping[str, Any] | str | Path,
    output_dir: Path | str | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    connect_timeout: float = CONNECT_TIMEOUT,
    html: bool = True,
    quiet: bool = False,
    notebook_dir: Path | str | None = None,
):
    """Run every point of *spec* not stored already and return the table (a DataFrame, one row
    per point in the spec's order); also writes results.csv, summary.html and spec.yaml.

    *output_dir*: default ``output/sweeps/<spec name>/`` for a spec file (needed for a
    mapping). The points run on *client* if given, else on the scheduler at *scheduler*,
    else on a new LocalCluster of *workers* single-thread processes (default: one per core),
    which is started only if some point is to be computed. *html*: render notebook points'
    reports. Raises SweepError before anything runs (see the module docstring); on Ctrl-C the
    finished points are stored, the table and summary are written for them, and
    KeyboardInterrupt is raised.
    """
    sweep = parse_spec(spec, notebook_dir=notebook_dir, html=html)
    if output_dir is None:
        output_dir = default_output_dir(spec)
        if output_dir is None:
            raise SweepError("output_dir is needed for a spec given as a mapping")
    if client is None and not scheduler:
        _check_workers(workers)
    if not (isinstance(connect_timeout, (int, float)) and not isinstance(connect_timeout, bool)
            and 0 < connect_timeout <= 3600):
        raise SweepError(f"connect_timeout must be a number of seconds in (0, 3600]; got {connect_timeout!r}")
    out_dir = Path(output_dir).resolve()
    _prepare(out_dir)

    code = code_version()
    for point in sweep.points:
        point.key = point_key(sweep.target, point.values, code)
    seen: dict[str, Point] = {}
    for point in sweep.points:
        if point.key in seen:
            raise SweepError(f"{sweep.source}: points {seen[point.key].index} and {point.index} are the same "
                             f"({_describe(point.given, sweep.swept)})")
        seen[point.key] = point

    records: dict[str, dict[str, Any]] = {}
    cached: set[str] = set()
    for point in sweep.points:
        stored = read_point(out_dir / POINTS_DIR / f"{point.key}.json")
        if stored is not None and stored["status"] == "ok":
            records[point.key] = stored
            cached.add(point.key)
    todo = [p for p in sweep.points if p.key not in records]

    interrupted = False
    if todo:
        if client is None and not scheduler:  # no more local workers than points to run
            workers = min(_check_workers(workers), len(todo))
        # a local cluster's scratch in the sweep's folder, not /tmp/dask-scratch-space
        scratch = out_dir / study.DASK_SCRATCH
        with _client_for(workers, scheduler, client, connect_timeout, scratch) as connected:  # SweepError: nothing ran
            try:
                _compute(sweep, todo, records, out_dir, code, connected, quiet, len(cached),
                         where=_where(workers, scheduler, client))
            except KeyboardInterrupt:
                interrupted = True
    elif not quiet:
        print(f"sweep: all {len(sweep.points)} points are stored in {out_dir / POINTS_DIR}; nothing to run",
              flush=True)
    (out_dir / "spec.yaml").write_text(yaml.safe_dump(_plain(sweep.spec), sort_keys=False), encoding="utf-8")
    table = results_table(sweep, records, cached, out_dir)
    write_outputs(sweep, table, out_dir, code)
    if interrupted:
        raise KeyboardInterrupt
    if not quiet or any(table["status"] != "ok"):
        counts = table["status"].value_counts()
        summary = ", ".join(f"{n} {status}" for status, n in counts.items())
        print(f"{len(table)} points: {summary}; table {out_dir / 'results.csv'}, summary "
              f"{out_dir / 'summary.html'}", flush=True)
    return table


def _plain(value: Any) -> Any:
    """*value* with only YAML's plain types (for spec.yaml)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value if value is None or isinstance(value, (bool, int, float, str)) else str(value)


def _where(workers, scheduler, client) -> str:
    if client is not None:
        return "the given cluster"
    return f"the scheduler at {scheduler}" if scheduler else f"{_check_workers(workers)} local workers"


def _compute(sweep: Sweep, todo: list[Point], records: dict, out_dir: Path, code: str, client,
             quiet: bool, n_cached: int, where: str) -> None:
    """Run the points of *todo* on *client*, storing each as it finishes."""
    if not quiet:
        print(f"sweep: {len(sweep.points)} points, {n_cached} stored, {len(todo)} to run on {where}", flush=True)
    git = git_describe()
    done = 0

    def finished(point: Point, record: Any) -> None:
        nonlocal done
        if isinstance(record, Lost):
            status = "interrupted" if record.error == INTERRUPTED else "failed"
            record = {"key": point.key, "target": sweep.target.identity(), "parameters": point.values,
                      "code_version": code, "git": git, "status": status, "error": record.error,
                      "result": {}, "seconds": float("nan"), "finished": _utc_now()}
        if record["status"] not in ("ok", "failed"):
            return  # interrupted: not stored, not counted
        path = out_dir / POINTS_DIR / f"{point.key}.json"
        stored = read_point(path)
        if stored is None or stored.get("finished") != record.get("finished"):
            write_point(path, record)
        records[point.key] = record
        OPTIMISER_TIME["seconds_on_workers"] += record.get("optimiser_seconds", 0.0)
        done += 1
        label = f"[{done}/{len(todo)}] {_describe(point.given, sweep.swept)}"
        if record["status"] == "ok":
            if not quiet:
                score = record["result"].get("J")
                extra = f", J = {score:.6g}" if isinstance(score, (int, float)) else ""
                print(f"{label}: ok in {record['seconds']:.1f} s{extra}", flush=True)
        else:
            print(f"{label}: FAILED: {record['error']}", flush=True)

    calls = [(point, _compute_point, (sweep.target, point.values, point.key, out_dir, code, git))
             for point in todo]
    run_calls(client, calls, finished)


# --------------------------------------------------------------------------
# the table and the summary
# --------------------------------------------------------------------------
def results_table(sweep: Sweep, records: Mapping[str, dict], cached: set[str], out_dir: Path):
    """One row per point, in the spec's order (see the module docstring for the columns)."""
    import pandas as pd

    rows = []
    for point in sweep.points:
        row: dict[str, Any] = {}
        for name in sweep.swept:
            value = point.given.get(name, point.values.get(name))
            row[name] = _text(value) if isinstance(value, (dict, list, tuple)) or value is None else value
        record = records.get(point.key)
        row["status"] = record["status"] if record else "not run"
        result = dict(record.get("result") or {}) if record else {}
        if sweep.target.kind == "notebook":
            for label, value in (result.pop("headline", None) or {}).items():
                column = label if label not in row else f"headline: {label}"
                row[column] = _text(value) if isinstance(value, (dict, list, tuple)) else value
            row["report"] = result.pop("report", None)
        else:
            optimum = result.pop("optimum", None) or {}
            for name in sweep.target.metrics:
                row[name] = result.pop(name, float("nan"))
            row.update(optimum)
            row.update(result)
        row["seconds"] = record.get("seconds", float("nan")) if record else float("nan")
        row["error"] = record.get("error") if record else None
        row["cached"] = point.key in cached
        row["key"] = point.key
        rows.append(row)
    return pd.DataFrame(rows)


def write_outputs(sweep: Sweep, table, out_dir: Path, code: str) -> None:
    """results.csv, results.parquet (only if pyarrow is installed) and summary.html."""
    import importlib.util

    table.to_csv(out_dir / "results.csv", index=False)
    if importlib.util.find_spec("pyarrow") is not None:  # pragma: no cover - not installed here
        table.to_parquet(out_dir / "results.parquet", index=False)
    study_pages.write_text_whole(out_dir / "summary.html", summary_html(sweep, table, code))


def _metric_columns(sweep: Sweep, table) -> list[str]:
    import pandas as pd

    ok = table[table["status"] == "ok"]
    if sweep.target.metrics is not None:
        return [m for m in sweep.target.metrics if m in table.columns]
    skip = set(sweep.swept) | {"status", "seconds", "error", "cached", "key", "report"}
    return [c for c in table.columns if c not in skip and len(ok)
            and pd.api.types.is_numeric_dtype(ok[c]) and not pd.api.types.is_bool_dtype(ok[c])][:8]


def _figure_png(table, parameter: str, metrics: Sequence[str]) -> str:
    """A PNG (base64) of each metric against *parameter*: every point as a dot, min-max bars
    and the median over the other parameters (seeds, ...) at each value."""
    import numpy as np
    import pandas as pd
    from matplotlib.figure import Figure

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
            ax.set_xticks(range(len(values)), [_text(v)[:24] for v in values], rotation=20, fontsize=7)
        ax.set_xlabel(parameter)
        ax.set_title(metric, fontsize=10)
        if i == 0:
            ax.legend(fontsize=7)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def summary_html(sweep: Sweep, table, code: str) -> str:
    """The sweep's summary page: self-contained (embedded PNGs, no scripts)."""
    metrics = _metric_columns(sweep, table)
    ok = table[table["status"] == "ok"]
    counts = ", ".join(f"{n} {status}" for status, n in table["status"].value_counts().items())
    parts = [f"<p>{escape(sweep.target.description)}. {len(table)} points: {escape(counts)}. "
             f"Code version {escape(code)}; generated {escape(_utc_now())} (UTC) by "
             f"<code>python -m suspension_helpers.sweep</code>.</p>"]
    if sweep.spec.get("description"):
        parts.append(f"<p>{escape(str(sweep.spec['description']))}</p>")
    fixed = sweep.fixed or {}
    parts.append("<h2>Fixed parameters</h2>" + ("<ul>" + "".join(
        f"<li><code>{escape(k)}</code> = {escape(_text(v))}</li>" for k, v in fixed.items()) + "</ul>"
        if fixed else "<p>none (the problem's defaults)</p>"))
    plotted = [p for p in sweep.swept if p != "seed" and ok[p].nunique() > 1] if len(ok) else []
    parts.append("<h2>Results against each swept parameter</h2>")
    if not plotted or not metrics:
        parts.append("<p>Nothing to plot: no swept parameter (other than the seed) takes two values "
                     "among the points that finished.</p>")
    for parameter in plotted:
        png = _figure_png(table, parameter, metrics)
        alt = f"{', '.join(metrics)} against {parameter}: every point, and the median with min-max over the others"
        parts.append(f"<h3>{escape(parameter)}</h3>\n<img src=\"data:image/png;base64,{png}\" alt=\"{escape(alt)}\">")
    failed = table[table["status"] == "failed"]
    if len(failed):
        parts.append("<h2>Failed points</h2><ul>" + "".join(
            f"<li>{escape(_describe(dict(row), sweep.swept))}: <code>{escape(str(row['error']))}</code></li>"
            for _, row in failed.iterrows()) + "</ul>")
    shown = table.astype(object).where(table.notna(), "")
    parts.append("<h2>Every point</h2>" + shown.to_html(index=False, float_format=lambda v: f"{v:.6g}",
                                                         escape=True, border=0))
    title = f"Sweep of {sweep.target.name}"
    return _SUMMARY_TEMPLATE.format(title=escape(title), body="\n".join(parts))


_SUMMARY_TEMPLATE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ font-family: sans-serif; margin: 2em; }}
table {{ border-collapse: collapse; font-size: 0.85em; }}
th, td {{ border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: right; }}
img {{ max-width: 100%; }}
</style>
</head>
<body>
<h1>{title}</h1>
{body}
</body>
</html>
"""


# --------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------
def list_problems() -> str:
    """The ``--list-problems`` text: each problem and its parameters with their defaults."""
    lines = []
    for name, problem in PROBLEMS.items():
        lines.append(f"{name}: {problem.description}")
        lines.extend(f"    {k} = {v!r}" for k, v in problem.defaults().items())
    return "\n".join(lines)


def _workers_arg(text: str) -> int:
    """``-j N``: a whole number of worker processes, at least 1."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number of worker processes, at least 1; got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m suspension_helpers.sweep",
        description="Run a parameter sweep (GA problems or notebooks) on dask.distributed.",
    )
    parser.add_argument("spec", nargs="?", type=Path, metavar="SPEC.yaml", help="the sweep's spec")
    parser.add_argument("-o", "--output-dir", type=Path, metavar="OUTPUT_DIR",
                        help="where points, results.csv and summary.html go (default: output/sweeps/<spec name>/)")
    parser.add_argument("-j", "--workers", type=_workers_arg, metavar="N",
                        help=f"local worker processes, one thread each (default: one per core, {default_workers()})")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on the dask scheduler at ADDRESS (tcp://host:8786) instead of a local cluster")
    parser.add_argument("--connect-timeout", type=float, default=CONNECT_TIMEOUT, metavar="S",
                        help=f"give up reaching --scheduler after S seconds (default {CONNECT_TIMEOUT:g})")
    parser.add_argument("--no-html", action="store_true", help="no HTML reports of notebook points "
                        "(summary.html is always written)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress lines (failures are still printed)")
    parser.add_argument("--dry-run", action="store_true",
                        help="check the spec and list its points with what is stored; run nothing")
    parser.add_argument("--list-problems", action="store_true", help="list the GA problems and their parameters")
    parser.add_argument("--notebook-dir", type=Path, metavar="DIR", help=argparse.SUPPRESS)
    return parser


def dry_run(spec, output_dir=None, notebook_dir=None) -> str:
    """The ``--dry-run`` text: every point and whether it is stored."""
    sweep = parse_spec(spec, notebook_dir=notebook_dir)
    out_dir = Path(output_dir or default_output_dir(spec)).resolve()
    code = code_version()
    lines = [f"{sweep.target.kind} {sweep.target.name}: {len(sweep.points)} points (code version {code})"]
    for point in sweep.points:
        stored = read_point(out_dir / POINTS_DIR / f"{point_key(sweep.target, point.values, code)}.json")
        state = "stored" if stored and stored["status"] == "ok" else "failed before" if stored else "to run"
        lines.append(f"  {point.index}: {_describe(point.given, sweep.swept)}  [{state}]")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.list_problems:
        print(list_problems())
        return 0
    if args.spec is None:
        print("error: give a SPEC.yaml (or --list-problems)", file=sys.stderr)
        return 2
    if args.scheduler and args.workers:
        print("error: -j sets the workers of a local cluster; a --scheduler has its own", file=sys.stderr)
        return 2
    try:
        if args.dry_run:
            print(dry_run(args.spec, args.output_dir, args.notebook_dir))
            return 0
        table = run_sweep(args.spec, args.output_dir, workers=args.workers, scheduler=args.scheduler,
                          connect_timeout=args.connect_timeout, html=not args.no_html, quiet=args.quiet,
                          notebook_dir=args.notebook_dir)
    except SweepError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        out = (args.output_dir or default_output_dir(args.spec)).resolve()
        print(f"interrupted: sweep stopped; the finished points are stored in {out / POINTS_DIR} "
              "(run the same command again to go on)", file=sys.stderr)
        return 130
    return 0 if (table["status"] == "ok").all() else 1


if __name__ == "__main__":
    # run the imported module, not this __main__ copy: dask pickles its functions by
    # reference, which the worker processes import
    from suspension_helpers import sweep as _module

    sys.exit(_module.main())
