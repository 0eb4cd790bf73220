"""The notebooks' steps, as one call each, so that a notebook holds the narrative and the calls,
and the quarter car's notebook and the full car's run the same flow. Its sections, in notebook
order: the GA notebooks (the GA runs, the costs beside the paper's design, the passive car
against the active one, Figures 6-9, the modes, the constraints, the closings; GA-LQR: 02 and 05,
GA-CB: 03 and 06), the passive notebooks (01 and 04: Table 2 and the frequency formulas, the
road, beyond the bump, the closings), every design compared (07), every design on ISO 8608 roads
(08) and the explorer's moves (10). Notebooks 09, 11 and 12 have their own modules
(``design_space_flows``, ``robustness_flows``, ``actuator_flows``). A closing states the paper's
claims of its section (claims.py), the notebook's findings (its key findings first), shows them,
and writes results.json.
"""
from __future__ import annotations

import time

import numpy as np
import pandas as pd
from IPython.display import display

from . import claims, metrics, objectives, plotting, report
from .comfort import comfort_band
from .frequency import invariant_points, transmissibility
from .models import full_car, quarter_car
from .notebook_outputs import save_figure, write_results
from .parameters import FullCarParameters, QuarterCarParameters, published_designs
from .random_roads import RandomRoadSettings, full_car_random_road, quarter_car_random_road
from .ride_response import simulated_response, stationary_response
from .roads import full_car_road, quarter_car_road
from .simulation import simulate, simulate_frame

CORNERS = ("fl", "fr", "rl", "rr")
# the labels of each variant's GA-CB optimum among the study's designs (report.named_designs)
GA_CB = {"printed": "GA-CB printed", "physical": "GA-CB physical"}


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


def optimise(objectives_by_key: dict, P, final_stage: str | None = None,
             optimum: str = "the {v} optimum") -> tuple[dict, list]:
    """One GA run (``P.ga``, ``P.log_genes``) on each objective, the runs' table shown; returns
    the runs and the sentences on optima at a bound of the search box (of every run, or with
    GA-CB's stages, keyed ``(variant, stage)``, of the ``final_stage``'s), each naming its
    optimum as ``optimum`` says for its variant ``v``."""
    runs = {key: objective.optimise(P.ga, log_gains=P.log_genes) for key, objective in objectives_by_key.items()}
    if final_stage is None:
        best = {v: objectives_by_key[v].as_dict(run.x) for v, run in runs.items()}
        display(report.ga_runs_table(runs, best))
        bounds_found = [s for v, run in runs.items()
                        for s in report.on_bounds(objectives_by_key[v], run.x, optimum.format(v=v))]
    else:
        display(report.ga_runs_table(runs))
        bounds_found = [s for (v, stage), run in runs.items() if stage == final_stage
                        for s in report.on_bounds(objectives_by_key[v, stage], run.x, optimum.format(v=v))]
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


def _stage_designs(combined: dict, stage_objectives: dict, runs: dict, label: str) -> dict:
    """Each (variant, stage) run's optimum as the whole design it is, in the combined objective's
    variables (those a stage does not search at the vehicle's values or 0), named
    ``label.format(v=variant, s=stage)``, in the runs' order."""
    return {label.format(v=v, s=s): combined[v].as_dict(combined[v].design_vector(stage_objectives[v, s].as_dict(run.x)))
            for (v, s), run in runs.items()}


def ga_cb_designs(best: dict, paper_design: dict) -> dict:
    """The designs the GA-CB notebooks compare, by label: the passive car of Table 2, each
    variant's optimum (*best*) and the paper's design."""
    return {"passive (Table 2)": {}, **{f"GA-CB {v} (this study)": best[v] for v in best},
            "GA-CB (paper)": paper_design}


def stage_optima(combined: dict, stage_objectives: dict, runs: dict, paper_design: dict, row: str,
                 paper_label: str, units: str) -> None:
    """Every stage's optimum under each variant, as the whole design it is (variables a stage
    does not search at the vehicle's values or 0), with its J, beside the paper's design; shown.
    *row* names a run's column (``"{v}: stage {s}"``)."""
    designs = _stage_designs(combined, stage_objectives, runs, row)
    rows = {label: {**design, "J": run.fun} for (label, design), run in zip(designs.items(), runs.values())}
    rows[paper_label] = {**paper_design}
    display(report.titled(pd.DataFrame(rows), f"The optimum of each stage and variant beside the paper's design ({units}; J)",
                          "variable"))


def quarter_car_ga_cb_designs(P, combined: dict, best: dict, paper_design: dict, output_dir) -> tuple:
    """Notebook 03: Figure 7 (the printed variant's optimum against the passive car), then every
    design (the passive car, both variants' optima, the paper's) on the paper's bump under the
    physical objective: the study's metrics and the damped ride frequency by the section 4.2
    formula, by the closed loop's equivalent suspension (g6 physical) and of the body mode;
    shown. Returns (the metrics table, the frequencies)."""
    printed, physical = combined["printed"], combined["physical"]
    passive_against_active("quarter", P, printed.system(printed.design_vector(best["printed"])),
                           "GA-CB", "Figure 7", "fig7_quarter_car_ga_cb", output_dir)
    compared = ga_cb_designs(best, paper_design)
    table = metrics.compare_designs(physical, compared)
    closed_loop = physical.system(np.array([physical.design_vector(d) for d in compared.values()]))
    frequencies = pd.DataFrame({
        "damped ride frequency, formula [Hz]": [float(metrics.quarter_car_frequencies(P.params, d.get("ks"), d.get("cs"))["damped_frequency"])
                                                for d in compared.values()],
        "damped ride frequency, closed loop's equivalent suspension (g6 physical) [Hz]":
            metrics.closed_loop_frequencies(closed_loop)["body"],
        "body mode of the closed loop (eigenvalues) [Hz]": metrics.body_modes(closed_loop)["body"][0]},
        index=list(compared))
    display(report.titled(pd.concat([report.readable(table), frequencies.T]),
                          "Every design on the paper's bump: the study's metrics and frequencies", "metric"))
    return table, frequencies


