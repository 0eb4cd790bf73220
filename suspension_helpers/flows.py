"""The flows two notebooks share, as one call each: the closing of the GA-LQR notebooks (02
quarter car, 05 full car) and of the GA-CB notebooks (03, 06), and the table of every GA-CB
optimum's modes. Each closing states the paper's claims of its section (claims.py), the
notebook's findings (its key findings first), shows them, and writes results.json; the
notebook holds the narrative and the calls.
"""
from __future__ import annotations

import time

from IPython.display import display

from . import claims, metrics, report
from .models import quarter_car
from .notebook_outputs import write_results

CORNERS = ("fl", "fr", "rl", "rr")


def _show(found, findings):
    """The ledger, the rule set under it, then the findings."""
    display(claims.ledger(found))
    display(report.markdown([claims.RULES_SENTENCE]))
    display(report.markdown(findings))


def _body_mode(P):
    """(frequency, damping ratio) of the passive quarter car's body mode."""
    return tuple(float(x[0]) for x in metrics.body_modes(quarter_car(P.params))["body"])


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


def stage_modes(combined: dict, stage_objectives: dict, runs: dict, paper_design: dict,
                label: str = "GA-CB {v}: {s}"):
    """Every GA-CB optimum (each stage and variant, as the combined objective's design), the
    passive car and the paper's design on the bump, with its modes: (metrics table, modes
    table) of ``metrics.compare_designs`` and ``report.mode_table``, under the physical
    objective's road."""
    every = {"passive (Table 2)": {},
             **{label.format(v=v, s=s): combined[v].as_dict(combined[v].design_vector(
                 stage_objectives[v, s].as_dict(run.x))) for (v, s), run in runs.items()},
             "GA-CB (paper)": paper_design}
    table = metrics.compare_designs(combined["physical"], every)
    return table, report.mode_table(table)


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
