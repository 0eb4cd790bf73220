"""The steps two notebooks share, as one call each, so that the quarter car's notebook and the
full car's run the same flow: the GA runs, the costs beside the paper's design, the passive car
against the active one (Figures 6-9), the modes, the constraints (GA-LQR: notebooks 02 and 05;
GA-CB: 03 and 06), and each notebook's closing. A closing states the paper's claims of its
section (claims.py), the notebook's findings (its key findings first), shows them, and writes
results.json; the notebook holds the narrative and the calls.
"""
from __future__ import annotations

import time

from IPython.display import display

import pandas as pd

from . import claims, metrics, objectives, plotting, report
from .models import full_car, quarter_car
from .notebook_outputs import save_figure, write_results
from .parameters import published_designs
from .simulation import simulate_frame

CORNERS = ("fl", "fr", "rl", "rr")


def _show(found, findings):
    """The ledger, the rule set under it, then the findings."""
    display(claims.ledger(found))
    display(report.markdown([claims.RULES_SENTENCE]))
    display(report.markdown(findings))


def _body_mode(P):
    """(frequency, damping ratio) of the passive quarter car's body mode."""
    return tuple(float(x[0]) for x in metrics.body_modes(quarter_car(P.params))["body"])


def ga_cb_stages(cls, stages: dict, P, bounds: dict, variants=("printed", "physical"), **options):
    """The GA-CB objective ``cls`` (``objectives.QuarterCarCB`` or ``FullCarCB``) of every
    (variant, stage), each stage over its own variables with its own entries of ``bounds``
    (``objectives.stage_bounds``) and the objective's ``options`` (alpha, comfort, ...);
    returns them and, by variant, the last stage's (every variable): (stage objectives, combined)."""
    by_stage = objectives.stage_bounds(bounds, stages)
    every = {(v, stage): cls(chosen, P.params, P.road, variant=v, bounds=by_stage[stage], **options)
             for v in variants for stage, chosen in stages.items()}
    last = list(stages)[-1]
    return every, {v: every[v, last] for v in variants}


def optimise(objectives_by_key: dict, P, final_stage: str | None = None) -> tuple[dict, list]:
    """One GA run (``P.ga``, ``P.log_genes``) on each objective, the runs' table shown; returns
    the runs and the sentences on optima at a bound of the search box (of every run, or with
    GA-CB's stages, keyed ``(variant, stage)``, of the ``final_stage``'s)."""
    runs = {key: objective.optimise(P.ga, log_gains=P.log_genes) for key, objective in objectives_by_key.items()}
    if final_stage is None:
        best = {v: objectives_by_key[v].as_dict(run.x) for v, run in runs.items()}
        display(report.ga_runs_table(runs, best))
        bounds_found = [s for v, run in runs.items()
                        for s in report.on_bounds(objectives_by_key[v], run.x, f"the {v} optimum")]
    else:
        display(report.ga_runs_table(runs))
        last = " (stage 3)" if final_stage.startswith("3 ") else ""
        bounds_found = [s for (v, stage), run in runs.items() if stage == final_stage
                        for s in report.on_bounds(objectives_by_key[v, stage], run.x, f"the {v} optimum{last}")]
    return runs, bounds_found


def ga_lqr_costs(model: str, lqr: dict, runs: dict) -> tuple[dict, "pd.DataFrame"]:
    """Each variant's GA-LQR optimum and the paper's gains (Table 3 quarter car, Table 4 full
    car) beside the passive car: every design's cost J under each variant's objective, with its
    gains, shown; returns (the designs by label, the costs)."""
    table = "Table 3" if model == "quarter" else "Table 4"
    designs = {**{f"GA-LQR {v} (this study)": lqr[v].as_dict(run.x) for v, run in runs.items()},
               f"GA-LQR (paper {table})": published_designs()[f"{model}_car"]["ga_lqr"]}
    costs = objectives.cross_costs({f"J ({v})": lqr[v] for v in lqr}, {"passive (Table 2)": {}, **designs})
    gains = "gains" if model == "quarter" else "twelve gains"
    display(report.titled(costs.join(pd.DataFrame(designs).T),
                          f"Each design's cost J under each variant's objective, with its {gains}", "design"))
    return designs, costs


