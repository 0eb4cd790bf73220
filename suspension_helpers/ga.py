"""Vectorised genetic algorithm with MATLAB ``ga`` semantics.

This module re-implements the default pipeline of MATLAB's Global
Optimization Toolbox ``ga`` (as documented by MathWorks) with the operator
choices of the paper's Table 1:

- creation: ``gacreationuniform`` -- uniform random in ``[lower, upper]``;
- fitness scaling: ``fitscalingrank`` -- :func:`rank_scaling`;
- selection: ``selectionstochunif`` -- :func:`stochastic_uniform_selection`;
- ``EliteCount`` best individuals pass unchanged; ``CrossoverFraction`` of
  the rest are crossover children, the others mutation children
  (:func:`offspring_counts`, as in MATLAB's ``stepGA``);
- crossover: ``crossoverscattered`` -- :func:`scattered_crossover`;
- mutation: ``mutationgaussian`` -- :func:`gaussian_mutation` (plus clipping
  to the bounds, see there);
- stopping: ``MaxGenerations`` and ``FunctionTolerance`` over
  ``MaxStallGenerations`` (see :func:`ga`);
- optional local polish of the best point after the run (``HybridFcn``;
  ``polish=True``, :func:`local_polish`), off by default as in MATLAB.

The fitness function is *vectorised* (MATLAB ``UseVectorized=true``): it is
called once per generation with the whole population as a 2-D array
(rows = designs, columns = variables, always in user space) and must return
a 1-D array with one value per row.  The GA minimises.

All randomness comes from a single :class:`numpy.random.Generator`
(``numpy.random.default_rng(seed)``), so a given seed reproduces a run
bit-for-bit.  The random streams are of course not MATLAB's, so results
match MATLAB in distribution, not number-for-number.
"""

from __future__ import annotations

import dataclasses
import numbers
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .parameters import ParameterError, float_array, shown

__all__ = [
    "GAOptions",
    "GAResult",
    "ga",
    "local_polish",
    "offspring_counts",
    "rank_scaling",
    "stochastic_uniform_selection",
    "scattered_crossover",
    "gaussian_mutation",
]


@dataclass
class GAResult:
    """Outcome of :func:`ga`.

    ``x``/``fun`` are the best design ever evaluated (user space) and its
    fitness; with ``elite_count >= 1`` and a deterministic fitness this is
    also the best member of the final population (MATLAB's return value).
    ``best_per_generation`` / ``mean_per_generation`` have
    ``n_generations + 1`` entries: index 0 is the initial population;
    ``score_history`` holds every generation's scores, (n_generations + 1, population).

    With ``polish=True`` (MATLAB's ``HybridFcn``) ``x``/``fun`` are the polished point and
    ``ga_x``/``ga_fun`` the GA's own best before the polish, which took
    ``polish_evaluations`` designs (not counted in ``n_evaluations``) and ``polish_seconds``;
    without it ``ga_x``/``ga_fun`` equal ``x``/``fun`` and the polish counts are 0.
    """

    x: np.ndarray
    fun: float
    best_per_generation: np.ndarray
    mean_per_generation: np.ndarray
    n_evaluations: int
    n_generations: int
    stop_reason: str
    population: np.ndarray
    scores: np.ndarray
    seed: int | None
    options: dict = field(default_factory=dict)
    score_history: np.ndarray | None = None
    ga_x: np.ndarray | None = None
    ga_fun: float | None = None
    polish_evaluations: int = 0
    polish_seconds: float = 0.0


# --------------------------------------------------------------------------
# Operators (each mirrors one MATLAB function; all vectorised)
# --------------------------------------------------------------------------

def _matlab_round(x: float) -> int:
    """MATLAB ``round`` for x >= 0 (halves away from zero, not to even)."""
    return int(np.floor(x + 0.5))


