"""GA quality on the GA-CB problems (issue: "at least as good as the paper's designs").

A paper-size run (population 100, 50 generations, 5100 evaluations, the notebooks' seed) must
reach a cost within 2 % of what scipy's differential evolution reaches with ten times the
evaluations, within 1 % after the local polish (``polish=True``, MATLAB's HybridFcn), and a
lower cost than the paper's published design under the same objective. The table over every
objective, variant and 5 seeds is ``make quality`` (bench/ga_quality.py).
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from suspension_helpers import objectives, parameters
from suspension_helpers.ga import ga

pytestmark = pytest.mark.slow
SEED = 2024
_spec = importlib.util.spec_from_file_location(
    "ga_quality", Path(__file__).resolve().parents[1] / "bench" / "ga_quality.py")
ga_quality = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ga_quality)


@pytest.mark.parametrize("model,wheel", [("quarter", "printed"), ("quarter", "road"),
                                         ("full", "printed")])
def test_ga_within_two_percent_of_de_and_beats_the_paper(model, wheel):
    pub = parameters.published_designs()
    if model == "quarter":
        objective = objectives.QuarterCarCB(wheel_constraint=wheel)
        paper = objective.design_vector(pub["quarter_car"]["ga_cb"])
    else:
        objective = objectives.FullCarCB(wheel_constraint=wheel)
        paper = objective.design_vector(pub["full_car"]["ga_cb"])
    lower, upper = objective.bounds()
    run = ga(objective, lower, upper, seed=SEED, verbose=False, polish=True)
    assert run.n_evaluations == 5100
    de_cost, de_evaluations = ga_quality.run_de(objective, 10 * run.n_evaluations, seed=0)
    assert de_evaluations >= 10 * run.n_evaluations - 10 * len(lower)
    assert run.ga_fun <= 1.02 * de_cost, f"GA {run.ga_fun:.6g} vs DE {de_cost:.6g}"
    assert run.fun <= 1.01 * de_cost, f"polished GA {run.fun:.6g} vs DE {de_cost:.6g}"
    paper_cost = float(objective(paper)[0])
    assert run.ga_fun < paper_cost
