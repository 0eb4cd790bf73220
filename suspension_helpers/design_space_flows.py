"""Notebook 09's steps, one call each, as :mod:`suspension_helpers.flows` holds the other notebooks':
the Pareto fronts of comfort, road holding and travel (:mod:`suspension_helpers.pareto`), every
design of the study placed against them, and each PID design's GA-LQR cost against the bounds of
:mod:`suspension_helpers.lqr_bound`; then the closing (findings, results.json). Each step shows
its tables and figures and returns what the later steps use.

``P`` and ``QC`` are the full car's and the quarter car's checked parameters
(``inputs.NotebookInputs``).
"""
from __future__ import annotations

import time

import numpy as np
import pandas as pd
from IPython.display import display

from . import lqr_bound, objectives, pareto, plotting, report
from .models import full_car, quarter_car
from .notebook_outputs import save_figure, write_results

PASSIVE_QUARTER, PID_QUARTER = ("ks", "cs"), ("ks", "cs", "kp", "ki", "kd")
PASSIVE_FULL = ("ksf", "ksr", "csf", "csr")


def trade_off_problems(P, QC, road_class, speed) -> dict:
    """The six problems by label: the quarter car passive and with its PID and the full car
    passive, on the bump and on an ISO 8608 road of *road_class* at *speed*."""
    random = f"class {road_class}, {speed:g} m/s"
    iso = dict(road_class=road_class, speed=speed)
    return {
        "quarter car, passive (bump)": pareto.TradeOffProblem("quarter", PASSIVE_QUARTER, params=QC.params, road=QC.road),
        "quarter car, PID (bump)": pareto.TradeOffProblem("quarter", PID_QUARTER, params=QC.params, road=QC.road),
        "full car, passive (bump)": pareto.TradeOffProblem("full", PASSIVE_FULL, params=P.params, road=P.road),
        f"quarter car, passive ({random})": pareto.TradeOffProblem("quarter", PASSIVE_QUARTER, params=QC.params, **iso),
        f"quarter car, PID ({random})": pareto.TradeOffProblem("quarter", PID_QUARTER, params=QC.params, **iso),
        f"full car, passive ({random})": pareto.TradeOffProblem("full", PASSIVE_FULL, params=P.params, **iso),
    }


def fronts_over_seeds(problems, population, generations, seeds, output_dir):
    """``(fronts, volumes, front_files)``: each problem solved once per seed; its first seed's
    front (written as ``front_K.csv``) and the hypervolume of every seed's, with a summary table
    shown. A PID problem starts from the passive front of the same road and seed (its designs
    with the gains at 0), so that its front begins where the passive one ended."""
    fronts, volumes, runs = {}, {}, {}
    for label, problem in problems.items():
        passive = label.replace("PID", "passive")
        runs[label] = [pareto.pareto_front(problem, population, generations, seed=s,
                                           start=None if passive == label else
                                           [dict(zip(PASSIVE_QUARTER, x)) for x in runs[passive][k].X])
                       for k, s in enumerate(seeds)]
        fronts[label] = runs[label][0]
        volumes[label] = [pareto.hypervolume(run) for run in runs[label]]
    front_files = {}
    for k, (label, front) in enumerate(fronts.items()):      # every front point, for a closer look
        front_files[label] = f"front_{k + 1}.csv"
        front.frame().to_csv(f"{output_dir}/front_{k + 1}.csv", index=False)
    summary = pd.DataFrame({label: {"points on the front (first seed)": len(fronts[label].F),
                                    "evaluations per run": fronts[label].evaluations,
                                    "hypervolume, mean": np.mean(v), "hypervolume, min": np.min(v),
                                    "hypervolume, max": np.max(v)} for label, v in volumes.items()}).T
    display(report.titled(summary, "The fronts: points, evaluations and hypervolume over the seeds", "problem"))
    return fronts, volumes, front_files


def place_every_design(fronts, qc_designs, fc_designs, P, road_class, speed) -> dict:
    """Every design of the study against each front (a passive quarter-car front: the passive
    designs only), in the front's objectives and units, shown as one table."""
    passive_only = {k: d for k, d in qc_designs.items() if set(d) <= set(PASSIVE_QUARTER)}
    placed = {}
    for label, front in fronts.items():
        problem = front.problem
        if problem.model == "full":
            road_kw = dict(road_class=road_class, speed=speed) if problem.random else dict(road=P.road)
            every = pareto.TradeOffProblem("full", objectives.FullCarCB.allowed, params=P.params, **road_kw)
            placed[label] = pareto.place_designs(front, fc_designs, problem=every)
        elif len(problem.variables) == 2:
            placed[label] = pareto.place_designs(front, passive_only)
        else:
            placed[label] = pareto.place_designs(front, qc_designs)
    display(report.titled(pd.concat(placed), "Every design of the study placed against each front (objectives in their units)",
                          "front · design"))
    return placed


def front_figures(fronts, placed, output_dir) -> None:
    """Each front with the study's and the paper's designs marked, saved as ``front_K.png``."""
    figures = []
    for k, (label, front) in enumerate(fronts.items()):
        marks = {name: row.iloc[:len(front.problem.objectives)].to_numpy(dtype=float)
                 for name, row in placed[label].iterrows()}
        fig = plotting.pareto_figure({label: front}, marks, title=label)
        figures.append(save_figure(fig, output_dir, f"front_{k + 1}",
                                   alt=f"Pareto front, {label}: " + ", ".join(front.problem.labels.values())
                                   + "; the study's and the paper's designs marked"))
    display(*figures)