def offspring_counts(population_size: int, elite_count: int,
                     crossover_fraction: float) -> tuple[int, int, int]:
    """Split of the next generation as in MATLAB's ``stepGA``.

    Returns ``(n_elite, n_crossover, n_mutation)`` with
    ``n_crossover = round(crossover_fraction * (population_size - elite_count))``
    (MATLAB rounding) and ``n_mutation`` the remainder.  The number of
    parents to select is then ``2 * n_crossover + n_mutation``.
    """
    n_rest = population_size - elite_count
    n_xover = _matlab_round(crossover_fraction * n_rest)
    return elite_count, n_xover, n_rest - n_xover


def _sort_key(scores: np.ndarray) -> np.ndarray:
    """Scores with every non-finite value (nan, +inf, -inf) mapped to +inf."""
    scores = np.asarray(scores, dtype=float)
    return np.where(np.isfinite(scores), scores, np.inf)


def _order(scores: np.ndarray) -> np.ndarray:
    """Indices best-first; non-finite last; ties keep index order (stable)."""
    return np.argsort(_sort_key(scores), kind="stable")


def rank_scaling(scores: np.ndarray, n_parents: int) -> np.ndarray:
    """Rank fitness scaling (MATLAB ``fitscalingrank``).

    The best score gets rank 1; the raw scaled value of rank ``r`` is
    ``1/sqrt(r)``; the result is normalised to sum to ``n_parents`` and is
    returned in the original order of ``scores`` (the "expectation", i.e. the
    expected number of times each individual is selected).  Ties are broken
    by position (stable sort, like MATLAB ``sort``); non-finite scores rank
    last.
    """
    scores = np.asarray(scores, dtype=float)
    n = scores.size
    expectation = np.empty(n, dtype=float)
    expectation[_order(scores)] = 1.0 / np.sqrt(np.arange(1, n + 1))
    return expectation * (n_parents / expectation.sum())


def stochastic_uniform_selection(expectation: np.ndarray, n_parents: int,
                                 rng: np.random.Generator) -> np.ndarray:
    """Stochastic uniform selection (MATLAB ``selectionstochunif``).

    The expectations are laid end to end on a line (a "wheel" of total
    length 1 after normalisation); ``n_parents`` equally spaced pointers,
    step ``1/n_parents``, start at one uniform random offset in
    ``[0, step)``.  Each pointer selects the individual whose segment it
    lands in, so an individual with expectation ``e`` (in parent units) is
    selected ``floor(e)`` or ``ceil(e)`` times.  Returns ``n_parents``
    indices in wheel order (the caller shuffles them, as ``stepGA`` does).
    """
    expectation = np.asarray(expectation, dtype=float)
    cum = np.cumsum(expectation)
    wheel = cum / cum[-1]                        # wheel[-1] == 1 exactly
    step = 1.0 / n_parents
    positions = rng.random() * step + step * np.arange(n_parents)
    # MATLAB: first j with position < wheel(j)
    idx = np.searchsorted(wheel, positions, side="right")
    return np.minimum(idx, expectation.size - 1)


def scattered_crossover(population: np.ndarray, parents: np.ndarray,
                        rng: np.random.Generator) -> np.ndarray:
    """Scattered crossover (MATLAB ``crossoverscattered``).

    ``parents`` holds ``2*k`` row indices into ``population``, used in
    consecutive pairs ``(parents[0], parents[1]), (parents[2], parents[3])...``.
    Child ``i`` takes each gene from its first parent where a random binary
    mask is 1 (``rand > 0.5``) and from its second parent otherwise.
    Returns a ``(k, nvars)`` array.
    """
    parents = np.asarray(parents, dtype=int)
    if parents.size % 2:
        raise ValueError(f"parents must have even length, got {parents.size}")
    p1 = population[parents[0::2]]
    p2 = population[parents[1::2]]
    mask = rng.random(p1.shape) > 0.5
    return np.where(mask, p1, p2)


