"""Tests for suspension_helpers.ga (MATLAB-style vectorised GA)."""

import re

import numpy as np
import pytest

import suspension_helpers.ga as ga_mod
from suspension_helpers.ga import (
    GAOptions,
    GAResult,
    ga,
    gaussian_mutation,
    local_polish,
    offspring_counts,
    rank_scaling,
    scattered_crossover,
    stochastic_uniform_selection,
)


def sphere(X):
    return np.sum(X**2, axis=1)


def rastrigin(X):
    return 10.0 * X.shape[1] + np.sum(X**2 - 10.0 * np.cos(2 * np.pi * X), axis=1)


def log_bowl(X):
    return np.sum((np.log10(X) - 4.0) ** 2, axis=1)


class Recorder:
    """Vectorised fitness wrapper that keeps a copy of every population."""

    def __init__(self, f):
        self.f = f
        self.calls = []

    def __call__(self, X):
        self.calls.append(np.array(X, copy=True))
        return self.f(X)


# --------------------------------------------------------------------------
# offspring split, scaling, selection (stepGA / fitscalingrank / selectionstochunif)
# --------------------------------------------------------------------------

def test_offspring_counts_paper_defaults():
    assert offspring_counts(100, 5, 0.8) == (5, 76, 19)
    n_elite, n_x, n_m = offspring_counts(100, 5, 0.8)
    assert 2 * n_x + n_m == 171


def test_offspring_counts_uses_matlab_rounding():
    # 0.5 * 93 = 46.5: MATLAB round -> 47 (Python's round() would give 46)
    assert offspring_counts(98, 5, 0.5) == (5, 47, 46)
    assert offspring_counts(10, 0, 0.0) == (0, 0, 10)
    assert offspring_counts(10, 9, 1.0) == (9, 1, 0)


def test_rank_scaling_sums_to_n_parents_and_is_monotone():
    rng = np.random.default_rng(0)
    scores = rng.normal(size=100)
    e = rank_scaling(scores, 171)
    assert e.shape == (100,)
    assert e.sum() == pytest.approx(171.0, rel=1e-12)
    order = np.argsort(scores)
    # strictly decreasing expectation from best (lowest score) to worst
    assert np.all(np.diff(e[order]) < 0)
    # proportional to 1/sqrt(rank)
    ranks = np.arange(1, 101)
    np.testing.assert_allclose(e[order] * np.sqrt(ranks), e[order][0], rtol=1e-12)


def test_rank_scaling_puts_nonfinite_last():
    scores = np.array([3.0, np.nan, -1.0, np.inf, 2.0, -np.inf])
    e = rank_scaling(scores, 6)
    finite_min = e[[0, 2, 4]].min()
    assert np.all(e[[1, 3, 5]] < finite_min)
    assert e[2] == e.max()          # -1.0 is the best finite score


def test_stochastic_uniform_returns_n_parents():
    rng = np.random.default_rng(1)
    e = rank_scaling(rng.normal(size=100), 171)
    parents = stochastic_uniform_selection(e, 171, rng)
    assert parents.shape == (171,)
    assert parents.min() >= 0 and parents.max() <= 99
    assert np.issubdtype(parents.dtype, np.integer)


def test_stochastic_uniform_floor_ceil_property():
    """An individual with expectation e is picked floor(e) or ceil(e) times."""
    rng = np.random.default_rng(2)
    for _ in range(200):
        n = int(rng.integers(2, 60))
        n_parents = int(rng.integers(1, 3 * n))
        raw = rng.random(n) ** 3
        e = raw * (n_parents / raw.sum())
        counts = np.bincount(stochastic_uniform_selection(e, n_parents, rng),
                             minlength=n)
        assert counts.sum() == n_parents
        assert np.all(counts >= np.floor(e))
        assert np.all(counts <= np.ceil(e))


def test_stochastic_uniform_rank_scaled_population():
    rng = np.random.default_rng(3)
    e = rank_scaling(rng.normal(size=100), 171)
    for _ in range(50):
        counts = np.bincount(stochastic_uniform_selection(e, 171, rng), minlength=100)
        assert np.all((counts == np.floor(e)) | (counts == np.ceil(e)))


