"""GA quality on the GA-CB problems: our GA (paper size) against differential evolution with ten
times the evaluations, and against the paper's published designs, over several seeds.

    .venv/bin/python bench/ga_quality.py [--seeds 5] [--quick]

Prints, for the quarter car (Ks, Cs, Kp, Ki, Kd) and the full car (16 variables), and for the
wheel constraint as printed and measured against the road: the median and worst GA cost over the
seeds, with linear and log-spaced gain genes, the DE cost, and the paper's design cost.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.optimize import differential_evolution

from suspension_helpers import objectives
from suspension_helpers.ga import ga


def problems(wheel):
    pub = objectives.published_designs()
    qc = objectives.QuarterCarCB(wheel_constraint=wheel)
    fc = objectives.FullCarCB(wheel_constraint=wheel)
    return {
        "quarter car": (qc, qc.design_vector(pub["quarter_car"]["ga_cb"])),
        "full car": (fc, fc.design_vector(pub["full_car"]["ga_cb"])),
    }


def log_mask(objective):
    return [v[:2] in ("kp", "ki", "kd") for v in objective.variables]


def run_de(objective, evaluations, seed):
    """scipy's differential evolution with about ``evaluations`` designs evaluated in all."""
    lower, upper = objective.bounds()
    popsize = 10                       # DE population = popsize * n_vars
    n_pop = popsize * len(lower)
    maxiter = max(1, evaluations // n_pop - 1)
    count = [0]

    def fitness(X):                    # vectorized=True: X has shape (n_vars, S)
        count[0] += X.shape[1]
        return objective(X.T)

    result = differential_evolution(
        fitness, list(zip(lower, upper)), popsize=popsize, maxiter=maxiter,
        tol=0, seed=seed, vectorized=True, polish=False, updating="deferred")
    return float(result.fun), count[0]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args(argv)
    seeds = list(range(args.seeds))
    for wheel in ("printed", "road"):
        for name, (objective, paper_x) in problems(wheel).items():
            lower, upper = objective.bounds()
            paper_J = float(objective(paper_x)[0])
            line = {}
            evals = 0
            for label, log in (("linear", False), ("log", log_mask(objective))):
                t0 = time.perf_counter()
                costs = []
                for s in seeds:
                    run = ga(objective, lower, upper, seed=s, verbose=False, log_genes=log)
                    costs.append(run.fun)
                    evals = run.n_evaluations
                line[label] = (np.median(costs), np.max(costs), (time.perf_counter() - t0) / len(seeds))
            t0 = time.perf_counter()
            de_J, de_evals = run_de(objective, 10 * evals, seed=0)
            de_time = time.perf_counter() - t0
            print(f"\n{name}, wheel_constraint={wheel!r}: paper design J = {paper_J:.6g}")
            for label, (median, worst, seconds) in line.items():
                print(f"  GA {label:6s} genes over {len(seeds)} seeds: median {median:.6g}, worst "
                      f"{worst:.6g} ({evals} evaluations, {seconds:.1f} s a run); median/DE = "
                      f"{median / de_J:.4f}, worst/DE = {worst / de_J:.4f}")
            print(f"  DE ({de_evals} evaluations, {de_time:.1f} s): J = {de_J:.6g}")


if __name__ == "__main__":
    main()