def gaussian_mutation(population: np.ndarray, parents: np.ndarray,
                      rng: np.random.Generator, lower: np.ndarray,
                      upper: np.ndarray, *, scale: float, shrink: float,
                      generation: int, max_generations: int) -> np.ndarray:
    """Gaussian mutation (MATLAB ``mutationgaussian``) followed by clipping.

    ``child = parent + N(0, sd)`` independently per gene, with
    ``sd = scale * (1 - shrink * generation / max_generations) * (upper - lower)``;
    ``generation`` is 1 for the first generation created from the initial
    population, so the standard deviation shrinks linearly to
    ``(1 - shrink)`` times its initial value at the last generation.

    MATLAB's ``mutationgaussian`` is not bound-aware (MATLAB's default for
    bounded problems is ``mutationadaptfeasible``); the paper chose the
    Gaussian operator anyway, so children are clipped to ``[lower, upper]``.
    """
    parents = np.asarray(parents, dtype=int)
    sd = scale * (1.0 - shrink * generation / max_generations) * (upper - lower)
    kids = population[parents] + sd * rng.standard_normal(
        (parents.size, population.shape[1]))
    return np.clip(kids, lower, upper)


# --------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------

def _is_int(v) -> bool:
    return isinstance(v, numbers.Integral) and not isinstance(v, (bool, np.bool_))


def _is_real(v) -> bool:
    return (isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))
            and not np.isnan(v))


DEFAULT_POLISH_EVALUATIONS = 3000   # about 60 % of a paper-size run's 5100


@dataclass(frozen=True)
class GAOptions:
    """The options of :func:`ga` (MATLAB names in the docstring there), validated on
    construction: every error names the option, its value and the allowed range.
    Defaults are the paper's Table 1 (population 100, 50 generations, 5 elite, crossover
    fraction 0.8) and MATLAB's (Gaussian scale and shrink 1, tolerance 1e-6, stall 50)."""

    population_size: int = 100
    max_generations: int = 50
    elite_count: int = 5
    crossover_fraction: float = 0.8
    mutation_scale: float = 1.0
    mutation_shrink: float = 1.0
    function_tolerance: float = 1e-6
    max_stall_generations: int = 50
    seed: int | None = None
    polish: bool | None = None        # None: the caller's choice (objectives: each variant's own)
    polish_evaluations: int = DEFAULT_POLISH_EVALUATIONS

    def __post_init__(self):
        def integer(name, low, high):
            value = getattr(self, name)
            if not _is_int(value) or not low <= value <= high:
                raise ParameterError(f"parameter ${name} must be an integer in [{low}, {high}], "
                                     f"got {shown(value)}")

        def real(name, low, high):
            value = getattr(self, name)
            if not _is_real(value) or not low <= value <= high:
                raise ParameterError(f"parameter ${name} must be a number in [{low:g}, {high:g}], "
                                     f"got {shown(value)}")

        integer("population_size", 2, MAX_POPULATION)
        integer("max_generations", 1, MAX_GENERATIONS)
        integer("elite_count", 0, self.population_size - 1)
        real("crossover_fraction", 0.0, 1.0)
        real("mutation_scale", 0.0, 10.0)
        real("mutation_shrink", 0.0, 1.0)
        real("function_tolerance", 0.0, 1.0)
        integer("max_stall_generations", 1, MAX_GENERATIONS)
        if not (self.seed is None or (_is_int(self.seed) and 0 <= self.seed < 2 ** 32)):
            raise ParameterError(f"parameter $seed must be None or an integer in [0, 2**32 - 1], "
                                 f"got {shown(self.seed)}")
        if not (self.polish is None or isinstance(self.polish, (bool, np.bool_))):
            raise ParameterError(f"parameter $polish must be True, False or None, got {shown(self.polish)}")
        integer("polish_evaluations", 1, MAX_POLISH_EVALUATIONS)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


MAX_POPULATION = 10000      # beyond these a run would take hours: more likely a typo
MAX_GENERATIONS = 10000
MAX_POLISH_EVALUATIONS = 10 ** 7