def test_ga_selects_171_parents_each_generation(monkeypatch):
    seen = []
    real = ga_mod.stochastic_uniform_selection

    def spy(expectation, n_parents, rng):
        out = real(expectation, n_parents, rng)
        seen.append((len(out), n_parents, float(np.sum(expectation))))
        return out

    monkeypatch.setattr(ga_mod, "stochastic_uniform_selection", spy)
    res = ga(sphere, -np.ones(3), np.ones(3), max_generations=7, seed=0,
             verbose=False)
    assert len(seen) == res.n_generations == 7
    for n_out, n_par, total in seen:
        assert n_out == n_par == 171
        assert total == pytest.approx(171.0)
    assert res.options["n_parents"] == 171
    assert (res.options["n_elite"], res.options["n_crossover"],
            res.options["n_mutation"]) == (5, 76, 19)


# --------------------------------------------------------------------------
# crossover and mutation
# --------------------------------------------------------------------------

def test_scattered_crossover_genes_come_from_parents():
    rng = np.random.default_rng(4)
    pop = rng.normal(size=(30, 8))
    parents = rng.integers(0, 30, size=2 * 500)
    kids = scattered_crossover(pop, parents, rng)
    assert kids.shape == (500, 8)
    p1 = pop[parents[0::2]]
    p2 = pop[parents[1::2]]
    from1 = kids == p1
    from2 = kids == p2
    assert np.all(from1 | from2)
    # the mask is a fair coin: about half the genes from each parent
    distinct = p1 != p2
    frac = from1[distinct].mean()
    assert 0.45 < frac < 0.55


def test_scattered_crossover_rejects_odd_parent_count():
    with pytest.raises(ValueError, match="even"):
        scattered_crossover(np.zeros((4, 2)), np.array([0, 1, 2]),
                            np.random.default_rng(0))


def test_gaussian_mutation_sd_and_shrink():
    rng = np.random.default_rng(5)
    pop = np.zeros((1, 2))
    lo, hi = np.array([-1e9, -1e9]), np.array([1e9, 1e9])   # no clipping
    parents = np.zeros(20000, dtype=int)
    # sd = scale * (1 - shrink*gen/G) * (hi - lo) = 1e-9 * 0.75 * 2e9 = 1.5
    kids = gaussian_mutation(pop, parents, rng, lo, hi, scale=1e-9,
                             shrink=0.5, generation=25, max_generations=50)
    assert kids.std(axis=0) == pytest.approx([1.5, 1.5], rel=0.03)
    # shrink=1 at the last generation => sd = 0 => children equal parents
    pop2 = rng.uniform(-1, 1, size=(10, 3))
    kids = gaussian_mutation(pop2, np.arange(10), rng, -np.ones(3), np.ones(3),
                             scale=1.0, shrink=1.0, generation=50,
                             max_generations=50)
    np.testing.assert_array_equal(kids, pop2)


def test_gaussian_mutation_clips_to_bounds():
    rng = np.random.default_rng(6)
    pop = rng.uniform(0, 1, size=(50, 4))
    kids = gaussian_mutation(pop, rng.integers(0, 50, 1000), rng, np.zeros(4),
                             np.ones(4), scale=1.0, shrink=0.0, generation=1,
                             max_generations=10)
    assert kids.min() >= 0.0 and kids.max() <= 1.0
    assert np.mean((kids == 0.0) | (kids == 1.0)) > 0.3   # clipping happened


@pytest.mark.parametrize("log_genes", [False, True, np.array([True, False, True])])
def test_no_individual_leaves_bounds(log_genes):
    lower = np.array([1.0, 1e-3, 0.5])
    upper = np.array([1.5e5, 2.0, 7.0])
    rec = Recorder(lambda X: np.sum(np.log10(np.abs(X) + 1.0), axis=1))
    res = ga(rec, lower, upper, population_size=40, max_generations=30,
             seed=11, log_genes=log_genes, verbose=False)
    assert len(rec.calls) == res.n_generations + 1 == 31
    allx = np.vstack(rec.calls)
    assert np.all(allx >= lower) and np.all(allx <= upper)
    assert np.all(res.population >= lower) and np.all(res.population <= upper)


# --------------------------------------------------------------------------
# optimisation quality
# --------------------------------------------------------------------------