def ga_cb_costs(combined: dict, best: dict, paper_design: dict) -> "pd.DataFrame":
    """The passive car, each variant's GA-CB optimum and the paper's design: every design's cost
    J under each variant's objective, shown and returned."""
    costs = objectives.cross_costs({f"J ({v})": combined[v] for v in combined},
                                   {"passive (Table 2)": {}, **{f"GA-CB {v} (this study)": best[v] for v in best},
                                    "GA-CB (paper)": paper_design})
    display(report.titled(costs, "Each design's cost J under each variant's objective", "design"))
    return costs


def constraints_beside_the_paper(combined: dict, best: dict, paper_design: dict, meanings: dict,
                                 title: str) -> "pd.DataFrame":
    """Every GA-CB constraint g of each variant's optimum and of the paper's design (violated
    when above 0) and whether it binds, as one table (``meanings``: the constraints' own,
    ``objectives.QUARTER_CAR_CONSTRAINTS`` or ``FULL_CAR_CONSTRAINTS``), shown and returned."""
    frames = []
    for v in combined:
        frame = combined[v].evaluate(combined[v].design_vector(best[v])).constraints_frame(0, meanings)
        paper_frame = combined[v].evaluate(combined[v].design_vector(paper_design)).constraints_frame(0)
        frames.append(frame[["meaning", "g", "binds"]].join(paper_frame[["g"]].rename(columns={"g": "g (paper design)"}))
                      .rename(columns={"g": f"g ({v})", "binds": f"binds ({v})", "g (paper design)": f"g paper ({v})"}))
    constraints = frames[0].join(frames[1].drop(columns="meaning"))
    display(report.titled(constraints, title, "constraint"))
    return constraints


def passive_against_active(model: str, P, system, method: str, figure: str, stem: str, output_dir) -> None:
    """Figures 6-9: the passive car of Table 2 against ``system`` (the printed variant's
    ``method`` optimum) on the paper's bump, saved as ``stem`` (the full car's body and wheels
    as ``stem_body`` and ``stem_wheels``) and shown."""
    passive = simulate_frame(quarter_car(P.params) if model == "quarter" else full_car(P.params), P.road)
    active = simulate_frame(system, P.road)
    labels = ("passive (Table 2)", f"{method} printed (this study)")
    if model == "quarter":
        fig = plotting.quarter_car_figure(passive, active, labels=labels, title=f"{figure}: quarter car, {method}")
        display(save_figure(fig, output_dir, stem, alt=f"{figure}: quarter car, road, travel, sprung and unsprung "
                                                       f"displacement, passive against the {method} design"))
        return
    body, wheels = plotting.full_car_figures(passive, active, labels=labels, title=f"{figure}: full car, {method}")
    display(save_figure(body, output_dir, f"{stem}_body", alt=f"{figure}: full car body, road under each wheel, "
                                                             f"pitch, roll and heave, passive against {method}"))
    display(save_figure(wheels, output_dir, f"{stem}_wheels", alt=f"{figure}: full car wheels, travel and unsprung "
                                                                 f"displacement at each corner, passive against {method}"))


def modes(table, title: str = "The closed loop's modes of every design") -> "pd.DataFrame":
    """The closed loop's modes of every design of a metrics table (``report.mode_table``) and
    the sentence on those near the stability boundary, shown; returns the modes."""
    mode_table = report.mode_table(table)
    display(report.titled(mode_table, title, "design"))
    display(report.markdown(report.near_boundary(table)))
    return mode_table