MAX_BOUND = 1e150   # |bound| above this overflows the genes' spans and mutation (x = inf)


def _validate_bounds(lower, upper, log_genes):
    """Check the bounds and the log-gene mask; return ``(lower, upper, log_mask)`` as
    float/bool arrays.  Raises ``ValueError`` naming the parameter and allowed range.
    """
    lower = float_array("lower", lower)
    upper = float_array("upper", upper)
    if lower.ndim != 1 or upper.ndim != 1:
        raise ValueError(f"lower and upper must be 1-D arrays, got shapes "
                         f"lower {lower.shape} and upper {upper.shape}")
    if lower.size != upper.size:
        raise ValueError(f"lower and upper must have the same length, got "
                         f"{lower.size} and {upper.size}")
    if lower.size == 0:
        raise ValueError("lower and upper must have at least one variable")
    if not np.all(np.isfinite(lower)):
        raise ValueError(f"lower must be finite, got {lower.tolist()}")
    if not np.all(np.isfinite(upper)):
        raise ValueError(f"upper must be finite, got {upper.tolist()}")
    bad = np.flatnonzero(~(lower < upper))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"lower must be < upper elementwise; at index {i} "
                         f"lower={lower[i]!r}, upper={upper[i]!r}")
    with np.errstate(over="ignore"):
        wide = np.flatnonzero(~np.isfinite(upper - lower) | (np.abs(lower) > MAX_BOUND)
                              | (np.abs(upper) > MAX_BOUND))
    if wide.size:   # beyond this the genes' arithmetic overflows to inf
        i = int(wide[0])
        raise ValueError(f"lower and upper must lie within [-{MAX_BOUND:g}, {MAX_BOUND:g}]; at "
                         f"index {i} lower={lower[i]!r}, upper={upper[i]!r}")

    nvars = lower.size
    if isinstance(log_genes, (bool, np.bool_)):
        log_mask = np.full(nvars, bool(log_genes))
    else:
        log_mask = np.asarray(log_genes)
        if log_mask.dtype != bool or log_mask.ndim != 1:
            raise ValueError("log_genes must be True, False or a 1-D boolean "
                             "array with one entry per variable")
        if log_mask.size != nvars:
            raise ValueError(f"log_genes must have length {nvars} (number of "
                             f"variables), got {log_mask.size}")
    bad = np.flatnonzero(log_mask & ~(lower > 0))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"log_genes: variable {i} is logarithmic and needs "
                         f"lower > 0, got lower[{i}]={lower[i]!r}")
    return lower, upper, log_mask


def _validate_initial_population(init, lower, upper, population_size):
    """``init`` as a (k, nvars) array within the bounds, or None; ValueError otherwise."""
    if init is None:
        return None
    nvars = lower.size
    init = float_array("initial_population", init)
    if init.ndim == 1:
        init = init.reshape(1, -1)
    if init.ndim != 2 or init.shape[1] != nvars or init.shape[0] < 1:
        raise ValueError(f"initial_population must have shape (k, {nvars}) "
                         f"with 1 <= k <= population_size, got {init.shape}")
    if init.shape[0] > population_size:
        raise ValueError(f"initial_population has {init.shape[0]} rows, "
                         f"more than population_size={population_size}")
    if not np.all(np.isfinite(init)):
        raise ValueError("initial_population must be finite")
    outside = np.argwhere((init < lower) | (init > upper))
    if outside.size:
        r, c = (int(v) for v in outside[0])
        raise ValueError(f"initial_population row {r}, variable {c} = "
                         f"{init[r, c]!r} is outside [lower, upper] = "
                         f"[{lower[c]!r}, {upper[c]!r}]")
    return init


# --------------------------------------------------------------------------
# Driver
# --------------------------------------------------------------------------