def test_sphere_5d():
    # 100 individuals x 300 generations: measured 3.4e-4 for seed 0
    # (max 5.2e-4 over seeds 0..19); paper defaults 100x50 reach ~1e-2.
    res = ga(sphere, -5 * np.ones(5), 5 * np.ones(5), population_size=100,
             max_generations=300, max_stall_generations=300, seed=0,
             verbose=False)
    assert res.fun < 1e-3
    assert np.max(np.abs(res.x)) < 0.05
    assert res.fun == pytest.approx(sphere(res.x[None, :])[0])


def test_rastrigin_2d_fixed_seed():
    # measured for seed 0: f = 2.3e-3 at x = (-1.1e-3, -3.2e-3)
    res = ga(rastrigin, -5.12 * np.ones(2), 5.12 * np.ones(2),
             population_size=100, max_generations=300,
             max_stall_generations=300, seed=0, verbose=False)
    assert res.fun < 1e-2
    assert np.max(np.abs(res.x)) < 0.01


def test_rastrigin_2d_median_over_seeds():
    # measured over seeds 0..4: 2.3e-3, 1.4e-4, 6.4e-4, 5.6e-3, 2.3e-3
    funs = [ga(rastrigin, -5.12 * np.ones(2), 5.12 * np.ones(2),
               population_size=100, max_generations=300,
               max_stall_generations=300, seed=s, verbose=False).fun
            for s in range(5)]
    assert np.median(funs) < 1e-2
    assert max(funs) < 0.1


def test_log_genes_reach_optimum_and_fitness_sees_user_space():
    rec = Recorder(log_bowl)
    lower, upper = np.ones(3), 1.5e5 * np.ones(3)
    res = ga(rec, lower, upper, population_size=100, max_generations=50,
             log_genes=True, seed=0, verbose=False)
    np.testing.assert_allclose(np.log10(res.x), 4.0, atol=0.05)
    assert res.fun < 1e-2
    gen0 = rec.calls[0]
    # user space: values far beyond the log-space range [0, 5.18]
    assert gen0.max() > 1e3
    # log-uniform creation: ~58% below 1e3 (a linear one would give ~0.7%)
    assert np.mean(gen0 < 1e3) > 0.4
    # the returned population/x are in user space too
    assert res.population.max() > 10.0


def test_log_genes_mask_only_affects_selected_variables():
    rec = Recorder(lambda X: np.zeros(X.shape[0]))
    ga(rec, np.array([1.0, 1.0]), np.array([1e6, 1e6]), population_size=200,
       max_generations=1, log_genes=np.array([True, False]), seed=0,
       verbose=False)
    gen0 = rec.calls[0]
    assert np.mean(gen0[:, 0] < 1e3) > 0.3     # log-uniform
    assert np.mean(gen0[:, 1] < 1e3) < 0.05    # uniform


# --------------------------------------------------------------------------
# reproducibility, elitism, stopping, bookkeeping
# --------------------------------------------------------------------------

def _run(seed):
    return ga(rastrigin, -5.12 * np.ones(3), 5.12 * np.ones(3),
              population_size=30, max_generations=20, seed=seed, verbose=False)


def test_same_seed_identical_different_seed_different():
    a, b, c = _run(123), _run(123), _run(124)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.best_per_generation, b.best_per_generation)
    np.testing.assert_array_equal(a.population, b.population)
    assert a.fun == b.fun
    assert not np.array_equal(a.best_per_generation, c.best_per_generation)
    assert not np.array_equal(a.x, c.x)
    assert a.seed == 123


def test_generator_seed_equals_int_seed():
    a = _run(7)
    b = _run(np.random.default_rng(7))
    np.testing.assert_array_equal(a.population, b.population)
    assert b.seed is None


def test_elitism_best_is_non_increasing():
    res = ga(rastrigin, -5.12 * np.ones(4), 5.12 * np.ones(4),
             population_size=50, max_generations=60, seed=3, verbose=False)
    assert np.all(np.diff(res.best_per_generation) <= 0)
    assert res.best_per_generation[-1] < res.best_per_generation[0]
    assert res.fun == res.best_per_generation.min()


