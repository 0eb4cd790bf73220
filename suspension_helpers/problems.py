"""The GA problems a sweep can name (``problem: qc_cb`` in a spec; ``--list-problems``), each
beside the objective it runs.

A problem is an objective of :mod:`suspension_helpers.objectives` (GA-CB, GA-LQR or a
random-road objective) with the notebooks' parameters: every parameter a point
may set has the notebooks' default (``declarations.PARAMETERS``), is checked by its owner the way
the notebooks check theirs (:func:`suspension_helpers.inputs.check_parameters`, then the
objective's constructor), and the point's result is the GA's optimum with its headline metrics
(:func:`suspension_helpers.metrics.compare_designs`). A new problem is one entry of
:data:`PROBLEMS`. :class:`Target` is what every point of a sweep computes; the notebook points
are :class:`suspension_helpers.sweep_spec.NotebookTarget`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from suspension_helpers.declarations import PARAMETERS
from suspension_helpers.engine import STOP
from suspension_helpers.inputs import check_parameters
from suspension_helpers.metrics import compare_designs
from suspension_helpers.objectives import (FullCarCB, FullCarLQR, FullCarRandomRoad, QuarterCarCB,
                                           QuarterCarLQR, QuarterCarRandomRoad)
from suspension_helpers.random_roads import check_class, check_speed
from suspension_helpers.ride_response import stationary_response

METRICS = ("a_w", "peak_sprung_acc", "peak_travel", "peak_tyre_deflection")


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
        _check_seed(values["seed"])
        inputs = check_parameters({k: v for k, v in values.items() if k in _CHECKED}, model=self.model)
        return inputs, self.objective(inputs, values)

    def check(self, values: dict[str, Any]) -> None:
        self.build(values)

    def solve(self, values: dict[str, Any], out_dir: Path, key: str, stop: str | None) -> dict[str, Any]:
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
    return QuarterCarCB(_variables(v, QuarterCarCB.allowed), P.params, P.road, alpha=v["alpha"],
                        variant=v["variant"], comfort=v["comfort"], frequencies=v["frequencies"],
                        wheel_constraint=v["wheel_constraint"], bounds=v["bounds"])


def _fc_cb(P, v):
    return FullCarCB(_variables(v, FullCarCB.allowed), P.params, P.road, alpha=v["alpha"],
                     variant=v["variant"], comfort=v["comfort"], frequencies=v["frequencies"],
                     wheel_constraint=v["wheel_constraint"], bounds=v["bounds"])


def _qc_lqr(P, v):
    return QuarterCarLQR(P.params, P.road, weights=v["lqr_weights"], bounds=v["bounds"],
                         variant=v["variant"], cost_horizon=v["cost_horizon"])


def _fc_lqr(P, v):
    return FullCarLQR(P.params, P.road, weights=v["lqr_weights"], bounds=v["bounds"],
                      variant=v["variant"], cost_horizon=v["cost_horizon"])


class RandomRoadProblem(GAProblem):
    """A GA run on a random-road objective (``objectives.QuarterCarRandomRoad`` or
    ``FullCarRandomRoad``: the exact stationary a_w under RMS tyre-load and travel limits) on
    the ISO 8608 class ``road_class`` at ``random_speed`` (notebook 08's names). The bump's
    parameters are not its own; the optimum's metrics are its exact RMS values (the worst
    corner on the full car) and the share of time the travel exceeds 0.127 m."""

    metrics = ("J", "a_w", "rms_tyre_load", "rms_travel", "travel_exceedance")

    def defaults(self) -> dict[str, Any]:
        full = {"rear_spring": "3800"} if self.model == "full" else {}
        return {**_GA_DEFAULTS, **full, "vehicle": {}, **self.options}

    def solve(self, values: dict[str, Any], out_dir: Path, key: str, stop: str | None) -> dict[str, Any]:
        inputs, objective = self.build(values)
        with STOP.interruptible(stop):
            run = objective.optimise(inputs.ga, log_gains=inputs.log_genes)
        r = stationary_response(objective.system(run.x[None]), objective.road_class, objective.speed,
                                **objective.road_options())
        return {"J": float(run.fun), "a_w": float(r.a_w[0]), "rms_tyre_load": float(r.tyre_load[0].max()),
                "rms_travel": float(r.travel[0].max()), "travel_exceedance": float(r.travel_exceedance[0].max()),
                "stable": bool(r.stable[0]), "generations": int(run.n_generations),
                "evaluations": int(run.n_evaluations), "stop_reason": run.stop_reason,
                "optimum": objective.as_dict(run.x)}


def _random_road(cls, P, v, **options):
    """A random-road objective of the point's values; the road's two checked first, so that
    an error names them as the spec does (``random_speed``, not the objective's ``speed``)."""
    check_class(v["road_class"]), check_speed(v["random_speed"], "random_speed")
    return cls(_variables(v, cls.allowed), P.params, road_class=v["road_class"], speed=v["random_speed"],
               alpha=v["alpha"], bounds=v["bounds"], **options)


def _qc_random(P, v):
    return _random_road(QuarterCarRandomRoad, P, v)


def _fc_random(P, v):
    return _random_road(FullCarRandomRoad, P, v, coherence=v["coherence"])


_RANDOM_DEFAULTS = _declared("road_class", "random_speed", "alpha", "bounds")
_QC_VARIABLES = list(QuarterCarCB.allowed)     # every variable (a list, as a spec gives it)
_FC_VARIABLES = list(FullCarCB.allowed)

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
        "qc_random", "quarter car on an ISO 8608 road (objectives.QuarterCarRandomRoad: exact a_w "
        "under RMS tyre-load and travel limits) over ks, cs, kp, ki, kd", "quarter", _qc_random,
        {**_RANDOM_DEFAULTS, "variables": _QC_VARIABLES}),
    "fc_random": RandomRoadProblem(
        "fc_random", "full car on an ISO 8608 road (objectives.FullCarRandomRoad: exact heave a_w, "
        "worst corner's RMS tyre load and travel) over the springs and dampers", "full", _fc_random,
        {**_RANDOM_DEFAULTS, "coherence": "independent", "variables": ["ksf", "ksr", "csf", "csr"]}),
}
