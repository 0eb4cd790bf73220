"""GA quality: our GA (paper size) without and with the local polish (MATLAB's HybridFcn,
``ga(..., polish=True)``) against scipy's differential evolution with ten times the GA's
evaluations, over several seeds, on every objective the notebooks optimise.

    .venv/bin/python bench/ga_quality.py [--seeds 5] [--quick] [--objectives QuarterCarCB,...]
                                         [--variants printed,physical] [--polish-evaluations N]

Objectives: ``QuarterCarLQR``, ``QuarterCarCB`` (ks, cs, kp, ki, kd: the notebooks' stage 3),
``FullCarLQR``, ``FullCarCB`` (all 16 variables), each built as ``cls(variant=...)``, so the
variants' definitions may change without touching this file. Each seed runs the GA once with
the polish: its cost before the polish (``GAResult.ga_fun``) is the unpolished result, which
the polish does not change. Prints one markdown table: the median and worst GA/DE ratio over
the seeds without and with the polish, the polish's evaluations and seconds per run, the GA's
own seconds per run, DE's cost, the best cost found by any run (DE or polished GA) and the
polished runs' median and worst against it (where DE falls short, as on the physical full
car's GA-CB, this is the comparison that says something).

BLAS runs single-threaded throughout (as ``simulation`` does inside each simulation), so the
times measure the algorithms: the LQR objectives' infinite-horizon tail
(``objectives.lyapunov_tail``) multiplies its matrices outside that limit, and with two BLAS
threads on a busy two-core machine one evaluation took up to ten times as long.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from scipy.optimize import differential_evolution

from suspension_helpers import objectives
from suspension_helpers.ga import DEFAULT_POLISH_EVALUATIONS, ga
from suspension_helpers.simulation import single_threaded_blas

OBJECTIVES = ("QuarterCarLQR", "QuarterCarCB", "FullCarLQR", "FullCarCB")
VARIANTS = ("printed", "physical")


def gain_mask(objective, log_genes: bool) -> np.ndarray:
    """True for the variables searched on a log scale: the PID gains, with ``log_genes``."""
    return np.array([log_genes and objectives.kind(v) in ("kp", "ki", "kd")
                     for v in objective.variables])


def run_de(objective, evaluations, seed, log_genes: bool = False):
    """scipy's differential evolution with about ``evaluations`` designs evaluated in all, in
    the same search space as the GA (the gains as log10 with ``log_genes``)."""
    lower, upper = objective.bounds()
    log = gain_mask(objective, log_genes)
    low = np.where(log, np.log10(lower), lower)
    high = np.where(log, np.log10(upper), upper)
    popsize = 10                       # DE population = popsize * n_vars
    n_pop = popsize * len(lower)
    maxiter = max(1, evaluations // n_pop - 1)
    count = [0]

    def fitness(G):                    # vectorized=True: G has shape (n_vars, S)
        count[0] += G.shape[1]
        X = G.T.copy()
        X[:, log] = 10.0 ** X[:, log]
        return objective(np.clip(X, lower, upper))

    result = differential_evolution(
        fitness, list(zip(low, high)), popsize=popsize, maxiter=maxiter,
        tol=0, seed=seed, vectorized=True, polish=False, updating="deferred")
    return float(result.fun), count[0]


def measure(name, variant, seeds, polish_evaluations, log_genes=None):
    """One row of the table: GA runs (with the polish) on ``seeds`` and one DE run, both in the
    search space the notebooks use (``log_genes`` None: the objective's own choice, log-scaled
    gains for the physical variant, ``objectives._Objective.wants_true_optimum``)."""
    objective = getattr(objectives, name)(variant=variant)
    lower, upper = objective.bounds()
    log_genes = objective.wants_true_optimum if log_genes is None else log_genes
    log = gain_mask(objective, log_genes)
    runs, ga_seconds = [], []
    for seed in seeds:
        start = time.perf_counter()
        run = ga(objective, lower, upper, seed=seed, verbose=False, log_genes=np.array(log),
                 polish=True, polish_evaluations=polish_evaluations)
        ga_seconds.append(time.perf_counter() - start - run.polish_seconds)
        runs.append(run)
        print(f"  {name} {variant} seed {seed}: GA {run.ga_fun:.6g} -> polished {run.fun:.6g} "
              f"(+{run.polish_evaluations} evaluations, {run.polish_seconds:.1f} s)",
              file=sys.stderr, flush=True)
    start = time.perf_counter()
    de_cost, de_evaluations = run_de(objective, 10 * runs[0].n_evaluations, seed=0,
                                     log_genes=log_genes)
    print(f"  {name} {variant} DE: {de_cost:.6g} ({de_evaluations} evaluations, "
          f"{time.perf_counter() - start:.0f} s)", file=sys.stderr, flush=True)
    unpolished = np.array([r.ga_fun for r in runs]) / de_cost
    polished = np.array([r.fun for r in runs]) / de_cost
    best = min(de_cost, min(r.fun for r in runs))
    against_best = np.array([r.fun for r in runs]) / best
    return dict(objective=name, variant=variant, n_vars=len(lower),
                ga_median=np.median(unpolished), ga_worst=unpolished.max(),
                polished_median=np.median(polished), polished_worst=polished.max(),
                polish_evaluations=np.mean([r.polish_evaluations for r in runs]),
                polish_seconds=np.mean([r.polish_seconds for r in runs]),
                ga_evaluations=runs[0].n_evaluations, ga_seconds=np.mean(ga_seconds),
                de_cost=de_cost, de_evaluations=de_evaluations, best=best,
                median_vs_best=np.median(against_best), worst_vs_best=against_best.max())


def _ratio(value) -> str:
    return f"{value:.4f}" if value >= 0.01 else f"{value:.1e}"


def table(rows, n_seeds) -> str:
    """The rows as a markdown table."""
    head = ["objective", "variant", "GA/DE median", "GA/DE worst", "polished/DE median",
            "polished/DE worst", "polish evaluations", "polish s/run", "GA s/run", "DE cost",
            "best found", "polished/best median", "polished/best worst"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lines.append(
            f"| {r['objective']} ({r['n_vars']}) | {r['variant']} | {_ratio(r['ga_median'])} | "
            f"{_ratio(r['ga_worst'])} | {_ratio(r['polished_median'])} | "
            f"{_ratio(r['polished_worst'])} | "
            f"{r['polish_evaluations']:.0f} | {r['polish_seconds']:.2f} | "
            f"{r['ga_seconds']:.2f} | {r['de_cost']:.6g} | {r['best']:.6g} | "
            f"{r['median_vs_best']:.4f} | {r['worst_vs_best']:.4f} |")
    r = rows[0]
    lines.append(f"\n{n_seeds} seeds; GA: population 100, 50 generations, "
                 f"{r['ga_evaluations']} evaluations a run, the gains on a log scale for the "
                 f"physical variant (as the notebooks search them) and linear for the printed; DE: "
                 f"scipy's "
                 f"differential_evolution (seed 0, popsize 10, no polish) with 10 times the "
                 f"GA's evaluations; GA/DE and polished/DE: cost / DE cost; polished/best: "
                 f"polished cost / the best cost any run (DE or polished GA) found; "
                 f"polish s/run and GA s/run: seconds per GA run, single-threaded BLAS.")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=None,
                        help="GA seeds 0..N-1 (default 5, --quick 2)")
    parser.add_argument("--quick", action="store_true",
                        help="2 seeds and the quarter car only (unless --seeds/--objectives)")
    parser.add_argument("--objectives", default=None,
                        help=f"comma-separated, from {','.join(OBJECTIVES)} (default all)")
    parser.add_argument("--variants", default=",".join(VARIANTS),
                        help="comma-separated, from printed,physical (default both)")
    parser.add_argument("--polish-evaluations", type=int, default=DEFAULT_POLISH_EVALUATIONS)
    parser.add_argument("--log-genes", choices=("variant", "yes", "no"), default="variant",
                        help="log10 genes for the gains: each variant's own (default), or all/none")
    args = parser.parse_args(argv)
    names = (args.objectives.split(",") if args.objectives
             else OBJECTIVES[:2] if args.quick else OBJECTIVES)
    variants = args.variants.split(",")
    for value, allowed in [(n, OBJECTIVES) for n in names] + [(v, VARIANTS) for v in variants]:
        if value not in allowed:
            parser.error(f"{value!r} is not one of {', '.join(allowed)}")
    n_seeds = args.seeds or (2 if args.quick else 5)
    with single_threaded_blas():
        log_genes = {"variant": None, "yes": True, "no": False}[args.log_genes]
        rows = [measure(name, variant, range(n_seeds), args.polish_evaluations, log_genes)
                for name in names for variant in variants]
    print(table(rows, n_seeds))


if __name__ == "__main__":
    main()