def test_result_bookkeeping():
    res = ga(sphere, -np.ones(2), np.ones(2), population_size=20,
             max_generations=10, seed=0, verbose=False)
    assert isinstance(res, GAResult)
    assert res.n_generations == 10
    assert res.n_evaluations == 20 * 11
    assert res.best_per_generation.shape == (11,)
    assert res.mean_per_generation.shape == (11,)
    assert np.all(res.mean_per_generation >= res.best_per_generation)
    assert res.population.shape == (20, 2) and res.scores.shape == (20,)
    np.testing.assert_allclose(res.scores, sphere(res.population))
    assert res.stop_reason == "maximum number of generations (10) reached"
    assert res.options["population_size"] == 20


def test_stall_stop_on_constant_fitness():
    res = ga(lambda X: np.ones(X.shape[0]), -np.ones(2), np.ones(2),
             population_size=20, max_generations=100,
             max_stall_generations=7, seed=0, verbose=False)
    assert res.n_generations == 7
    assert "stall" in res.stop_reason
    assert res.n_evaluations == 20 * 8


def test_initial_population_replaces_first_rows():
    init = np.array([[0.1, 0.2], [0.3, -0.4]])
    rec = Recorder(sphere)
    ga(rec, -np.ones(2), np.ones(2), population_size=10, max_generations=2,
       seed=0, initial_population=init, verbose=False)
    np.testing.assert_array_equal(rec.calls[0][:2], init)
    assert not np.array_equal(rec.calls[0][2:4], init)


# --------------------------------------------------------------------------
# non-finite fitness
# --------------------------------------------------------------------------

def test_nonfinite_scores_ranked_last_and_no_crash():
    def f(X):
        out = sphere(X)
        out[X[:, 0] > 0.0] = np.nan
        out[X[:, 1] > 0.5] = np.inf
        out[X[:, 1] < -0.8] = -np.inf     # treated as worst too
        return out

    res = ga(f, -np.ones(2), np.ones(2), population_size=40,
             max_generations=30, seed=0, verbose=False)
    assert np.isfinite(res.fun)
    assert res.x[0] <= 0.0 and -0.8 <= res.x[1] <= 0.5
    assert np.all(np.isfinite(res.best_per_generation))
    assert np.all(np.isfinite(res.mean_per_generation))
    # elites (first 5 rows of the final population) all have finite scores
    assert np.all(np.isfinite(res.scores[:5]))


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_a_fitness_never_finite_is_a_clear_error_not_a_result(value):
    """Issue 22: it used to return fun = nan and an arbitrary x, a result that passed silently."""
    with pytest.raises(ValueError, match=r"fitness returned no finite score for any of the 40 "
                                         r"designs evaluated in 4 generation\(s\)"):
        ga(lambda X: np.full(X.shape[0], value), -np.ones(2), np.ones(2),
           population_size=10, max_generations=3, seed=0, verbose=False)


@pytest.mark.parametrize("lower, upper", [(-1.7e308, 1.7e308), (0.0, 1e200), (-1e151, 0.0)])
def test_bounds_too_wide_to_compute_with_are_refused(lower, upper):
    """Bounds of +-1.7e308 used to give x = inf outside them (their span overflows)."""
    with pytest.raises(ValueError, match=r"lower and upper must lie within \[-1e\+150, 1e\+150\]"):
        ga(lambda X: X.sum(axis=1), np.full(2, lower), np.full(2, upper), population_size=10,
           max_generations=2, seed=0, verbose=False)


def test_fitness_wrong_shape_raises():
    with pytest.raises(ValueError, match=r"shape.*\(10, 1\)"):
        ga(lambda X: sphere(X)[:, None], -np.ones(2), np.ones(2),
           population_size=10, seed=0, verbose=False)


# --------------------------------------------------------------------------
# progress output
# --------------------------------------------------------------------------

def test_verbose_prints_one_line_per_generation(capsys):
    ga(sphere, -np.ones(2), np.ones(2), population_size=10, max_generations=4,
       seed=0, verbose=True)
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 5
    pat = re.compile(r"^gen +\d+/4  best \S+e[+-]\d+  mean \S+e[+-]\d+  evals \d+$")
    assert all(pat.match(line) for line in lines), lines
    assert lines[0].startswith("gen   0/4") and lines[-1].endswith("evals 50")