# Where a study's time goes (make bench, issue 24): the seconds and designs this process has
# spent in the optimisers' objective calls (the GA, its polish, the Pareto fronts' NSGA-II),
# and the seconds of sweep points computed for it on workers (``sweep``). Each notebook's
# results.json records them under "run" (``notebook_outputs.run_metadata``).
OPTIMISER_TIME = {"seconds": 0.0, "designs": 0, "seconds_on_workers": 0.0}


def timed_objective(fitness, X):
    """``fitness(X)``, its time and design count added to :data:`OPTIMISER_TIME`."""
    start = time.perf_counter()
    try:
        return fitness(X)
    finally:
        OPTIMISER_TIME["seconds"] += time.perf_counter() - start
        OPTIMISER_TIME["designs"] += len(X)


def _evaluate(fitness, x_user: np.ndarray) -> np.ndarray:
    """Call the vectorised fitness once and check its output shape."""
    values = timed_objective(fitness, x_user.copy())
    try:
        out = np.asarray(values, dtype=float)
    except (ValueError, TypeError):
        raise ValueError(f"fitness must return numbers, one per row; got {repr(values)[:80]}") from None
    if out.shape != (x_user.shape[0],):
        raise ValueError(f"fitness must return a 1-D array of shape "
                         f"({x_user.shape[0]},) (one value per row), got shape "
                         f"{out.shape}")
    return out


def _gene_bounds(lower, upper, log_mask):
    """Bounds of the internal (gene) space: log10 for log genes, identity otherwise."""
    lo = np.where(log_mask, np.log10(np.where(log_mask, lower, 1.0)), lower)
    hi = np.where(log_mask, np.log10(np.where(log_mask, upper, 1.0)), upper)
    return lo, hi


def _to_user(genes, lower, upper, log_mask) -> np.ndarray:
    """Rows of genes -> user space (``10**g`` for log genes, kept within the bounds)."""
    x = np.array(genes, dtype=float)
    if log_mask.any():
        x[:, log_mask] = np.clip(10.0 ** x[:, log_mask], lower[log_mask], upper[log_mask])
    return x


def _to_genes(x, lo, hi, log_mask) -> np.ndarray:
    """Rows of user-space designs -> genes (``log10`` for log genes, within ``[lo, hi]``)."""
    g = np.array(x, dtype=float)
    if log_mask.any():
        g[:, log_mask] = np.clip(np.log10(g[:, log_mask]), lo[log_mask], hi[log_mask])
    return g


def _summary(scores: np.ndarray) -> tuple[float, float]:
    """(best, mean) over the finite scores; (inf, nan) if there are none."""
    finite = scores[np.isfinite(scores)]
    if finite.size == 0:
        return np.inf, np.nan
    return float(finite.min()), float(finite.mean())