def ga_lqr_conclusion(model: str, name: str, P, lqr: dict, runs: dict, costs, table, modes,
                      bounds_found: list, started: float, output_dir) -> list:
    """Notebooks 02 and 05: sections 5.1 / 5.3's claims and the conclusions' on the GA, the
    findings, results.json; returns the claims."""
    variants = tuple(lqr)
    paper = "GA-LQR (paper Table 3)" if model == "quarter" else "GA-LQR (paper Table 4)"
    ours = {v: table.loc[f"GA-LQR {v} (this study)"] for v in variants}
    found = (claims.quarter_car_active(table.loc["passive"], ours, "GA-LQR", _body_mode(P))
             if model == "quarter" else claims.full_car_active(table.loc["passive"], ours, "GA-LQR"))
    cost = lambda label: {v: float(costs.loc[label, f"J ({v})"]) for v in variants}  # noqa: E731
    found += claims.optimisation("qc_lqr" if model == "quarter" else "fc_lqr", "conclusions",
                                 {v: cost(f"GA-LQR {v} (this study)")[v] for v in variants},
                                 cost("passive (Table 2)"), cost(paper), rows=ours)
    a_w = {label: float(table.loc[label, "a_w"]) for label in table.index}
    printed, physical = "GA-LQR printed (this study)", "GA-LQR physical (this study)"
    key = [f"On the paper's bump the GA-LQR optimum of the printed cost lowers the "
           f"{'body' if model == 'quarter' else 'heave'} a_w from {a_w['passive']:.3g} to "
           f"{a_w[printed]:.3g} m/s² ({100 * (a_w[printed] / a_w['passive'] - 1):+.1f} %; "
           f"physical cost: {a_w[physical]:.3g} m/s²) at a cost J of {runs['printed'].fun:.4g}, "
           f"against {cost(paper)['printed']:.4g} for the paper's gains."]
    findings = list(key)
    for v in variants:
        findings += report.worse_than_passive(table, "passive", f"GA-LQR {v} (this study)")
    findings += bounds_found + report.near_boundary(table) + report.outside_model_on_the_bump(table)
    _show(found, findings)
    results = {
        "claims": found, "findings": findings, "key_findings": key,
        "headline": {**{f"GA-LQR cost J of this study's optimum, {v} objective [-]": runs[v].fun
                        for v in variants},
                     **{f"GA-LQR cost J of the paper's gains, {v} objective [-]": cost(paper)[v]
                        for v in variants}},
        "paper_cost": cost(paper), "cross_costs": costs.to_dict(orient="index"),
        "horizon_s": P.road.settings.horizon, "metrics": table.to_dict(orient="index"),
        "modes": modes.to_dict(orient="index"), "run_time_s": time.perf_counter() - started,
    }
    write_results(output_dir, name, results, inputs=P,
                  runs={f"GA-LQR {v}": (lqr[v], runs[v]) for v in variants})
    return found


def every_stage(combined: dict, stage_objectives: dict, runs: dict, paper_design: dict,
                label: str = "GA-CB {v}: {s}"):
    """Every GA-CB optimum (each stage and variant, as the combined objective's design), the
    passive car and the paper's design on the bump: the metrics table of
    ``metrics.compare_designs`` under the physical objective's road (its modes: :func:`modes`)."""
    every = {"passive (Table 2)": {},
             **{label.format(v=v, s=s): combined[v].as_dict(combined[v].design_vector(
                 stage_objectives[v, s].as_dict(run.x))) for (v, s), run in runs.items()},
             "GA-CB (paper)": paper_design}
    return metrics.compare_designs(combined["physical"], every)