def test_quiet_and_progress_callback(capsys):
    calls = []
    res = ga(sphere, -np.ones(2), np.ones(2), population_size=10,
             max_generations=4, seed=0, verbose=False,
             progress=lambda g, b, m: calls.append((g, b, m)))
    assert capsys.readouterr().out == ""
    assert [c[0] for c in calls] == [0, 1, 2, 3, 4]
    np.testing.assert_array_equal([c[1] for c in calls], res.best_per_generation)
    np.testing.assert_array_equal([c[2] for c in calls], res.mean_per_generation)


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------

LO, HI = np.zeros(2), np.ones(2)


@pytest.mark.parametrize("kwargs, match", [
    (dict(lower=np.zeros(3)), "same length"),
    (dict(lower=np.zeros((2, 1))), "1-D"),
    (dict(lower=np.array([0.0, -np.inf])), "lower must be finite"),
    (dict(upper=np.array([1.0, np.nan])), "upper must be finite"),
    (dict(upper=np.array([1.0, 0.0])), "index 1"),
    (dict(population_size=1), "population_size"),
    (dict(population_size=10.0), "population_size"),
    (dict(population_size=True), "population_size"),
    (dict(max_generations=0), "max_generations"),
    (dict(elite_count=-1), "elite_count"),
    (dict(population_size=10, elite_count=10), r"elite_count.*\[0, 9\]"),
    (dict(crossover_fraction=1.1), "crossover_fraction"),
    (dict(crossover_fraction=-0.1), "crossover_fraction"),
    (dict(crossover_fraction=float("nan")), "crossover_fraction"),
    (dict(mutation_scale=-1.0), "mutation_scale"),
    (dict(mutation_shrink=1.5), "mutation_shrink"),
    (dict(function_tolerance=-1e-6), "function_tolerance"),
    (dict(max_stall_generations=0), "max_stall_generations"),
    (dict(log_genes=np.array([True, False, True])), "log_genes"),
    (dict(log_genes=np.array([1, 0])), "log_genes"),
    (dict(log_genes=True), r"log_genes.*lower > 0"),
    (dict(initial_population=np.zeros((3, 3))), "initial_population"),
    (dict(initial_population=np.full((2, 2), 2.0)), "initial_population"),
    (dict(population_size=4, elite_count=1, initial_population=np.zeros((5, 2))),
     "initial_population"),
    (dict(seed="abc"), "seed"),
    (dict(seed=-1), "seed"),
    (dict(progress=5), "progress"),
    (dict(polish=1), "parameter .polish. must be True, False or None"),
    (dict(polish=True, polish_evaluations=0), "polish_evaluations"),
    (dict(polish=True, polish_evaluations=10.0), "polish_evaluations"),
])
def test_validation_errors(kwargs, match):
    kw = dict(lower=LO, upper=HI)
    kw.update(kwargs)
    lower, upper = kw.pop("lower"), kw.pop("upper")
    called = []
    with pytest.raises(ValueError, match=match):
        ga(lambda X: called.append(1) or sphere(X), lower, upper,
           verbose=False, **kw)
    assert not called       # validation happens before any evaluation


def test_selected_parents_are_shuffled_then_split(monkeypatch):
    """stepGA: parents(randperm(...)); first 2*nXover to crossover, rest to mutation."""
    log = {"sel": [], "xo": [], "mut": []}
    real_sel = ga_mod.stochastic_uniform_selection
    real_xo = ga_mod.scattered_crossover
    real_mut = ga_mod.gaussian_mutation

    def sel(e, n, rng):
        out = real_sel(e, n, rng)
        log["sel"].append(out.copy())
        return out

    def xo(pop, parents, rng):
        log["xo"].append(np.array(parents))
        return real_xo(pop, parents, rng)

    def mut(pop, parents, rng, *a, **k):
        log["mut"].append(np.array(parents))
        return real_mut(pop, parents, rng, *a, **k)

    monkeypatch.setattr(ga_mod, "stochastic_uniform_selection", sel)
    monkeypatch.setattr(ga_mod, "scattered_crossover", xo)
    monkeypatch.setattr(ga_mod, "gaussian_mutation", mut)
    ga(sphere, -np.ones(2), np.ones(2), max_generations=3, seed=0, verbose=False)
    assert len(log["sel"]) == len(log["xo"]) == len(log["mut"]) == 3
    for s, x, m in zip(log["sel"], log["xo"], log["mut"]):
        assert np.all(np.diff(s) >= 0)          # selection is in wheel order
        assert x.size == 2 * 76 and m.size == 19
        used = np.concatenate([x, m])
        np.testing.assert_array_equal(np.sort(used), s)   # same multiset
        assert np.any(np.diff(used) < 0)        # ... but shuffled


