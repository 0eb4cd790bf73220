"""Trade-offs the paper folds into one number: Pareto fronts of comfort, road holding and
suspension travel, found by NSGA-II (pymoo) on the vectorised objectives.

The paper's GA-CB cost adds its constraints to the comfort term with a penalty weight it
does not state, so one run shows one compromise. Here the three quantities the paper trades
are kept apart, as objectives to minimise together:

* ``"comfort"``: the ISO 2631-1 Wk-weighted RMS body (heave) acceleration a_w (m/s²);
* ``"road_holding"``: the peak tyre deflection (m; the largest of the four wheels on the
  full car), the paper's g4 / g7-g10 quantity;
* ``"travel"``: the peak suspension travel (m; the largest corner on the full car).

Every other limit of the constraint-based objective (peak acceleration, jerk, actuator
force; see ``objectives.LIMITS``) and the travel and tyre limits themselves are constraints
``g <= 0``, evaluated by the same objective classes as the GA uses (``objectives.QuarterCarCB``
and ``FullCarCB``, ``variant="physical"``: the wheel measured against the road, the closed
loop's frequencies), so a front point and a GA optimum are judged by one set of formulas.
Designs that fail the stability rule are infeasible.

On an ISO 8608 random road (``road_class``, ``speed``) the same three are the exact
stationary RMS values of ``ride_response.stationary_response``: a_w, the dynamic tyre load over
the static wheel load, the travel (the worst corner on the full car, the rear delay by Pade
sections, independent tracks); the constraints are those of ``objectives.QuarterCarRandomRoad``
and ``FullCarRandomRoad`` (tyre load RMS <= 1/3, travel RMS <= 0.127/3 m).

:func:`pareto_front` is seeded and repeatable bit for bit; :func:`hypervolume` measures a
front in objective space normalised by the problem's ``scales`` (each objective's limit; a_w's
the top of ISO 2631-1's "uncomfortable", 1.6 m/s², on the random road), the reference point 1.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .ga import timed_objective
from .objectives import LIMITS, FullCarCB, FullCarRandomRoad, QuarterCarCB, QuarterCarRandomRoad
from .parameters import check_type, float_array

OBJECTIVES = ("comfort", "road_holding", "travel")
# the normalising value (and hypervolume reference) of each objective: the paper's limits
SCALES = {"comfort": LIMITS["rms_acc"], "road_holding": LIMITS["tyre"], "travel": LIMITS["travel"]}
UNITS = {"comfort": "m/s²", "road_holding": "m", "travel": "m"}
LABELS = {"comfort": "a_w", "road_holding": "peak tyre deflection", "travel": "peak travel"}
RANDOM_LABELS = {"comfort": "a_w", "road_holding": "RMS tyre load / static load",
                 "travel": "RMS travel"}
MIN_POPULATION_PER_OBJECTIVE = 4          # below this NSGA-II cannot hold a front of any width

# constraints kept (the objectives' own limits g2/g4 stay, so every front point is feasible;
# every mode damped and decaying, as in the physical variant's GA, objectives.MODE_CONSTRAINTS)
QUARTER_CAR_KEPT = ("g2", "g3", "g4", "g7", "g8", "g_damping", "g_decay")
FULL_CAR_KEPT = ("g2", "g3", "g4", "g5", "g6", "g7", "g8", "g9", "g10", "g17",
                 "g21", "g22", "g23", "g24", "g_damping", "g_decay")


def _check_objectives(objectives) -> tuple[str, ...]:
    if isinstance(objectives, str) or not hasattr(objectives, "__iter__"):
        raise ValueError(f"objectives must be two or three different names of {OBJECTIVES}; "
                         f"got {objectives!r}")
    objectives = tuple(objectives)
    unknown = [o for o in objectives if o not in OBJECTIVES]
    if unknown or len(objectives) < 2 or len(set(objectives)) != len(objectives):
        raise ValueError(f"objectives must be two or three different names of {OBJECTIVES}; "
                         f"got {list(objectives)}")
    return objectives


class TradeOffProblem:
    """The design problem: variables and bounds of a CB objective, its constraints, and the
    chosen objectives, evaluated on a whole population at once (:meth:`evaluate`).

    ``model``: ``"quarter"`` or ``"full"``; ``variables`` as for the CB objectives (e.g.
    ``("ks", "cs")`` or ``("ks", "cs", "kp", "ki", "kd")``); ``bounds`` overrides Table 1's;
    ``road``: a RoadInput (default the paper's double bump); or ``road_class`` and ``speed``
    for an ISO 8608 road. ``labels``, ``units``, ``scales``: per objective."""

    def __init__(self, model="quarter", variables=("ks", "cs"), objectives=OBJECTIVES,
                 params=None, road=None, bounds=None, road_class=None, speed=20.0):
        if model not in ("quarter", "full"):
            raise ValueError(f"model must be 'quarter' or 'full'; got {model!r}")
        self.model = model
        self.objectives = _check_objectives(objectives)
        self.random = road_class is not None
        if self.random:
            cls = QuarterCarRandomRoad if model == "quarter" else FullCarRandomRoad
            self.cb = cls(variables, params=params, road_class=road_class, speed=speed,
                          bounds=bounds)
            limits = {"comfort": 1.6, "road_holding": self.cb.tyre_load_limit,
                      "travel": self.cb.travel_rms_limit}
            self.labels = {o: RANDOM_LABELS[o] for o in self.objectives}
            self.units = {"comfort": "m/s²", "road_holding": "-", "travel": "m"}
        else:
            cls, kept = ((QuarterCarCB, QUARTER_CAR_KEPT) if model == "quarter"
                         else (FullCarCB, FULL_CAR_KEPT))
            self.cb = cls(variables, params=params, road=road, bounds=bounds,
                          variant="physical", constraints=kept)
            limits = SCALES
            self.labels = {o: LABELS[o] for o in self.objectives}
            self.units = dict(UNITS)
        self.scales = np.array([limits[o] for o in self.objectives])
        self.variables = self.cb.variables

    def bounds(self):
        return self.cb.bounds()

    def evaluate(self, X):
        """(F, G): objectives (N, n_obj) and constraints (N, n_g), ``g <= 0`` feasible."""
        ev = self.cb.evaluate(X)
        G = ev.g
        names = ev.constraint_names
        if self.random:
            tyre = G[:, names.index("g1")] + self.cb.tyre_load_limit
            travel = G[:, names.index("g2")] + self.cb.travel_rms_limit
        elif self.model == "quarter":
            tyre = G[:, names.index("g4")] + LIMITS["tyre"]
            travel = G[:, names.index("g2")] + LIMITS["travel"]
        else:
            tyre = np.max([G[:, names.index(f"g{k}")] for k in (7, 8, 9, 10)], axis=0) + LIMITS["tyre"]
            travel = np.max([G[:, names.index(f"g{k}")] for k in (2, 3, 4, 5)], axis=0) + LIMITS["travel"]
        values = {"comfort": ev.f, "road_holding": tyre, "travel": travel}
        F = np.column_stack([values[o] for o in self.objectives])
        return F, G


def _pymoo_problem(problem: TradeOffProblem, archive: list):
    """``problem`` as pymoo's vectorised Problem; every population it evaluates is appended to
    ``archive`` as (X, F, G)."""
    from pymoo.core.problem import Problem

    lower, upper = problem.bounds()

    class _Problem(Problem):
        def __init__(self):
            super().__init__(n_var=lower.size, n_obj=len(problem.objectives),
                             n_ieq_constr=len(problem.cb.constraints), xl=lower, xu=upper)

        def _evaluate(self, X, out, *args, **kwargs):
            out["F"], out["G"] = timed_objective(problem.evaluate, X)
            archive.append((np.array(X), out["F"], out["G"]))

    return _Problem()


@dataclass
class Front:
    """A Pareto front: the non-dominated feasible designs ``X`` (n, n_var) and their
    objectives ``F`` (n, n_obj), sorted by the first objective."""

    problem: TradeOffProblem
    X: np.ndarray
    F: np.ndarray
    seed: int
    evaluations: int

    def frame(self):
        """The front as a table: variables and objectives with units."""
        problem = self.problem
        table = pd.DataFrame(self.X, columns=list(problem.variables))
        for k, name in enumerate(problem.objectives):
            table[f"{problem.labels[name]} [{problem.units[name]}]"] = self.F[:, k]
        return table


def pareto_front(problem: TradeOffProblem, population_size=100, generations=100,
                 seed=1, start=None) -> Front:
    """NSGA-II (pymoo's defaults: SBX crossover, polynomial mutation, tournament on rank and
    crowding) on ``problem``; the front is the feasible non-dominated set of every design the
    run evaluated (an archive: the last population alone loses points to crowding once the
    front outgrows it).

    ``start``: designs (dicts of variables, as ``design_vector`` takes: gains not named are 0)
    that join the archive, up to ``population_size`` of them (evenly spread) the first
    population, the rest drawn uniformly from the bounds; e.g. a passive front's designs for
    the PID problem (the passive car is a PID with gains 0), whose front then holds the passive
    one and improves on it instead of rediscovering it."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.population import Population
    from pymoo.operators.sampling.rnd import FloatRandomSampling
    from pymoo.optimize import minimize

    check_type("problem", problem, TradeOffProblem, "a TradeOffProblem")
    minimum = MIN_POPULATION_PER_OBJECTIVE * len(problem.objectives)
    if isinstance(population_size, bool) or not isinstance(population_size, int) or \
            not minimum <= population_size <= 10000:
        raise ValueError(f"population_size must be an integer in [{minimum}, 10000] for "
                         f"{len(problem.objectives)} objectives; got {population_size!r}")
    if isinstance(generations, bool) or not isinstance(generations, int) or not 1 <= generations <= 10000:
        raise ValueError(f"generations must be an integer in [1, 10000]; got {generations!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0; got {seed!r}")
    if start is not None and not (isinstance(start, (list, tuple))
                                  and all(isinstance(d, dict) for d in start)):
        raise ValueError(f"start must be a list of designs (dicts of variables); got {start!r}")
    sampling, archive = FloatRandomSampling(), []
    if start:
        X0 = np.array([problem.cb.design_vector(d) for d in start])
        archive.append((X0, *problem.evaluate(X0)))        # all of them count for the front
        X0 = X0[np.unique(np.linspace(0, len(X0) - 1, min(len(X0), population_size)).astype(int))]
        lower, upper = problem.bounds()
        rng = np.random.default_rng(seed)
        rest = lower + rng.random((population_size - len(X0), lower.size)) * (upper - lower)
        sampling = Population.new("X", np.vstack([X0, rest]))
    with warnings.catch_warnings():
        # pymoo's SBX crossover raises every child's base to a power and keeps the valid
        # ones by a mask; the discarded negative bases warn
        warnings.filterwarnings("ignore", "invalid value encountered in power", RuntimeWarning,
                                r"pymoo\.operators\.crossover\.sbx")
        result = minimize(_pymoo_problem(problem, archive),
                          NSGA2(pop_size=population_size, sampling=sampling),
                          ("n_gen", generations), seed=seed, verbose=False)
    X, F, G = (np.concatenate(parts) for parts in zip(*archive))
    feasible = np.flatnonzero(np.all(G <= 0, axis=1))
    X, F = X[feasible], F[feasible]
    _, first = np.unique(F, axis=0, return_index=True)      # one design per objective vector
    X, F = X[first], F[first]
    keep = non_dominated(F)
    order = keep[np.lexsort(F[keep].T[::-1])]               # sorted by the first objective
    return Front(problem, X[order], F[order], seed, result.algorithm.evaluator.n_eval)


def dominates(a, b) -> np.ndarray:
    """Whether each ``a`` (.., n_obj) dominates ``b``: no worse in every objective, better in one."""
    a, b = float_array("a", a), float_array("b", b)
    try:
        shape = np.broadcast_shapes(a.shape, b.shape)
    except ValueError:
        raise ValueError(f"a and b must broadcast to one shape (.., n_obj); got {a.shape} and "
                         f"{b.shape}") from None
    if not shape:
        raise ValueError("a and b must have an objectives axis (.., n_obj); got scalars")
    return np.all(a <= b, axis=-1) & np.any(a < b, axis=-1)


def non_dominated(F) -> np.ndarray:
    """Indices (ascending) of the rows of ``F`` that no other row dominates (no worse in every
    objective, better in one; a repeated row dominates neither copy): pymoo's compiled
    non-dominated sorting, its first front. (An all-against-all comparison of the 4000 designs
    of a run took a quarter of notebook 09's time.)"""
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

    F = float_array("F", F)
    if F.ndim != 2 or np.isnan(F).any():
        raise ValueError(f"F must be an (n, n_obj) array of objective values without NaN; got "
                         f"shape {F.shape}" + (" with NaN" if F.ndim == 2 else ""))
    if len(F) == 0:
        return np.zeros(0, dtype=int)
    return np.sort(NonDominatedSorting().do(F, only_non_dominated_front=True)).astype(int)


def hypervolume(front: Front) -> float:
    """Hypervolume of the front in objectives normalised by the problem's ``scales``, reference
    point 1 in each (the limits): the share of the 'within every limit' box it dominates."""
    from pymoo.indicators.hv import HV

    check_type("front", front, Front, "a Front (pareto_front's)")
    scales = front.problem.scales
    F = front.F / scales
    F = F[np.all(F < 1.0, axis=1)]
    return float(HV(ref_point=np.ones(scales.size))(F)) if len(F) else 0.0


def place_designs(front: Front, designs: dict, problem: TradeOffProblem | None = None):
    """Where named designs (dicts of variables) stand against the front: their objectives,
    whether a front point dominates them, and their distance to the nearest front point in
    normalised objectives (0 on the front). ``problem``: another problem with the same
    objectives whose variables the designs use (e.g. active designs against a passive front).
    A pandas DataFrame, one row per design."""
    check_type("front", front, Front, "a Front (pareto_front's)")
    if not isinstance(designs, dict) or not designs or not all(isinstance(d, dict) for d in designs.values()):
        raise ValueError(f"designs must be a non-empty dict of name -> design (a dict of "
                         f"variables); got {designs!r}")
    problem = front.problem if problem is None else check_type("problem", problem, TradeOffProblem,
                                                                "a TradeOffProblem")
    if problem.objectives != front.problem.objectives or problem.random != front.problem.random:
        raise ValueError("the problem must measure the front's objectives on the same road")
    X = np.array([problem.cb.design_vector(d) for d in designs.values()])
    F, G = problem.evaluate(X)
    rows = {}
    for label, f, g in zip(designs, F, G):
        distance = np.min(np.linalg.norm((front.F - f) / problem.scales, axis=1))
        rows[label] = {**{f"{problem.labels[o]} [{problem.units[o]}]": v
                          for o, v in zip(problem.objectives, f)},
                       "feasible": bool(np.all(g <= 0)),
                       "dominated by the front": bool(dominates(front.F, f).any()),
                       "distance to the front": float(distance)}
    return pd.DataFrame(rows).T