def ga_cb_costs(combined: dict, best: dict, paper_design: dict) -> "pd.DataFrame":
    """The passive car, each variant's GA-CB optimum and the paper's design: every design's cost
    J under each variant's objective, shown and returned."""
    costs = objectives.cross_costs({f"J ({v})": combined[v] for v in combined}, ga_cb_designs(best, paper_design))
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
    every = {"passive (Table 2)": {}, **_stage_designs(combined, stage_objectives, runs, label),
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


# ---------------------------------------------------------------------------------------------
# the passive notebooks (01 quarter car, 04 full car)

def _ten_seconds(frame, R):
    """The 10 s of a simulated ISO 8608 run ``frame`` that the passive notebooks draw: from 5 s
    after the lead-in of the road ``R``."""
    start = R.lead_in / R.speed + 5.0
    return frame[(frame["t"] >= start) & (frame["t"] <= start + 10.0)]


def _claim_sentences(found) -> list[str]:
    """Each claim of ``found`` as a finding: the claim, its verdict and the reason."""
    return [f["claim"][:1].upper() + f["claim"][1:] + f": {f['verdict']} ({f['reason']})." for f in found]


def quarter_car_frequency_formulas(P) -> tuple:
    """Notebook 01: Table 2, and the paper's frequency formulas (section 4.2) beside the model's
    own body mode, shown. Returns (the formulas' values, (the body mode's frequency, its
    damping ratio))."""
    display(report.titled(QuarterCarParameters.table(), "Table 2: the quarter car's parameters", "parameter"))
    frequencies = metrics.quarter_car_frequencies(P.params)
    body_f, body_zeta = _body_mode(P)
    display(pd.Series({"ride rate [N/m]": float(frequencies["ride_rate"]),
                       "ride frequency, formula [Hz]": float(frequencies["ride_frequency"]),
                       "damping ratio, formula": float(frequencies["damping_ratio"]),
                       "damped frequency, formula [Hz]": float(frequencies["damped_frequency"]),
                       "body mode of the model [Hz]": body_f, "damping ratio of the body mode": body_zeta},
                      name="Table 2 quarter car").to_frame().pipe(
        report.titled, "The paper's frequency formulas against the model's own body mode", "quantity"))
    return frequencies, (body_f, body_zeta)


def choosing_the_road(P, speeds=(10.0, 5.0, 3.33, 2.5, 2.0)) -> pd.DataFrame:
    """Notebook 01 (docs/decisions.md §3): the passive car's and the paper's GA-CB design's peak
    body acceleration and travel against the time to cross one bump (the bump of ``P`` at each
    of *speeds*), shown with the sentences that compare them with the paper's "below 1 m/s²"
    and "around 0.02 m". Returns the table."""
    designs = {"passive (Table 2)": {}, "paper GA-CB design": published_designs()["quarter_car"]["ga_cb"]}
    rows = []
    for speed in sorted(speeds, reverse=True):        # the shortest crossing first
        at_speed = objectives.QuarterCarCB(params=P.params, road=quarter_car_road(P.road.settings.replace(speed=speed)))
        table = metrics.compare_designs(at_speed, designs)
        for label in designs:
            rows.append({"crossing time [s]": P.road.settings.length / speed, "design": label,
                         "peak body acceleration [m/s²]": table.peak_sprung_acc[label],
                         "peak travel [m]": table.peak_travel[label]})
    sweep_table = pd.DataFrame(rows)
    paper_rows = sweep_table[sweep_table.design == "paper GA-CB design"]
    below_1 = paper_rows[paper_rows["peak body acceleration [m/s²]"] < 1.0]
    travel_002 = paper_rows[(paper_rows["peak travel [m]"] - 0.02).abs() <= 0.005]
    display(report.titled(sweep_table, "Peak body acceleration and travel against the time to cross one bump"))
    fastest = paper_rows.iloc[0]
    display(report.markdown([
        f"A crossing in {fastest['crossing time [s]']:.2f} s gives the paper's design a peak body acceleration of "
        f"{fastest['peak body acceleration [m/s²]']:.3g} m/s², far above the paper's \"below 1 m/s²\".",
        (f"The paper's design stays below 1 m/s² for crossings of {below_1['crossing time [s]'].min():.2f} s or longer "
         "in this sweep." if len(below_1) else "No crossing time in this sweep keeps the paper's design below 1 m/s²."),
        (f"Its peak travel is within 0.005 m of the paper's 0.02 m at crossings of "
         f"{', '.join(f'{t:.2f}' for t in travel_002['crossing time [s]'])} s." if len(travel_002) else
         f"Its peak travel is never within 0.005 m of the paper's 0.02 m here "
         f"({paper_rows['peak travel [m]'].min():.4f}-{paper_rows['peak travel [m]'].max():.4f} m): no crossing time gives "
         "both of the paper's numbers, so the defaults take the acceleration claim, which constrains the input most."),
        f"This run's road: a {P.road.settings.length:g} m bump at {P.road.settings.speed:g} m/s, "
        f"a {P.road.settings.length / P.road.settings.speed:.2f} s crossing.",
    ]))
    return sweep_table


def full_car_frequency_formulas(P) -> tuple:
    """Notebook 04: Table 2, and the paper's frequency formulas (section 4.2, the body mass shared
    per corner by axle load) beside the model's own modes, for both rear springs (the other one
    with the notebook's ``vehicle`` overrides too), shown with the sentence that reads them.
    Returns (the formulas' values, one column a rear spring; the parameters with the other rear
    spring)."""
    display(report.titled(FullCarParameters.table(), "Table 2: the full car's parameters", "parameter"))
    alternative = "38000" if P.values["rear_spring"] == "3800" else "3800"
    other_params = FullCarParameters.from_table(rear_spring=alternative, **P.values["vehicle"])
    freq = pd.DataFrame({f"Ksr = {p.ksr:g}": {k: float(v) for k, v in metrics.full_car_frequencies(p).items()}
                         for p in (P.params, other_params)})
    modes = {f"Ksr = {p.ksr:g}": {f"{name} mode of the model [Hz]": float(f[0])
                                  for name, (f, _) in metrics.body_modes(full_car(p)).items()}
             for p in (P.params, other_params)}
    front_mass, rear_mass = metrics.corner_sprung_masses(P.params)
    display(report.titled(pd.concat([freq, pd.DataFrame(modes)]), "The paper's frequency formulas (Hz; ride rates N/m) and the model's own modes, for both rear springs", "quantity"))
    display(report.markdown([f"The paper's formulas (section 4.2) with the axle-load share of the body mass per corner "
                             f"(front Ms b/(a+b)/2 = {front_mass:.0f} kg, rear Ms a/(a+b)/2 = {rear_mass:.0f} kg) give "
                             f"{freq.iloc[:, 0]['front_damped_frequency']:.2f} Hz front and {freq.iloc[:, 0]['rear_damped_frequency']:.2f} Hz "
                             f"rear with Ksr = {P.params.ksr:g} N/m, {freq.iloc[:, 1]['rear_damped_frequency']:.2f} Hz rear with "
                             f"Ksr = {other_params.ksr:g} N/m. Pitch and roll use k_θ = 2(RRf a² + RRr b²) over Iyy and "
                             "k_φ = 2 (w/2)² (RRf + RRr) over Ixx; the modes of the model itself (from its eigenvalues and "
                             "eigenvectors) are listed beside them."]))
    return freq, other_params


def passive_full_car_on_the_bump(P, other_params, output_dir) -> tuple:
    """Notebook 04: the passive full car on the paper's bump with both rear springs, the body's
    and the wheels' figures and the study's metrics, shown. Returns (the metrics table, the two
    labels)."""
    labels = (f"Ksr = {P.params.ksr:g}", f"Ksr = {other_params.ksr:g}")
    passive = simulate_frame(full_car(P.params), P.road)
    other = simulate_frame(full_car(other_params), P.road)
    body, wheels = plotting.full_car_figures(passive, other, labels=labels, title="Passive full car, Table 2")
    display(save_figure(body, output_dir, "passive_full_car_body",
                        alt="Passive full car body: road under each wheel, pitch, roll and heave, both rear springs"))
    display(save_figure(wheels, output_dir, "passive_full_car_wheels",
                        alt="Passive full car wheels: travel and unsprung displacement at each corner, both rear springs"))
    table = metrics.compare_designs(objectives.FullCarCB(["ksr"], P.params, P.road),
                                    {labels[0]: {}, labels[1]: {"ksr": other_params.ksr}})
    display(report.titled(report.readable(table), "The passive full car on the paper's bump, both rear springs", "metric"))
    return table, labels


def quarter_car_beyond_the_bump(P, passive_metrics, output_dir) -> dict:
    """Notebook 01 beyond the bump: the passive car on the ISO 8608 road ``P.random_road``, its
    exact RMS values against a simulation (with the simulation's standard errors, shown), 10 s
    of the run as a figure, and the findings (shown). Returns ``{"findings", "table", "a_w"}``
    (the last two None when ``random_class`` is None: the bump alone, said so)."""
    R = P.random_road
    if R is None:
        display(report.markdown(["No random road in this run (`random_class = None`): the bump alone."]))
        return {"findings": [], "table": None, "a_w": None}
    qc = quarter_car(P.params)
    random_road = quarter_car_random_road(R)
    estimate, error = simulated_response(qc, random_road)
    exact = stationary_response(qc, R.road_class, R.speed)
    rows = {"a_w [m/s²]": ("a_w", None), "RMS travel [m]": ("travel", 0),
            "RMS tyre deflection [m]": ("tyre_deflection", 0), "RMS tyre load / static load": ("tyre_load", 0)}

    def value(response, field, wheel):
        """The car's value of *field* (its *wheel*'s, for a per-wheel field)."""
        values = getattr(response, field)[0]
        return values if wheel is None else values[wheel]

    random_table = pd.DataFrame({label: {"exact": value(exact, *where), "simulated": value(estimate, *where),
                                         "standard error": value(error, *where)}
                                 for label, where in rows.items()}).T
    random_table["difference / standard error"] = (random_table["simulated"] - random_table["exact"]) / random_table["standard error"]
    display(report.titled(random_table, f"The passive car on ISO 8608 class {R.road_class} at {R.speed:g} m/s: "
                                        "exact RMS values against a simulation", "quantity"))
    frame = simulate_frame(qc, random_road)
    display(save_figure(plotting.quarter_car_figure(_ten_seconds(frame, R), title=f"Passive quarter car on ISO 8608 class {R.road_class} at {R.speed:g} m/s (10 s of the run)"),
                        output_dir, "passive_quarter_car_random_road",
                        alt=f"Passive quarter car on an ISO 8608 class {R.road_class} road at {R.speed:g} m/s: road profile, "
                            "suspension travel, sprung and unsprung displacement over 10 s"))
    agree = float(random_table["difference / standard error"].abs().max())
    findings = [
        f"On ISO 8608 class {R.road_class} at {R.speed:g} m/s the passive car's a_w is {exact.a_w[0]:.3g} m/s² "
        f"({comfort_band(exact.a_w[0])}, ISO 2631-1), {exact.a_w[0] / passive_metrics.a_w:.1f} times its "
        f"{passive_metrics.a_w:.3g} m/s² on the paper's bump; RMS travel {exact.travel[0, 0] * 1000:.1f} mm, "
        f"RMS dynamic tyre load {100 * exact.tyre_load[0, 0]:.0f} % of the static load (exact).",
        f"A {R.length:g} m simulation (seed {R.seed}) agrees with the exact values within {agree:.1f} standard errors.",
    ]
    display(report.markdown(findings))
    return {"findings": findings, "table": random_table, "a_w": float(exact.a_w[0])}


def full_car_beyond_the_bump(P, other_params, labels, output_dir) -> dict:
    """Notebook 04 beyond the bump: both rear springs (``P.params`` and ``other_params``, named
    ``labels``) on the ISO 8608 road ``P.random_road``, their exact RMS values against a
    simulation (shown), 10 s of the run as a figure, and the findings (shown). Returns
    ``{"findings", "table", "a_w"}`` (the first car's heave a_w; None without a road)."""
    R = P.random_road
    if R is None:
        display(report.markdown(["No random road in this run (`random_class = None`): the bump alone."]))
        return {"findings": [], "table": None, "a_w": None}
    cars = full_car(P.params), full_car(other_params)
    random_road = full_car_random_road(R, wheelbase=P.params.wheelbase)
    rows = {}
    for label, car in zip(labels, cars):
        estimate, error = simulated_response(car, random_road)
        exact = stationary_response(car, R.road_class, R.speed)
        for name, pick in (("heave a_w [m/s²]", lambda r: r.a_w[0]),
                           ("RMS travel, worst corner [m]", lambda r: r.travel[0].max()),
                           ("RMS tyre load / static load, worst corner", lambda r: r.tyre_load[0].max())):
            rows[(label, name)] = {"exact": pick(exact), "simulated": pick(estimate), "standard error": pick(error)}
    random_table = pd.DataFrame(rows).T
    random_table["difference / standard error"] = ((random_table["simulated"] - random_table["exact"])
                                                   / random_table["standard error"]).astype(float)
    display(report.titled(random_table, f"The passive full car on ISO 8608 class {R.road_class} at {R.speed:g} m/s: "
                                        "exact RMS values against a simulation", "car · quantity"))
    frames = [simulate_frame(car, random_road) for car in cars]
    body_rr = plotting.full_car_body_figure(*(_ten_seconds(f, R) for f in frames), labels=labels,
                                            title=f"Passive full car on ISO 8608 class {R.road_class} at {R.speed:g} m/s (10 s of the run)")
    display(save_figure(body_rr, output_dir, "passive_full_car_random_road",
                        alt=f"Passive full car on an ISO 8608 class {R.road_class} road at {R.speed:g} m/s: road under each wheel, "
                            "pitch, roll and heave over 10 s, both rear springs"))
    a_w = {label: random_table.loc[(label, "heave a_w [m/s²]"), "exact"] for label in labels}
    agree = float(random_table["difference / standard error"].abs().max())
    findings = [
        f"On ISO 8608 class {R.road_class} at {R.speed:g} m/s the passive full car's heave a_w is {a_w[labels[0]]:.3g} m/s² "
        f"({comfort_band(a_w[labels[0]])}, ISO 2631-1) with {labels[0]} N/m and {a_w[labels[1]]:.3g} m/s² "
        f"with {labels[1]} N/m (exact).",
        f"A {R.length:g} m simulation (seed {R.seed}) agrees with the exact values within {agree:.1f} standard errors.",
    ]
    display(report.markdown(findings))
    return {"findings": findings, "table": random_table, "a_w": float(a_w[labels[0]])}


def passive_quarter_car_conclusion(P, passive_metrics, frequencies, body_mode, random: dict, started: float,
                                   output_dir) -> list:
    """Notebook 01: section 5's claims on the passive quarter car's settling (claims.py), the
    findings (the key ones first), shown, and results.json; returns the claims. ``body_mode``:
    (frequency, damping ratio) of the model's body mode; ``random``: :func:`quarter_car_beyond_the_bump`."""
    body_f, body_zeta = body_mode
    R, random_findings, random_table = P.random_road, random["findings"], random["table"]
    found = claims.passive_settling("quarter", passive_metrics, (body_f, body_zeta))
    after_bump = metrics.settling_time(simulate(quarter_car(P.params), P.road), "zs", since="end_of_input")[0]
    free_decay = np.log(50) / (body_zeta * 2 * np.pi * body_f)
    key = [f"Table 2's passive quarter car settles {passive_metrics.settling_time:.1f} s after the start of the run, not "
           f"the paper's 25 s: its body mode ({body_f:.2f} Hz, damping ratio {body_zeta:.3f}) falls to 2 % in "
           f"{free_decay:.1f} s; on the bump its a_w is {passive_metrics.a_w:.3g} m/s² and its peak travel "
           f"{1000 * passive_metrics.peak_travel:.3g} mm."] + random_findings[:1]
    findings = key + _claim_sentences(found)
    findings.append(f"On the run, the body is inside the 2 % band {after_bump:.2f} s after the wheel leaves the last bump "
                    f"(the road ends at {P.road.end_of_input:.2f} s): it leaves the bump already moving far less than at its "
                    f"peak, while a free oscillation of the body mode ({body_f:.2f} Hz, damping ratio {body_zeta:.3f} from "
                    f"the model's eigenvalues) takes {free_decay:.1f} s to fall from its peak to 2 %. The paper's formula "
                    f"gives a damping ratio of {float(frequencies['damping_ratio']):.3f}: it lets the damper act on the body's "
                    "whole motion, while in the body mode the wheel moves too (on its tyre spring), so the damper sees "
                    "only part of the body's velocity.")
    findings += random_findings[1:]
    _show(found, findings)
    results = {
        "headline": {"peak suspension travel on the bump [m]": passive_metrics.peak_travel,
                     "Wk-weighted RMS body acceleration a_w on the bump [m/s²]": passive_metrics.a_w,
                     "settling time of the body, from the start of the run [s]": passive_metrics.settling_time,
                     **({} if R is None else {f"a_w on ISO 8608 class {R.road_class} at {R.speed:g} m/s, exact [m/s²]": random["a_w"]})},
        "claims": found, "findings": findings, "key_findings": key,
        "vehicle": P.params.as_dict(), "road": P.road.settings.as_dict(),
        "random_road": None if R is None else {"settings": R.as_dict(), "exact": random_table["exact"].to_dict(),
                                               "simulated": random_table["simulated"].to_dict(),
                                               "standard_error": random_table["standard error"].to_dict()},
        "frequencies": {k: float(v) for k, v in frequencies.items()},
        "metrics": passive_metrics.to_dict(),
        "run_time_s": time.perf_counter() - started,
    }
    write_results(output_dir, "01_passive_quarter_car", results, inputs=P)
    return found


def passive_full_car_conclusion(P, table, freq, other_params, random: dict, started: float, output_dir) -> list:
    """Notebook 04: section 5.3's claims on the passive full car's settling and on the
    left/right delay (one more simulation, the same road without it), the findings, shown, and
    results.json; returns the claims. ``table``: both rear springs on the bump (the first is
    ``P.params``); ``freq``: the paper's frequency formulas for both; ``random``:
    :func:`full_car_beyond_the_bump`."""
    R, random_findings, random_table = P.random_road, random["findings"], random["table"]
    heave = metrics.body_modes(full_car(P.params))["heave"]
    found = claims.passive_settling("full", table.iloc[0], (float(heave[0][0]), float(heave[1][0])))
    # the same road without the left/right delay (one more simulation of the passive car)
    no_delay_road = full_car_road(P.road.settings.replace(left_right_delay=0.0), wheelbase=P.params.wheelbase)
    no_delay = metrics.compare_designs(objectives.FullCarCB(["ksr"], P.params, no_delay_road), {"no left/right delay": {}})
    found += claims.delay_induces(table.iloc[0], no_delay.iloc[0], P.road.settings.left_right_delay)
    passive_row = table.iloc[0]
    key = [f"Table 2's passive full car (Ksr = {P.params.ksr:g} N/m) settles {passive_row['settling_time']:.1f} s after the "
           f"start of the run, not the paper's 20 s; on the bump its peak heave is {1000 * passive_row['peak_sprung_disp']:.3g} mm, "
           f"pitch {np.degrees(passive_row['peak_pitch']):.3g}° and roll {np.degrees(passive_row['peak_roll']):.3g}°, and its "
           f"rear corners ride at {freq.iloc[:, 0]['rear_damped_frequency']:.2f} Hz against "
           f"{freq.iloc[:, 0]['front_damped_frequency']:.2f} Hz at the front ({freq.iloc[:, 1]['rear_damped_frequency']:.2f} Hz "
           f"with Ksr = {other_params.ksr:g} N/m)."] + random_findings[:1]
    findings = key + _claim_sentences(found)
    findings += random_findings[1:]
    _show(found, findings)
    results = {
        "claims": found, "findings": findings, "key_findings": key,
        "headline": {"peak heave on the bump [m]": table.peak_sprung_disp.iloc[0],
                     "peak pitch on the bump [deg]": float(np.degrees(table.peak_pitch.iloc[0])),
                     "peak roll on the bump [deg]": float(np.degrees(table.peak_roll.iloc[0])),
                     "settling time of the heave, from the start of the run [s]": table.settling_time.iloc[0],
                     **({} if R is None else {f"heave a_w on ISO 8608 class {R.road_class} at {R.speed:g} m/s, exact [m/s²]": random["a_w"]})},
        "vehicle": P.params.as_dict(), "road": P.road.settings.as_dict(),
        "random_road": None if R is None else {"settings": R.as_dict(),
                                               "table": {" / ".join(k): v for k, v in random_table.to_dict(orient="index").items()}},
        "frequencies": freq.to_dict(), "metrics": table.to_dict(orient="index"),
        "metrics_without_left_right_delay": no_delay.iloc[0].to_dict(),
        "run_time_s": time.perf_counter() - started,
    }
    write_results(output_dir, "04_passive_full_car", results, inputs=P)
    return found


# ---------------------------------------------------------------------------------------------
# every design compared (notebook 07)

def every_design(objectives_by_variant: dict, designs: dict, car: str, damped=("body",)):
    """Notebook 07: every design of ``designs`` on the paper's bump under the physical
    objective, shown as one table: its metrics (``metrics.compare_designs``), the frequency of
    each body mode of its closed loop (``metrics.body_modes``) and the damping ratio of those in
    ``damped``, its stability margin and its cost J under each variant. Returns (the metrics
    table, the designs as a matrix, the closed loop, the rows added to the metrics)."""
    physical = objectives_by_variant["physical"]
    table = metrics.compare_designs(physical, designs)
    X = np.array([physical.design_vector(d) for d in designs.values()])
    system = physical.system(X)
    modes = metrics.body_modes(system)
    extra = pd.DataFrame({**{f"{name} mode [Hz]": modes[name][0] for name in modes},
                          **{f"{name} mode damping ratio": modes[name][1] for name in damped},
                          "stability margin [1/s]": -system.eigenvalues().real.max(axis=1),
                          **{f"J ({v})": objective(X) for v, objective in objectives_by_variant.items()}},
                         index=list(designs))
    display(report.titled(pd.concat([report.readable(table), extra.T]),
                          f"The {car}: every design on the paper's bump, its metrics, modes and costs", "metric"))
    return table, X, system, extra


def constraints_of_every_design(objectives_by_variant: dict, X, labels, meanings: dict, car: str):
    """Notebook 07: every constraint g (violated when above 0) of every design (the rows of
    ``X``, named ``labels``) under each variant's objective, with its meaning, shown and
    returned (indexed by variant and constraint)."""
    constraints = pd.concat({v: pd.DataFrame(objective.evaluate(X).g, index=list(labels), columns=objective.constraints).T
                             for v, objective in objectives_by_variant.items()})
    display(report.titled(constraints.assign(meaning=[meanings[g] for _, g in constraints.index])[["meaning", *constraints.columns]],
                          f"The {car}: every constraint g of every design under each variant (violated when above 0)",
                          "variant · constraint"))
    return constraints


TRANSMISSIBILITY_HZ = np.geomspace(0.1, 30.0, 300)     # notebook 07's frequencies


def _shown_note(shown, designs) -> str:
    return (f"Shown: {len(shown)} of the {len(designs)} designs of the table above "
            f"({', '.join(shown)}), for legibility.")


def quarter_car_transmissibility(system, designs: dict, params, shown, output_dir) -> None:
    """Notebook 07: the quarter car's transmissibility from the road (``frequency.transmissibility``)
    of the designs *shown* among *designs* (the rows of *system*, "passive (Table 2)" among them),
    with the passive car's invariant points (``frequency.invariant_points``; the body
    acceleration's read off the passive curve)."""
    f = TRANSMISSIBILITY_HZ
    every = transmissibility(system, f, "qc")
    responses = {"qc": {label: {k: v[i] for k, v in every.items()} for i, label in enumerate(designs) if label in shown}}
    passive = every["body acceleration"][list(designs).index("passive (Table 2)")]
    invariant = invariant_points(params)
    invariant["body acceleration"] = (invariant["body acceleration"][0],
                                      float(passive[np.argmin(abs(f - invariant["body acceleration"][0]))]))
    fig = plotting.transmissibility_figure(f, responses, invariant, title="Quarter car: transmissibility from the road",
                                          note=_shown_note(shown, designs))
    display(save_figure(fig, output_dir, "transmissibility_quarter_car",
                        alt="Quarter car transmissibility from road displacement to weighted body acceleration, travel and tyre deflection, 0.1-30 Hz, several designs, with the passive invariant points"))


def full_car_transmissibility(system, designs: dict, shown, output_dir) -> None:
    """Notebook 07: the full car's transmissibility from the road under each wheel, of the
    designs *shown* among *designs*."""
    f = TRANSMISSIBILITY_HZ
    responses = {c: {label: {k: v[i] for k, v in transmissibility(system, f, c).items()}
                     for i, label in enumerate(designs) if label in shown} for c in system.corners}
    fig = plotting.transmissibility_figure(f, responses, title="Full car: transmissibility from the road under each wheel",
                                          note=_shown_note(shown, designs))
    display(save_figure(fig, output_dir, "transmissibility_full_car",
                        alt="Full car transmissibility from the road under each wheel to the weighted body acceleration at that corner, the travel and the tyre deflection, 0.1-30 Hz"))


def designs_compared_conclusion(*, qc_designs, qc_table, qc_extra, qc_constraints, fc_designs, fc_table, fc_extra,
                                fc_constraints, P, output_dir, started, variants=("printed", "physical")) -> None:
    """Notebook 07's closing: the abstract's and the conclusions' claims on each car
    (``claims.overall``) and across the designs (``claims.designs_compared``), the lowest a_w
    of each car as its key findings, the designs near the stability boundary or outside the
    linear model, shown, and results.json. Each car's designs, metrics table and closed-loop
    rows are those of :func:`every_design`, its constraints those of
    :func:`constraints_of_every_design`."""
    found = []
    for model, table in (("quarter", qc_table), ("full", fc_table)):
        rows = {label: table.loc[label] for label in table.index}
        found += claims.overall(rows["passive (Table 2)"], {v: rows[f"GA-CB {v}"] for v in variants},
                                {v: rows[f"GA-CB passive {v}"] for v in variants},
                                {v: rows[f"GA-LQR {v}"] for v in variants}, {v: rows[f"GA-CB {v}"] for v in variants}, model)
    found += claims.designs_compared({label: qc_table.loc[label] for label in qc_table.index},
                                     {label: fc_table.loc[label] for label in fc_table.index},
                                     {v: qc_constraints.loc[v].to_dict() for v in variants}, variants)
    key, findings = [], []
    for model, table in (("quarter car", qc_table), ("full car", fc_table)):
        best = table["a_w"].idxmin()
        passive_aw = table.loc["passive (Table 2)", "a_w"]
        key.append(f"On the {model} the lowest a_w of the study's designs on the paper's bump is {best}'s, "
                   f"{table.loc[best, 'a_w']:.3g} m/s² against {passive_aw:.3g} m/s² passive "
                   f"({100 * (table.loc[best, 'a_w'] / passive_aw - 1):+.1f} %); the GA-CB physical optimum's is "
                   f"{table.loc['GA-CB physical', 'a_w']:.3g} m/s².")
        findings += report.near_boundary(table, f"On the {model},") + report.outside_model_on_the_bump(table, f"On the {model},")
    findings = key + findings
    _show(found, findings)

    results = {
        "claims": found, "findings": findings, "key_findings": key,
        "headline": {"a_w of the passive quarter car on the bump [m/s²]": qc_table.loc["passive (Table 2)", "a_w"],
                     "a_w of the quarter car's GA-CB physical optimum [m/s²]": qc_table.loc["GA-CB physical", "a_w"],
                     "heave a_w of the passive full car on the bump [m/s²]": fc_table.loc["passive (Table 2)", "a_w"],
                     "heave a_w of the full car's GA-CB physical optimum [m/s²]": fc_table.loc["GA-CB physical", "a_w"]},
        "designs": {"quarter_car": qc_designs, "full_car": fc_designs},
        "metrics": {"quarter_car": qc_table.to_dict(orient="index"), "full_car": fc_table.to_dict(orient="index")},
        "closed_loop": {"quarter_car": qc_extra.to_dict(orient="index"), "full_car": fc_extra.to_dict(orient="index")},
        "constraints": {"quarter_car": {f"{v}: {g}": row for (v, g), row in qc_constraints.to_dict(orient="index").items()},
                        "full_car": {f"{v}: {g}": row for (v, g), row in fc_constraints.to_dict(orient="index").items()}},
        "run_time_s": time.perf_counter() - started,
    }
    write_results(output_dir, "07_designs_compared", results, inputs=P)


# ---------------------------------------------------------------------------------------------
# every design on ISO 8608 roads (notebook 08)

def every_design_on_random_roads(objective, designs: dict, classes, speeds):
    """Notebook 08: every design (by label; ``objective`` builds their closed loop) on each ISO
    8608 class at each speed, exact (``ride_response.stationary_response``): one row per
    design, class and speed with a_w and its ISO 2631-1 comfort band, the RMS dynamic tyre load
    over the static load, the RMS travel, the shares of time beyond the travel limit and off
    the ground (the worst corner on the full car) and whether the design stays within the
    linear model. Returns (the table, the closed loop of every design)."""
    system = objective.system(np.array([objective.design_vector(d) for d in designs.values()]))
    rows = []
    for c in classes:
        for v in speeds:
            r = stationary_response(system, c, v)
            for i, label in enumerate(designs):
                rows.append({"design": label, "road class": c, "speed [m/s]": v, "a_w [m/s²]": r.a_w[i],
                             "comfort (ISO 2631-1)": comfort_band(r.a_w[i]) if np.isfinite(r.a_w[i]) else "unstable",
                             "tyre load / static load": r.tyre_load[i].max(), "RMS travel [m]": r.travel[i].max(),
                             "travel beyond 0.127 m [share of time]": r.travel_exceedance[i].max(),
                             "tyre off the ground [share of time]": r.lift_off[i].max(),
                             "within the linear model": bool(r.within_model[i])})
    return pd.DataFrame(rows), system


def _random_road_figures(table, designs, classes, speeds, road_class, output_dir, car, heat_title, heat_alt,
                         curves_title, curves_alt):
    """Notebook 08's two figures of a car: a_w's heat maps over classes and speeds
    (``<car>_comfort``) and the curves against speed on *road_class* (``<car>_class_curves``)."""
    fig = plotting.comfort_heatmaps(table, list(designs), classes, speeds, title=heat_title)
    display(save_figure(fig, output_dir, f"{car}_comfort", alt=heat_alt))
    fig = plotting.random_road_curves(table, list(designs), road_class, title=curves_title)
    display(save_figure(fig, output_dir, f"{car}_class_curves", alt=curves_alt))


def quarter_car_on_random_roads(every, designs, classes, speeds, road_class, output_dir):
    """Notebook 08: the quarter car's table of every design on every class and speed
    (:func:`every_design_on_random_roads`; shown on *road_class*) and its two figures.
    Returns (the table, the closed loop of every design)."""
    table, system = every_design_on_random_roads(every, designs, classes, speeds)
    display(report.titled(table[table["road class"] == road_class],
                          f"The quarter car on ISO 8608 class {road_class} at every speed (exact)"))
    _random_road_figures(
        table, designs, classes, speeds, road_class, output_dir, "quarter_car",
        "Quarter car: a_w on ISO 8608 roads (exact), coloured by ISO 2631-1 comfort band",
        "Heat maps of the quarter car's weighted RMS acceleration a_w for every design over ISO 8608 classes A-E "
        "and 10-40 m/s, coloured by ISO 2631-1 comfort band",
        f"Quarter car on ISO 8608 class {road_class} (exact)",
        f"Quarter car on class {road_class}: a_w, RMS dynamic tyre load ratio and RMS travel against speed, every design")
    return table, system


def full_car_on_random_roads(every, designs, classes, speeds, *, road_class, speed, seed, seconds, wheelbase,
                             output_dir):
    """Notebook 08: the full car's table of every design on every class and speed (the worst
    corner; shown on *road_class*), the check of its exact a_w against a simulation of
    *seconds* of road at *speed* with the true rear delay (a wide band: with independent tracks
    the road's twist matters down to the longest wavelengths), and its two figures. Returns
    (the table, the closed loop of every design)."""
    table, system = every_design_on_random_roads(every, designs, classes, speeds)
    display(report.titled(table[table["road class"] == road_class],
                          f"The full car on ISO 8608 class {road_class} at every speed (exact; worst corner)"))
    settings = RandomRoadSettings(road_class=road_class, speed=speed, seed=seed, length=seconds * speed,
                                  band=(0.001, 40.0), dt=0.025 / (4 * speed))
    estimate, error = simulated_response(system, full_car_random_road(settings, wheelbase=wheelbase))
    exact = stationary_response(system, road_class, speed)
    check = pd.DataFrame({"a_w exact [m/s²]": exact.a_w, "a_w simulated [m/s²]": estimate.a_w,
                          "standard error [m/s²]": error.a_w,
                          "difference / standard error": (estimate.a_w - exact.a_w) / error.a_w},
                         index=list(designs))
    agree = np.abs(check["difference / standard error"]).max()
    display(report.titled(check, f"Exact against simulated, class {road_class} at {speed:g} m/s", "design"))
    display(report.markdown([f"Exact and simulated a_w agree within {agree:.1f} standard errors for every full-car "
                             f"design (class {road_class}, {speed:g} m/s, {seconds:g} s of road)."]))
    _random_road_figures(
        table, designs, classes, speeds, road_class, output_dir, "full_car",
        "Full car: heave a_w on ISO 8608 roads (exact), coloured by ISO 2631-1 comfort band",
        "Heat maps of the full car's weighted RMS heave acceleration for every design over ISO 8608 classes A-E "
        "and 10-40 m/s",
        f"Full car on ISO 8608 class {road_class} (exact; worst corner for tyre load and travel)",
        f"Full car on class {road_class}: heave a_w, worst-corner RMS dynamic tyre load ratio and RMS travel "
        "against speed")
    return table, system


def random_road_optimum(random_objective, ga_options, log_genes, every, QC, designs, *, road_class, speed):
    """Notebook 08: the GA on the quarter car's random-road objective, then the passive car, the
    bump-optimised GA-CB designs and that optimum, each on the other's road (exact a_w and tyre
    load on *road_class* at *speed*, the random-road J, the bump's a_w, travel and GA-CB J);
    both tables shown. Returns (the GA run, its design, the cross table)."""
    run = random_objective.optimise(ga_options, log_gains=log_genes)
    random_design = random_objective.as_dict(run.x)
    bump = {v: objectives.QuarterCarCB(params=QC.params, road=QC.road, variant=v) for v in ("printed", "physical")}
    compare = {"passive (Table 2)": {}, "GA-CB printed (bump)": designs["GA-CB printed"],
               "GA-CB physical (bump)": designs["GA-CB physical"],
               f"GA random road (class {road_class}, {speed:g} m/s)": random_design}
    X = np.array([every.design_vector(d) for d in compare.values()])
    r = stationary_response(every.system(X), road_class, speed)
    bump_metrics = metrics.compare_designs(every, compare)
    cross = pd.DataFrame({
        f"a_w, class {road_class} at {speed:g} m/s [m/s²]": r.a_w,
        "tyre load / static load (random)": r.tyre_load[:, 0],
        "random-road J": random_objective(X[:, [every.variables.index(v) for v in random_objective.variables]]),
        "a_w on the bump [m/s²]": bump_metrics["a_w"].to_numpy(),
        "peak travel on the bump [m]": bump_metrics["peak_travel"].to_numpy(),
        "GA-CB J printed (bump)": bump["printed"](X), "GA-CB J physical (bump)": bump["physical"](X),
    }, index=list(compare))
    display(report.titled(pd.DataFrame({"value": random_design}).T,
                          "The random-road GA's optimum (Ks N/m, Cs N s/m, gains)", "design"))
    display(report.titled(cross, "Each design on the other's road: the random road and the bump", "design"))
    return run, random_design, cross


def random_roads_conclusion(*, every, fc_every, qc_designs, fc_designs, qc_table, fc_table, random_objective, run,
                            random_design, cross, road_class, speed, P, output_dir, started):
    """Notebook 08's closing: the paper's claim of comfort on other roads (``claims.random_roads``,
    with whether each GA-CB design's actuator does anything on the bump, claims rule 4), the
    findings at *road_class* and *speed* (the best and worst designs, the random-road optimum,
    the bump-optimised designs there, designs near the stability boundary or outside the linear
    model), shown, and results.json."""
    on_bump = {"quarter": metrics.compare_designs(every, qc_designs), "full": metrics.compare_designs(fc_every, fc_designs)}
    force = {model: {v: claims.force_ratio(table.loc[label], model) for v, label in GA_CB.items()}
             for model, table in on_bump.items()}
    found = (claims.random_roads(qc_table, "passive (Table 2)", GA_CB, "quarter", force["quarter"])
             + claims.random_roads(fc_table, "passive (Table 2)", GA_CB, "full", force["full"]))
    point = qc_table[(qc_table["road class"] == road_class) & (qc_table["speed [m/s]"] == speed)].set_index("design")
    best = point["a_w [m/s²]"].astype(float).idxmin()
    worst = point["a_w [m/s²]"].astype(float).idxmax()
    ga_label = list(cross.index)[-1]
    findings = [f"Quarter car on class {road_class} at {speed:g} m/s, among the designs of notebook 07: the lowest a_w is {best}'s, "
                f"{point.loc[best, 'a_w [m/s²]']:.3g} m/s² ({point.loc[best, 'comfort (ISO 2631-1)']}), the highest "
                f"{worst}'s, {point.loc[worst, 'a_w [m/s²]']:.3g} m/s² ({point.loc[worst, 'comfort (ISO 2631-1)']}); "
                f"passive: {point.loc['passive (Table 2)', 'a_w [m/s²]']:.3g} m/s².",
                f"The design optimised for that road reaches a_w {cross.loc[ga_label].iloc[0]:.3g} m/s² there; on the bump "
                f"its a_w is {cross.loc[ga_label, 'a_w on the bump [m/s²]']:.3g} m/s² against "
                f"{cross.loc['passive (Table 2)', 'a_w on the bump [m/s²]']:.3g} passive.",
                f"The bump-optimised GA-CB designs on that road: a_w {cross.iloc[1, 0]:.3g} (printed) and "
                f"{cross.iloc[2, 0]:.3g} m/s² (physical) against {cross.iloc[0, 0]:.3g} passive."]
    key = [findings[0], findings[2]]
    worse = point[point["a_w [m/s²]"].astype(float) > point.loc["passive (Table 2)", "a_w [m/s²]"] * 1.01].index.tolist()
    if worse:
        findings.append(f"Worse than passive on comfort there: {', '.join(worse)}.")
    for model, table in on_bump.items():
        findings += [s for s in report.near_boundary(table, f"On the {model} car,") if "near the stability" in s]
        findings += report.outside_model_on_the_bump(table, f"On the {model} car,")
    findings += report.outside_model(qc_table, "Quarter car") + report.outside_model(fc_table, "Full car")
    _show(found, findings)

    results = {
        "claims": found, "findings": findings, "key_findings": key,
        "headline": {f"a_w of the passive quarter car, class {road_class} at {speed:g} m/s [m/s²]":
                     point.loc["passive (Table 2)", "a_w [m/s²]"],
                     "random-road GA: cost J of its optimum [-]": run.fun},
        "random_road_optimum": random_design,
        "quarter_car": qc_table.to_dict(orient="records"), "full_car": fc_table.to_dict(orient="records"),
        "cross": cross.to_dict(orient="index"),
        "run_time_s": time.perf_counter() - started,
    }
    write_results(output_dir, "08_random_roads", results, runs={"random road": (random_objective, run)}, inputs=P)


# ---------------------------------------------------------------------------------------------
# the explorer (notebook 10)

def explorer_panel_findings(sweep) -> list[str]:
    """Notebook 10: the range of a_w across the static panel (``explorer.variable_sweep``) and
    the variable that moves it most, shown."""
    best = sweep["a_w [m/s²]"].idxmin()
    worst = sweep["a_w [m/s²]"].idxmax()
    spread = {v: sweep.loc[sweep.variable == v, "a_w [m/s²]"] for v in sweep.variable.unique()}
    strongest = max(spread, key=lambda v: spread[v].max() - spread[v].min())
    findings = [
        f"Across the panel, a_w ranges from {sweep.loc[best, 'a_w [m/s²]']:.3f} m/s² ({best}) to "
        f"{sweep.loc[worst, 'a_w [m/s²]']:.3f} m/s² ({worst}).",
        f"{strongest} moves a_w the most over its range: from {spread[strongest].min():.3f} to "
        f"{spread[strongest].max():.3f} m/s², the others held.",
    ]
    display(report.markdown(findings))
    return findings


def explorer_moves(live, values) -> list[str]:
    """Notebook 10: seven moves of the live explorer's Kp slider, timed, then back to *values*;
    on the bump, one move of the road chooser to ISO 8608 class C at 20 m/s and back. Shows
    the timings and returns the finding of that move (none if it is not made or is unstable)."""
    seconds = [live.update(kp=float(kp)) for kp in np.linspace(0.0, 150000.0, 7)]
    live.update(**values)
    findings = []
    timing = [f"One update (model, simulation, drawing) took {1000 * np.median(seconds):.0f} ms "
              f"here (median of {len(seconds)}); `make bench` measures it on its own."]
    if values["road"] == "bump" and live.metrics["stable"]:
        on_bump = dict(live.metrics)
        random_seconds = live.update(road="C", road_speed=20.0)      # the road chooser, once
        on_c = dict(live.metrics)
        live.update(**values)
        if on_c["stable"]:
            findings.append(f"The start design on ISO 8608 class C at 20 m/s: a_w {on_c['a_w [m/s²]']:.3g} m/s² "
                            f"(exact; {on_c['ISO 2631-1 (public transport)']}), {on_c['a_w [m/s²]'] / on_bump['a_w [m/s²]']:.1f} "
                            f"times its {on_bump['a_w [m/s²]']:.3g} m/s² on the bump.")
            timing.append(f"That update, 20 s of random road, took {1000 * random_seconds:.0f} ms.")
    display(report.markdown(findings + timing))
    return findings


def explorer_conclusion(findings, live, values, sweep, P, output_dir, started) -> None:
    """Notebook 10's closing: results.json with the panel's findings (its key findings) and
    the start design's a_w and peak travel on the bump."""
    results = {
        "findings": findings, "key_findings": findings[:2],
        "headline": {"a_w of the start design on the bump [m/s²]": live.metrics["a_w [m/s²]"],
                     "peak travel of the start design on the bump [m]": live.metrics["peak travel [m]"]},
        "start_values": values, "variable_sweep": sweep.to_dict(orient="index"),
        "run_time_s": time.perf_counter() - started,
    }
    write_results(output_dir, "10_explorer", results, inputs=P)