# --------------------------------------------------------------------------
# the local polish after the GA (MATLAB HybridFcn)
# --------------------------------------------------------------------------

SHORT = dict(population_size=20, max_generations=5, verbose=False)   # stops well short


@pytest.mark.parametrize("log_genes", [False, True, np.array([True, False, True])])
def test_polish_never_leaves_the_bounds_when_the_minimum_lies_outside(log_genes):
    lower = np.array([1.0, 1e-3, 0.5])
    upper = np.array([1.5e5, 2.0, 7.0])
    target = np.array([1e7, 1e-6, 0.1])          # beyond upper, below lower, below lower
    rec = Recorder(lambda X: np.sum((np.log10(X) - np.log10(target)) ** 2, axis=1))
    res = ga(rec, lower, upper, seed=4, log_genes=log_genes, polish=True, **SHORT)
    polled = np.vstack(rec.calls[res.n_generations + 1:])
    assert polled.shape[0] == res.polish_evaluations > 0
    assert np.all(polled >= lower) and np.all(polled <= upper)
    assert np.all(res.x >= lower) and np.all(res.x <= upper)
    # pushed against the bounds it cannot pass
    np.testing.assert_allclose(res.x, [upper[0], lower[1], lower[2]], rtol=1e-4)


def test_polish_keeps_the_start_when_nothing_around_it_is_better():
    centre = np.array([0.2, -0.3, 0.4])
    kink = lambda X: np.sum(np.abs(X - centre), axis=1)        # sharp minimum, at x0
    x, fun, used = local_polish(kink, centre, 0.0, -np.ones(3), np.ones(3))
    assert used > 0 and fun == 0.0
    np.testing.assert_array_equal(x, centre)


def test_polish_ignores_unstable_and_nan_costs():
    x0 = np.array([0.5, 0.5])

    def cliff(X):                                # only x0 itself is a usable design
        J = np.where(np.all(X == x0, axis=1), 1.0, 1e12)
        J[::3] = np.nan
        return J

    x, fun, used = local_polish(cliff, x0, 1.0, np.zeros(2), np.ones(2))
    assert used > 0 and fun == 1.0
    np.testing.assert_array_equal(x, x0)


@pytest.mark.parametrize("fitness, lower, upper", [
    (sphere, -5 * np.ones(4), 5 * np.ones(4)),
    (rastrigin, -5.12 * np.ones(3), 5.12 * np.ones(3)),
    (lambda X: np.sum(np.abs(X - 0.3), axis=1) + 3 * (X[:, 0] > 0.5), -np.ones(3), np.ones(3)),
])
@pytest.mark.parametrize("seed", range(3))
def test_polish_is_never_worse_than_the_ga_best(fitness, lower, upper, seed):
    res = ga(fitness, lower, upper, seed=seed, polish=True, **SHORT)
    plain = ga(fitness, lower, upper, seed=seed, **SHORT)
    assert res.ga_fun == plain.fun and np.array_equal(res.ga_x, plain.x)  # the GA undisturbed
    assert res.fun <= res.ga_fun
    assert res.fun == fitness(res.x[None, :])[0]                           # an evaluated point


def test_polish_is_bit_reproducible_from_the_seed():
    def run(seed, global_seed=0):
        np.random.seed(global_seed)              # the global state must play no part
        res = ga(rastrigin, -5.12 * np.ones(4), 5.12 * np.ones(4), seed=seed, polish=True,
                 **SHORT)
        np.random.seed(None)
        return res

    a, b = run(7), run(7, global_seed=1)
    assert a.fun < a.ga_fun
    np.testing.assert_array_equal(a.x, b.x)
    assert a.fun == b.fun and a.polish_evaluations == b.polish_evaluations
    g1, g2 = run(np.random.default_rng(7)), run(np.random.default_rng(7))
    np.testing.assert_array_equal(g1.x, g2.x)
    assert not np.array_equal(run(8).x, a.x)
    x, fun, used = local_polish(rastrigin, a.ga_x, a.ga_fun, -5.12 * np.ones(4),
                                5.12 * np.ones(4))         # the polish alone: deterministic
    np.testing.assert_array_equal(x, a.x)
    assert fun == a.fun and used == a.polish_evaluations