def local_polish(fitness: Callable[[np.ndarray], np.ndarray], x0, f0: float, lower, upper, *,
                 log_genes=False, max_evaluations: int = DEFAULT_POLISH_EVALUATIONS,
                 initial_step: float = 0.1,
                 step_tolerance: float = 1e-6) -> tuple[np.ndarray, float, int]:
    """Polish ``x0`` (cost ``f0``) locally within ``[lower, upper]``: the hybrid step of
    MATLAB's ``ga`` (option ``HybridFcn``, which hands the GA's best point to a local
    solver; MATLAB documents ``patternsearch`` for it). Returns ``(x, fun, n_evaluations)``.

    A pattern search as MATLAB's ``patternsearch`` with its default poll (the ``2 n``
    coordinate steps ``u +- step * e_i``, ``GPSPositiveBasis2N``), polled completely and
    in one call of the vectorised ``fitness``: the best poll point replaces the current
    point ``u`` if it is strictly better, and the step doubles (at most 1); otherwise the
    step halves. It stops when the step falls below ``step_tolerance`` or the next poll
    would exceed ``max_evaluations``. Deterministic: the same start gives the same result.

    The search works in the unit box: each variable scaled to ``[0, 1]`` of its bounds
    (of ``log10`` of them for the ``log_genes``, as in :func:`ga`), so one step fits all.
    Poll points are clipped to the box, so no design outside ``[lower, upper]`` is ever
    evaluated; the point returned is ``x0`` itself unless an evaluated design was strictly
    better (so ``fun <= f0``); non-finite costs count as worse than any finite one.

    (scipy's ``minimize`` was tried first, in the same unit box, from the GA's best
    points of the full-car problems: ``Powell`` stopped up to 1.4 % above differential
    evolution on the 12-gain LQR problem; bounded ``Nelder-Mead`` got within 0.5 %, but
    with one design per call it took 3-5 times as long as this search for the same
    number of evaluations, longer than the GA run itself.)
    """
    lower, upper, log_mask = _validate_bounds(lower, upper, log_genes)
    lo, hi = _gene_bounds(lower, upper, log_mask)
    x = np.array(x0, dtype=float)
    if x.shape != lower.shape or np.any((x < lower) | (x > upper)):
        raise ValueError(f"x0 must be a point of shape {lower.shape} within [lower, upper], "
                         f"got {x0!r}")

    def to_user(u):             # unit box -> user space, never outside the bounds
        return np.clip(_to_user(lo + np.clip(u, 0.0, 1.0) * (hi - lo), lower, upper,
                                log_mask), lower, upper)

    n = lower.size
    directions = np.vstack([np.eye(n), -np.eye(n)])
    u = ((_to_genes(x[None], lo, hi, log_mask) - lo) / (hi - lo))[0]
    f = start = float(_sort_key(f0))
    step, used = float(initial_step), 0
    while step >= step_tolerance and used + 2 * n <= max_evaluations:
        trial_u = np.clip(u + step * directions, 0.0, 1.0)
        trial_x = to_user(trial_u)
        costs = _sort_key(_evaluate(fitness, trial_x))
        used += 2 * n
        k = int(np.argmin(costs))
        if costs[k] < f:
            u, x, f = trial_u[k], trial_x[k], float(costs[k])
            step = min(2.0 * step, 1.0)
        else:
            step /= 2.0
    return x, (f if f < start else float(f0)), used