def front_findings(fronts, placed, volumes) -> list[str]:
    """One sentence a front: its points and hypervolume, the designs it dominates (the farthest
    and its distance) and those it does not; shown."""
    findings = []
    for label, table in placed.items():
        dominated = [name for name, row in table.iterrows() if row["dominated by the front"]]
        on = [name for name, row in table.iterrows() if not row["dominated by the front"]]
        v = volumes[label]
        text = (f"{label}: {len(fronts[label].F)} front points, hypervolume {np.mean(v):.4f} "
                f"(range {np.min(v):.4f}-{np.max(v):.4f} over {len(v)} seeds). ")
        if dominated:
            far = table.loc[dominated, "distance to the front"].astype(float)
            text += (f"Dominated by the front: {', '.join(dominated)} (the farthest, {far.idxmax()}, at a "
                     f"distance of {far.max():.3g} from it, objectives divided by their limits). ")
        if on:
            text += f"Not dominated: {', '.join(on)}."
        findings.append(text.strip())
    display(report.markdown(findings))
    return findings


def lqr_bounds(qc_designs, fc_designs, P, QC) -> dict:
    """Each PID design's GA-LQR cost (the physical variant) against the preview optimum on the
    bump, the LQR gain alone on the bump and, on the quarter car, the LQR bound on a random road;
    the design's own springs and dampers make its plant. Shown as one table."""
    bound_rows = {}
    for model, designs in (("quarter car", qc_designs), ("full car", fc_designs)):
        quarter = model == "quarter car"
        rows = {}
        for name, d in designs.items():
            if not any(v[:2] in ("kp", "ki", "kd") for v in d):
                continue                                   # the bound compares controllers
            plant_params = (QC.params if quarter else P.params).replace(
                **{k: v for k, v in d.items() if k in (*PASSIVE_QUARTER, *PASSIVE_FULL)})
            view = (objectives.QuarterCarLQR if quarter else objectives.FullCarLQR)(
                plant_params, QC.road if quarter else P.road, variant="physical")
            x = view.design_vector({k: v for k, v in d.items() if k in view.variables})
            plant = quarter_car(plant_params) if quarter else full_car(plant_params)
            design = lqr_bound.lqr_gain(plant, view.weights)
            preview, _ = lqr_bound.preview_optimum(design, plant, view.road)
            alone = float(objectives.lqr_cost(lqr_bound.closed_loop(design, plant), view.road,
                                              view.weights, "infinite")[0][0])
            J = float(view.evaluate(x[None]).f[0])           # the LQR cost itself, no mode penalty
            rows[name] = {"PID J": J, "preview optimum J": preview, "PID / preview optimum": J / preview,
                          "LQR gain alone J": alone}
            if quarter:
                rows[name]["random road: PID / LQR"] = float(
                    lqr_bound.random_road_cost(view.system(x[None]), view.weights)[0] / lqr_bound.riccati_cost(design))
        bound_rows[model] = pd.DataFrame(rows).T
    display(report.titled(pd.concat(bound_rows), "Each PID design's GA-LQR cost against the bounds", "car · design"))
    return bound_rows


def lqr_bound_findings(bound_rows) -> list[str]:
    """A sentence a car: the PID designs' costs over the preview optimum and against the LQR
    gain alone; and on a random road, over the LQR bound; shown."""
    findings = []
    for model, table in bound_rows.items():
        ratio = table["PID / preview optimum"].astype(float)
        best = ratio.idxmin()
        worse_alone = table.index[table["LQR gain alone J"] > table["PID J"]].tolist()
        better_alone = [name for name in table.index if name not in worse_alone]
        findings.append(
            f"{model[:1].upper() + model[1:]} on the bump: the PID designs cost {ratio.min():.3g} ({best}) to "
            f"{ratio.max():.3g} ({ratio.idxmax()}) times the preview optimum of their own springs, the least any "
            f"sampled force achieves. The LQR gain alone, which does not know the bump is coming, costs more than the PID "
            f"for {len(worse_alone)} of {len(table)} designs"
            + (f" ({', '.join(worse_alone)})" if 0 < len(worse_alone) < len(table) else "")
            + (f" and less for {', '.join(better_alone)}" if worse_alone and better_alone else "") + ".")
        if "random road: PID / LQR" in table:
            rr = table["random road: PID / LQR"].astype(float)
            findings.append(f"On a random road the quarter car's PID designs cost {rr.min():.2f} to {rr.max():.2f} "
                            "times the LQR bound (white road velocity: the same ratio at every class and speed).")
    display(report.markdown(findings))
    return findings


def design_space_conclusion(findings, *, volumes, bound_rows, front_files, placed, inputs, output_dir, started) -> None:
    """Notebook 09's closing: its findings, the two bump bounds first as its key findings, into
    results.json."""
    key = [f for f in findings if f.startswith(("Quarter car on the bump", "Full car on the bump"))]
    results = {
        "findings": key + [f for f in findings if f not in key], "key_findings": key,
        "headline": {**{f"hypervolume of the front, {label} (mean over the seeds) [-]": float(np.mean(v))
                        for label, v in volumes.items()},
                     **{f"{model}: the best PID design's cost over the preview bound [-]": float(t["PID / preview optimum"].min())
                        for model, t in bound_rows.items()}},
        "front_files": front_files,
        "hypervolumes": volumes,
        "placed": {label: t.to_dict(orient="index") for label, t in placed.items()},
        "lqr_bound": {model: t.to_dict(orient="index") for model, t in bound_rows.items()},
        "run_time_s": time.perf_counter() - started,
    }
    write_results(output_dir, "09_design_space", results, inputs=inputs)