def test_polish_improves_where_the_ga_stops_short():
    res = ga(sphere, -5 * np.ones(5), 5 * np.ones(5), seed=0, polish=True, **SHORT)
    assert res.ga_fun > 1e-2                     # 5 generations of 20: far from 0
    assert res.fun < 1e-9
    assert np.max(np.abs(res.x)) < 1e-4


def test_polish_with_log_genes_resolves_decades():
    lower, upper = np.ones(3), 1e6 * np.ones(3)
    res = ga(log_bowl, lower, upper, seed=0, log_genes=True, polish=True, **SHORT)
    assert res.ga_fun > 1e-3
    np.testing.assert_allclose(np.log10(res.x), 4.0, atol=1e-4)


def test_polish_counts_and_budget():
    rec = Recorder(sphere)
    res = ga(rec, -np.ones(3), np.ones(3), seed=0, polish=True, polish_evaluations=100,
             **SHORT)
    assert res.n_evaluations == 20 * 6          # the GA's own
    assert 0 < res.polish_evaluations <= 100
    assert sum(len(c) for c in rec.calls) == res.n_evaluations + res.polish_evaluations
    assert res.polish_seconds > 0
    assert res.options["polish"] is True and res.options["polish_evaluations"] == 100
    plain = ga(sphere, -np.ones(3), np.ones(3), seed=0, **SHORT)
    assert plain.polish_evaluations == 0 and plain.polish_seconds == 0.0
    assert plain.ga_fun == plain.fun and np.array_equal(plain.ga_x, plain.x)


def test_polish_rejects_a_start_outside_the_bounds():
    with pytest.raises(ValueError, match="x0"):
        local_polish(sphere, np.array([2.0, 0.0]), 4.0, -np.ones(2), np.ones(2))


def test_objective_optimise_and_notebook_parameters_pass_the_polish_on():
    from suspension_helpers.inputs import check_parameters
    from suspension_helpers.notebook_outputs import ga_summary
    from suspension_helpers.objectives import QuarterCarCB

    objective = QuarterCarCB(variant="physical")
    run = objective.optimise(GAOptions(population_size=10, max_generations=2, seed=0,
                                       polish=True, polish_evaluations=60))
    assert 0 < run.polish_evaluations <= 60 and run.fun <= run.ga_fun
    summary = ga_summary(objective, run)
    assert summary["cost"] == run.fun and summary["ga_cost"] == run.ga_fun
    assert summary["polish_gain"] == run.ga_fun - run.fun >= 0
    assert summary["polish_evaluations"] == run.polish_evaluations
    plain = objective.optimise(GAOptions(population_size=10, max_generations=2, seed=0, polish=False))
    assert plain.fun == run.ga_fun and "ga_cost" not in ga_summary(objective, plain)
    # None (the notebooks' default): the physical variant is polished, the printed one is not
    small = dict(population_size=10, max_generations=2, seed=0, polish_evaluations=60)
    assert objective.optimise(GAOptions(**small)).polish_evaluations > 0
    assert QuarterCarCB(variant="printed").optimise(GAOptions(**small)).polish_evaluations == 0
    inputs = check_parameters({"seed": 0, "polish": True, "polish_evaluations": 500}, "quarter")
    assert inputs.ga.polish is True and inputs.ga.polish_evaluations == 500
    with pytest.raises(ValueError, match="parameter 'polish' must be True, False or None"):
        check_parameters({"seed": 0, "polish": "yes"}, "quarter")


def test_optimiser_time_counts_every_design_the_ga_and_its_polish_evaluate():
    """OPTIMISER_TIME (the study's time breakdown, make bench) grows by exactly the designs
    of the run, polish included, and by a positive time."""
    before = dict(ga_mod.OPTIMISER_TIME)
    res = ga(rastrigin, -5.12 * np.ones(4), 5.12 * np.ones(4), seed=3, polish=True, **SHORT)
    after = ga_mod.OPTIMISER_TIME
    assert after["designs"] - before["designs"] == res.n_evaluations + res.polish_evaluations
    assert after["seconds"] > before["seconds"]
    assert after["seconds_on_workers"] == before["seconds_on_workers"]