def ga(fitness: Callable[[np.ndarray], np.ndarray], lower, upper, *,
       population_size: int = 100, max_generations: int = 50,
       elite_count: int = 5, crossover_fraction: float = 0.8,
       mutation_scale: float = 1.0, mutation_shrink: float = 1.0,
       function_tolerance: float = 1e-6, max_stall_generations: int = 50,
       log_genes=False, seed=None, verbose: bool = True,
       progress: Callable[[int, float, float], None] | None = None,
       initial_population=None, polish: bool | None = False,
       polish_evaluations: int = DEFAULT_POLISH_EVALUATIONS) -> GAResult:
    """Minimise ``fitness`` over the box ``[lower, upper]`` with MATLAB-``ga``
    semantics (defaults = paper Table 1 = MATLAB defaults, except
    ``population_size``/``max_generations`` which the paper sets).

    Parameters
    ----------
    fitness
        Vectorised objective: ``fitness(X)`` with ``X`` of shape
        ``(population_size, nvars)`` in user space, returning shape
        ``(population_size,)``.  Called once per generation (including the
        initial population).  ``nan``/``inf``/``-inf`` scores are treated as
        the worst possible (ranked last, never elite) and excluded from the
        generation mean.
    lower, upper
        1-D finite bounds, ``lower < upper`` elementwise.
    population_size, max_generations, elite_count, crossover_fraction
        MATLAB ``PopulationSize``, ``MaxGenerations``, ``EliteCount``,
        ``CrossoverFraction``.  See :func:`offspring_counts`.
    mutation_scale, mutation_shrink
        ``mutationgaussian`` Scale and Shrink; see :func:`gaussian_mutation`.
        Mutated children are clipped to the bounds (MATLAB's Gaussian
        mutation is not bound-aware).
    function_tolerance, max_stall_generations
        Stall stop: after generation ``g >= max_stall_generations`` the run
        stops when ``|best[g-S] - best[g]| / max(1, |best[g]|) <=
        function_tolerance`` with ``S = max_stall_generations``.  (MATLAB's
        current code further divides this total change by ``S``, i.e. tests
        the *average* change per generation, and so stops earlier.)
    log_genes
        ``False`` (linear, paper default), ``True`` (all variables) or a
        boolean array per variable.  Log genes are evolved as
        ``log10(x)`` within ``[log10(lower), log10(upper)]`` (requires
        ``lower > 0``); creation is then log-uniform and the mutation
        range is the log range.  The fitness always receives ``10**g``.
    seed
        ``None``, an ``int`` or a :class:`numpy.random.Generator`; all
        randomness comes from ``numpy.random.default_rng(seed)``.
    verbose, progress
        ``verbose`` prints one line per generation; ``progress(generation,
        best, mean)`` is called each generation (0 = initial population).
    initial_population
        Optional ``(k, nvars)`` array (user space, within bounds) replacing
        the first ``k`` rows of the uniform random initial population.
    polish, polish_evaluations
        MATLAB ``HybridFcn``: with ``polish=True`` the best design of the run
        is handed to :func:`local_polish` (a deterministic pattern search
        of at most ``polish_evaluations`` designs), and the
        result's ``x``/``fun`` are the polished point, never worse than the
        GA's (kept as ``ga_x``/``ga_fun``).  Off by default, as in MATLAB.

    Returns
    -------
    GAResult
        ``x``/``fun`` are the best design ever evaluated.  If no finite
        score was ever obtained, ValueError (no design to return).
    """
    GAOptions(                        # validates every option, naming it and its range
        population_size=population_size, max_generations=max_generations,
        elite_count=elite_count, crossover_fraction=crossover_fraction,
        mutation_scale=mutation_scale, mutation_shrink=mutation_shrink,
        function_tolerance=function_tolerance,
        max_stall_generations=max_stall_generations,
        seed=None if isinstance(seed, np.random.Generator) else seed,
        polish=polish, polish_evaluations=polish_evaluations)
    lower, upper, log_mask = _validate_bounds(lower, upper, log_genes)
    init = _validate_initial_population(initial_population, lower, upper, population_size)
    if progress is not None and not callable(progress):
        raise ValueError(f"progress must be None or a callable "
                         f"(generation, best, mean), got {progress!r}")
    if not callable(fitness):
        raise TypeError(f"fitness must be a callable, fitness(X) -> one value per row; got "
                        f"{type(fitness).__name__}")

    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    nvars = lower.size
    lo, hi = _gene_bounds(lower, upper, log_mask)

    def to_user(genes: np.ndarray) -> np.ndarray:
        return _to_user(genes, lower, upper, log_mask)

    def to_genes(x: np.ndarray) -> np.ndarray:
        return _to_genes(x, lo, hi, log_mask)

    n_elite, n_xover, n_mutate = offspring_counts(
        population_size, elite_count, crossover_fraction)
    n_parents = 2 * n_xover + n_mutate

    # Generation 0: gacreationuniform (+ optional user rows).
    genes = lo + rng.random((population_size, nvars)) * (hi - lo)
    if init is not None:
        genes[: init.shape[0]] = to_genes(init)

    best_hist: list[float] = []
    mean_hist: list[float] = []
    history: list[np.ndarray] = []
    best_f, best_x = np.inf, None
    n_evals = 0
    width = max(3, len(str(max_generations)))

    def record(gen: int, genes: np.ndarray) -> np.ndarray:
        nonlocal best_f, best_x, n_evals
        x_user = to_user(genes)
        scores = _evaluate(fitness, x_user)
        n_evals += population_size
        best, mean = _summary(scores)
        best_hist.append(best)
        mean_hist.append(mean)
        history.append(scores)
        if best < best_f:
            best_f = best
            best_x = x_user[int(_order(scores)[0])].copy()
        if verbose:
            print(f"gen {gen:{width}d}/{max_generations}  best {best:.6e}  "
                  f"mean {mean:.2e}  evals {n_evals}", flush=True)
        if progress is not None:
            progress(gen, best, mean)
        return scores

    scores = record(0, genes)
    stop_reason = f"maximum number of generations ({max_generations}) reached"
    gen = 0
    for gen in range(1, max_generations + 1):
        # stepGA
        expectation = rank_scaling(scores, n_parents)
        parents = stochastic_uniform_selection(expectation, n_parents, rng)
        parents = parents[rng.permutation(parents.size)]
        elite = genes[_order(scores)[:n_elite]]
        xover = scattered_crossover(genes, parents[: 2 * n_xover], rng)
        mutate = gaussian_mutation(
            genes, parents[2 * n_xover:], rng, lo, hi, scale=mutation_scale,
            shrink=mutation_shrink, generation=gen,
            max_generations=max_generations)
        genes = np.vstack([elite, xover, mutate])
        scores = record(gen, genes)

        # gacheckstop: generations first, then stall.
        if gen >= max_generations:
            break
        if gen >= max_stall_generations:
            old, new = best_hist[gen - max_stall_generations], best_hist[gen]
            if np.isfinite(new) and np.isfinite(old):
                change = abs(old - new) / max(1.0, abs(new))
                if change <= function_tolerance:
                    stop_reason = (
                        "stall: relative change of best <= FunctionTolerance "
                        f"({function_tolerance:g}) over MaxStallGenerations "
                        f"({max_stall_generations}) generations")
                    break

    population = to_user(genes)
    if best_x is None:   # no optimum to return: an arbitrary design with fun = nan would pass silently
        raise ValueError(f"fitness returned no finite score for any of the {n_evals} designs "
                         f"evaluated in {gen + 1} generation(s): a fitness must give a finite "
                         "cost for at least one design within the bounds")
    ga_x, ga_f = best_x, best_f
    polish_used, polish_seconds = 0, 0.0
    if polish and np.isfinite(best_f):
        start = time.perf_counter()
        best_x, best_f, polish_used = local_polish(
            fitness, ga_x, ga_f, lower, upper, log_genes=log_mask,
            max_evaluations=polish_evaluations)
        polish_seconds = time.perf_counter() - start
        if verbose:
            print(f"polish: {ga_f:.6e} -> {best_f:.6e} (gain {ga_f - best_f:.3e}) in "
                  f"{polish_used} evaluations, {polish_seconds:.2f} s", flush=True)

    options = dict(
        population_size=population_size, max_generations=max_generations,
        elite_count=elite_count, crossover_fraction=crossover_fraction,
        mutation_scale=mutation_scale, mutation_shrink=mutation_shrink,
        function_tolerance=function_tolerance,
        max_stall_generations=max_stall_generations,
        log_genes=log_mask.tolist(), lower=lower.tolist(),
        upper=upper.tolist(), n_elite=n_elite, n_crossover=n_xover,
        n_mutation=n_mutate, n_parents=n_parents,
        initial_population_rows=0 if init is None else int(init.shape[0]),
        polish=bool(polish), polish_evaluations=polish_evaluations,
    )
    return GAResult(
        x=best_x, fun=float(best_f),
        best_per_generation=np.asarray(best_hist),
        mean_per_generation=np.asarray(mean_hist),
        n_evaluations=n_evals, n_generations=gen, stop_reason=stop_reason,
        population=population, scores=scores,
        seed=int(seed) if _is_int(seed) else None, options=options,
        score_history=np.array(history), ga_x=ga_x, ga_fun=float(ga_f),
        polish_evaluations=polish_used, polish_seconds=polish_seconds)