def ga_cb_conclusion(model: str, name: str, P, stage_objectives: dict, combined: dict,
                     runs: dict, best: dict, costs, table, constraints, modes,
                     bounds_found: list, started: float, output_dir, stages=None,
                     paper_frequency: float | None = None, paper_design: dict | None = None) -> list:
    """Notebooks 03 and 06: sections 5.2 / 5.4's claims and the conclusions' on the GA (and
    the full car's constraint claims), the findings, results.json; returns the claims.
    ``stages`` (quarter car) names the stages whose costs the conclusions compare;
    ``paper_frequency`` the paper's design's damped ride frequency by its own formula."""
    variants = tuple(combined)
    final = list(dict.fromkeys(s for _, s in runs))[-1]
    passive = table.loc["passive (Table 2)"]
    ours = {v: table.loc[f"GA-CB {v} (this study)"] for v in variants}
    cost = lambda label: {v: float(costs.loc[label, f"J ({v})"]) for v in variants}  # noqa: E731
    optimum = {v: cost(f"GA-CB {v} (this study)")[v] for v in variants}
    if model == "quarter":
        found = claims.quarter_car_active(passive, ours, "GA-CB", _body_mode(P))
        found += claims.optimisation("qc_cb", "conclusions", optimum, cost("passive (Table 2)"),
                                     cost("GA-CB (paper)"), rows=ours,
                                     stages={v: {s: runs[v, s].fun for s in stages} for v in variants})
        force = {label: float(table.loc[label, "peak_force"]) for label in table.index}
    else:
        found = claims.full_car_active(passive, ours, "GA-CB", P.road.end_of_input)
        found += claims.optimisation("fc_cb", "conclusions", optimum, cost("passive (Table 2)"),
                                     cost("GA-CB (paper)"), rows=ours)
        # the constraints each design was optimised under, and its frequencies on the closed
        # loop (the physical variant's g15-g20)
        closed_loop = {v: combined["physical"].evaluate(combined["physical"].design_vector(best[v]))
                       .constraints_frame(0)["g"].to_dict() for v in variants}
        found += claims.full_car_constraints(passive, ours, {v: constraints[f"g ({v})"].to_dict()
                                                             for v in variants}, closed_loop)
        force = {label: max(float(table.loc[label, f"peak_force_{c}"]) for c in CORNERS)
                 for label in table.index}
    a_w = {label: float(table.loc[label, "a_w"]) for label in table.index}
    physical, printed = "GA-CB physical (this study)", "GA-CB printed (this study)"
    wheel = "g5" if model == "quarter" else "g11"
    key = [f"Under the physical objective the GA-CB optimum has a "
           f"{'body' if model == 'quarter' else 'heave'} a_w of {a_w[physical]:.3g} m/s² against "
           f"{a_w['passive (Table 2)']:.3g} passive "
           f"({100 * (a_w[physical] / a_w['passive (Table 2)'] - 1):+.1f} %), a peak actuator force of "
           f"{force[physical]:.3g} N and a smallest closed-loop damping ratio of "
           f"{float(table.loc[physical, 'smallest_damping_ratio']):.2g}.",
           f"Under the objective as printed its optimum costs J = {runs['printed', final].fun:.4g} "
           f"(a_w {a_w[printed]:.3g} m/s²): the wheel limit |Zu| <= 0.07 m cannot hold on the 0.1 m "
           f"bump ({wheel} = {float(constraints.loc[wheel, 'g (printed)']):+.3f} m), so the penalty, "
           f"not comfort, decides it; the paper's own design costs {cost('GA-CB (paper)')['printed']:.4g} "
           "under the same objective."]
    findings = list(key)
    for v in variants:
        findings += report.worse_than_passive(table, "passive (Table 2)", f"GA-CB {v} (this study)")
    findings += bounds_found + report.near_boundary(table) + report.outside_model_on_the_bump(table)
    if paper_frequency is not None:
        findings.append(
            f"Table 5's Ks = {paper_design['ks']:g} N/m gives the paper's design a damped ride "
            f"frequency of {paper_frequency:.2f} Hz by the paper's own formula, "
            + ("outside its g6 window [0.8, 1.5] Hz: it pays the g6 penalty under its own objective."
               if not 0.8 <= paper_frequency <= 1.5 else "inside its g6 window [0.8, 1.5] Hz."))
    _show(found, findings)
    results = {
        "claims": found, "findings": findings, "key_findings": key,
        "headline": {**{f"GA-CB cost J of the optimum (springs, dampers and gains), {v} objective [-]":
                        runs[v, final].fun for v in variants},
                     **{f"GA-CB cost J of the paper's design, {v} objective [-]": cost("GA-CB (paper)")[v]
                        for v in variants}},
        "horizon_s": P.road.settings.horizon, "paper_cost": cost("GA-CB (paper)"),
        "cross_costs": costs.to_dict(orient="index"),
        "constraints": constraints.drop(columns="meaning").to_dict(orient="index"),
        "metrics": table.to_dict(orient="index"), "modes": modes.to_dict(orient="index"),
        "run_time_s": time.perf_counter() - started,
    }
    write_results(output_dir, name, results, inputs=P,
                  runs={f"{v}: {s}": (stage_objectives[v, s], run) for (v, s), run in runs.items()})
    return found
