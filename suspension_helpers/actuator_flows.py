"""Notebook 12's steps, one call each, as :mod:`suspension_helpers.flows` holds the other notebooks':
the study's designs on an ideal and on a real actuator (:mod:`suspension_helpers.actuators`), where
each stops being better than the optimised passive car, the semi-active dampers, an ISO 8608 road,
the power and energy, and the closing (the paper's claims on a real actuator, the findings,
results.json). Each step shows its tables and figures and returns what the later steps use, so
that a notebook reader can look at any of it.

Every step runs on the :class:`StudyCars` of :func:`study_cars`: the quarter and the full car,
their designs and their real actuators.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd
from IPython.display import display

from . import actuators, claims, objectives, plotting, random_roads, report, ride_response
from .flows import GA_CB
from .notebook_outputs import save_figure, write_results

OPTIMISED_PASSIVE = "GA-CB passive physical"   # the best passive car of the study (notebooks 03, 06)


@dataclass
class StudyCars:
    """What every step of notebook 12 runs on, each a dict by car ("quarter", "full") but ``words``."""

    cars: dict       # the checked parameters (inputs.NotebookInputs)
    designs: dict    # every design of the study by label (report.named_designs)
    actives: dict    # the labels of the PID designs among them
    bump: dict       # the paper's bump sampled at the controller's step
    actuator: dict   # the real actuator (actuators.Actuator)
    words: str       # the words that name the real actuator in titles and findings


def study_cars(P, QC, optimised, control_dt, force_limit, bandwidth, controller_rate) -> StudyCars:
    """The full car *P* and the quarter car *QC* with the study's designs (*optimised*:
    ``report.study_designs``), the bump sampled at *control_dt*, and each car's real actuator:
    the paper's g8 force limits when *force_limit* is None, a first-order lag of *bandwidth*,
    a controller at *controller_rate*."""
    cars = {"quarter": QC, "full": P}
    designs = {m: report.named_designs(optimised, m) for m in cars}
    actuator = {m: actuators.Actuator(force_limit=actuators.paper_force_limits(m) if force_limit is None else force_limit,
                                      bandwidth=bandwidth, sample_time=1.0 / controller_rate) for m in cars}
    limit_words = "the paper's g8 force limits" if force_limit is None else f"a {force_limit:g} N limit"
    return StudyCars(
        cars=cars, designs=designs,
        actives={m: [label for label, d in designs[m].items() if any(k.startswith("kp") for k in d)] for m in cars},
        bump={m: inputs.road.with_step(control_dt) for m, inputs in cars.items()},
        actuator=actuator, words=f"{limit_words}, a {bandwidth:g} Hz lag and a {controller_rate:g} Hz controller")


@dataclass
class SemiActive:
    """The semi-active dampers of :func:`semi_active_dampers`, each a dict by car."""

    tables: dict        # on the bump, beside the passive cars and the PID designs on the real actuator
    runs: dict          # "<car> car: hybrid" -> (the hybrid law's objective, its GA run)
    dampers: dict       # label -> actuators.SemiActiveDamper
    grid_checks: dict   # the hybrid GA against a 12 x 12 grid of its gains
    springs: dict       # the optimised passive car's springs, kept under the dampers


def _every_design(car, cars):
    """The GA-CB objective of *car* with every variable (a design's system, whatever it sets)."""
    return (objectives.FullCarCB(params=cars[car].params) if car == "full"
            else objectives.QuarterCarCB(params=cars[car].params))


def on_the_bump(c: StudyCars) -> dict:
    """Every design on the bump on the ideal and on the real actuator, with the bar an active
    design must clear: the optimised passive car's a_w, lowered by claims' "reduced" band."""
    cars, designs, bump = c.cars, c.designs, c.bump
    on_bump = {}
    for m in cars:
        ideal = actuators.run_designs(designs[m], m, cars[m].params, bump[m])
        real = actuators.run_designs(designs[m], m, cars[m].params, bump[m], c.actuator[m])
        bar = ideal.loc[OPTIMISED_PASSIVE, "a_w [m/s²]"]
        below = bar * (1 - claims.BANDS["reduced"])        # better: lower by more than 1 % (claims' rule)
        table = pd.DataFrame({"a_w ideal [m/s²]": ideal["a_w [m/s²]"], "a_w real [m/s²]": real["a_w [m/s²]"],
                              "peak tyre deflection ideal [m]": ideal["peak tyre deflection [m]"],
                              "peak tyre deflection real [m]": real["peak tyre deflection [m]"],
                              "peak force ideal [N]": ideal["peak force [N]"], "peak force real [N]": real["peak force [N]"],
                              "peak power ideal [W]": ideal["peak power [W]"], "RMS power ideal [W]": ideal["RMS power [W]"],
                              "real loop stable": real["stable"],
                              "real better than the optimised passive": real["stable"] & (real["a_w [m/s²]"] < below)})
        on_bump[m] = {"ideal": ideal, "real": real, "table": table, "bar": bar, "below": below}
        display(report.titled(table, f"The {m} car on the bump: ideal actuator against {c.words}", "design"))
    return on_bump


def actuator_sweeps(c: StudyCars, on_bump, settings, output_dir):
    """``(sweeps, holds_until)``: each active design's a_w over each actuator setting of
    *settings* (``{"force_limit": [...], ...}``, one at a time, the others ideal), and the least
    demanding setting at which it stays better than the optimised passive car."""
    cars, designs, actives, bump = c.cars, c.designs, c.actives, c.bump
    sweeps, holds_until = {}, {}
    for m in cars:
        sweeps[m] = {actuators.SWEEPS[s]: actuators.actuator_sweep({k: designs[m][k] for k in actives[m]}, m,
                                                                   cars[m].params, bump[m], s, values)
                     for s, values in settings.items()}
        holds_until[m] = pd.DataFrame({column: actuators.better_until(table, column, on_bump[m]["below"], actives[m])
                                       for column, table in sweeps[m].items()})
        fig = plotting.actuator_sweeps(sweeps[m], actives[m], on_bump[m]["bar"], f"{OPTIMISED_PASSIVE} (passive)",
                                       title=f"{m.capitalize()} car on the bump: a_w against the actuator")
        display(save_figure(fig, output_dir, f"{m}_car_actuator_sweeps",
                            alt=f"{m} car: a_w of every active design against force limit, bandwidth and controller rate, with the optimised passive car's a_w as a dashed line"))
        display(report.titled(holds_until[m], f"The {m} car: the least demanding setting down to which each design stays "
                                              "better than the optimised passive car (-: not even the most demanding)", "design"))
    return sweeps, holds_until


def semi_active_dampers(c: StudyCars, on_bump, ga_options, *, c_min, c_max, population, generations,
                        controller_rate) -> SemiActive:
    """The semi-active dampers in place of the optimised passive car's: the hybrid law's two gains
    by the GA (*population* designs over *generations*; checked against a 12 x 12 grid),
    skyhook's and groundhook's by a scan of 50 values, each law continuous and on/off, within
    ``[c_min, c_max]``, on the bump with the valve set at *controller_rate*, beside the passive
    cars and the PID designs on the real actuator."""
    cars, designs, actives, bump = c.cars, c.designs, c.actives, c.bump
    semi, semi_runs, dampers, grid_checks, semi_springs = {}, {}, {}, {}, {}
    for m in cars:
        road_m = cars[m].road
        springs = {k: v for k, v in designs[m][OPTIMISED_PASSIVE].items() if k.startswith("ks")}
        hybrid = actuators.SemiActiveCB(m, cars[m].params, road_m, "hybrid", c_min, c_max, springs=springs)
        run = hybrid.optimise(ga_options, population, generations)
        semi_runs[f"{m} car: hybrid"] = (hybrid, run)
        gains = {"hybrid": hybrid.as_dict(run.x)}
        _, grid_J = hybrid.grid(12)
        grid_checks[m] = {"GA cost J": run.fun, "best of a 12 x 12 grid": grid_J.min(),
                          "GA / grid": run.fun / grid_J.min(), "GA evaluations": run.n_evaluations}
        for law, gain in (("skyhook", "c_sky"), ("groundhook", "c_gnd")):
            scan = actuators.SemiActiveCB(m, cars[m].params, road_m, law, c_min, c_max, springs=springs)
            values = np.linspace(0.0, scan.gain_bound, 50)[:, None]
            gains[law] = {gain: float(values[np.argmin(scan(values)), 0])}
        dampers[m] = {f"{law}{' on/off' if on_off else ''}": actuators.SemiActiveDamper(
                          c_min, c_max, law=law, on_off=on_off, **g) for law, g in gains.items() for on_off in (False, True)}
        semi_springs[m] = springs
        table = actuators.run_semi_active(dampers[m], m, cars[m].params, bump[m], springs, 1.0 / controller_rate)
        passive_rows = on_bump[m]["ideal"].loc[["passive (Table 2)", OPTIMISED_PASSIVE]]
        pid_rows = on_bump[m]["real"].loc[actives[m]].rename(index=lambda s: f"{s} (real actuator)")
        semi[m] = pd.concat([passive_rows, table, pid_rows])
        display(report.titled(pd.DataFrame(gains).T, f"The {m} car's semi-active gains [N s/m] (c_min {c_min:g}, c_max {c_max:g})", "law"))
        display(report.titled(pd.DataFrame([grid_checks[m]], index=["hybrid"]), f"The {m} car's hybrid GA against a grid of its two gains", "law"))
        display(report.titled(semi[m][["a_w [m/s²]", "peak travel [m]", "peak tyre deflection [m]", "peak force [N]",
                                       "mean power drawn [W]", "mean power dissipated [W]", "stable"]],
                              f"The {m} car on the bump: semi-active dampers beside the passive cars and the PID designs on the real actuator", "design"))
    return SemiActive(tables=semi, runs=semi_runs, dampers=dampers, grid_checks=grid_checks, springs=semi_springs)


def _random_road(car, cars, settings):
    return (random_roads.quarter_car_random_road(settings) if car == "quarter"
            else random_roads.full_car_random_road(settings, wheelbase=cars[car].params.wheelbase))


def on_an_iso_road(c: StudyCars, semi: SemiActive, *, road_class, speed, seconds, seed, control_dt,
                   controller_rate) -> dict:
    """Every PID design on the real actuator, the semi-active dampers and the passive cars on
    *seconds* of an ISO 8608 road of *road_class* at *speed* (from *seed*) simulated at
    *control_dt*, beside each design's exact stationary a_w on the ideal actuator."""
    cars, designs, dampers, springs = c.cars, c.designs, semi.dampers, semi.springs
    iso_real = {}
    for m in cars:
        iso = random_roads.RandomRoadSettings(road_class=road_class, speed=speed, length=seconds * speed,
                                              seed=seed, dt=control_dt)
        road_iso = _random_road(m, cars, iso)
        every_car = _every_design(m, cars)
        ideal = ride_response.stationary_response(every_car.system(np.array([every_car.design_vector(d) for d in designs[m].values()])),
                                                 road_class, speed)
        iso_real[m] = pd.concat([actuators.run_designs(designs[m], m, cars[m].params, road_iso, c.actuator[m]),
                                 actuators.run_semi_active(dampers[m], m, cars[m].params, road_iso, springs[m],
                                                           1.0 / controller_rate)])
        iso_real[m]["a_w, ideal actuator (exact) [m/s²]"] = pd.Series(ideal.a_w, index=list(designs[m]))
        display(report.titled(iso_real[m][["a_w [m/s²]", "a_w, ideal actuator (exact) [m/s²]", "peak travel [m]",
                                           "peak tyre deflection [m]", "peak force [N]",
                                           "mean power drawn [W]", "mean power dissipated [W]", "stable"]],
                              f"The {m} car on ISO 8608 class {road_class} at {speed:g} m/s: PID designs on {c.words}, "
                              "semi-active dampers, passive cars", "design"))
    return iso_real


def energy_on_iso_roads(c: StudyCars, semi: SemiActive, *, road_classes, speeds, road_class, seconds, seed, dt,
                        output_dir) -> dict:
    """The PID designs' ideal actuators' power and energy per 100 km on every class and speed
    (exact: it goes with the road's variance, so the first class gives them all), and what the
    semi-active dampers dissipate (simulated for *seconds* on the first class, at the bump's
    step *dt* or less, and scaled to the others); the table of *road_class* and a figure shown."""
    cars, designs, actives, dampers, springs = c.cars, c.designs, c.actives, semi.dampers, semi.springs
    energy = {}
    for m in cars:
        active_car = _every_design(m, cars)
        system = active_car.system(np.array([active_car.design_vector(designs[m][k]) for k in actives[m]]))
        rows = []
        for v in speeds:
            exact = actuators.stationary_power(system, road_classes[0], v)
            response = ride_response.stationary_response(system, road_classes[0], v)
            for c in road_classes:
                scale = random_roads.ISO_CLASSES[c] / random_roads.ISO_CLASSES[road_classes[0]]
                within = response.scaled(scale).within_model
                for i, label in enumerate(actives[m]):
                    drawn = exact["mean power drawn [W]"][i] * scale
                    rows.append({"design": label, "road class": c, "speed [m/s]": v, "mean power drawn [W]": drawn,
                                 "mean net power [W]": exact["mean net power [W]"][i] * scale,
                                 "energy drawn [kWh/100 km]": actuators.energy_per_100km(drawn, v),
                                 "within the linear model": bool(within[i])})
        for v in speeds:
            iso = random_roads.RandomRoadSettings(road_class=road_classes[0], speed=v, length=seconds * v,
                                                  seed=seed, dt=min(dt, 0.02 / v))
            dissipated = actuators.run_semi_active(dampers[m], m, cars[m].params, _random_road(m, cars, iso),
                                                   springs[m])["mean power dissipated [W]"]
            for c in road_classes:
                scale = random_roads.ISO_CLASSES[c] / random_roads.ISO_CLASSES[road_classes[0]]
                for label, watts in dissipated.items():
                    rows.append({"design": label, "road class": c, "speed [m/s]": v, "mean power drawn [W]": 0.0,
                                 "mean net power [W]": -watts * scale, "energy drawn [kWh/100 km]": 0.0,
                                 "energy dissipated [kWh/100 km]": actuators.energy_per_100km(watts * scale, v)})
        energy[m] = pd.DataFrame(rows)
        display(report.titled(energy[m][energy[m]["road class"] == road_class], f"The {m} car on ISO 8608 class {road_class}: power and energy", "design"))
        fig = plotting.energy_figure(energy[m], actives[m], road_class, title=f"{m.capitalize()} car: actuator energy, ISO 8608 class {road_class}")
        display(save_figure(fig, output_dir, f"{m}_car_energy",
                            alt=f"{m} car: kWh per 100 km drawn by each PID design's actuators against speed on ISO 8608 class {road_class}"))
    return energy


def power_check(c: StudyCars, energy, *, road_class, speed, seconds, seed, dt) -> dict:
    """The check of the exact power: the quarter car's first PID design's mean net and drawn
    power against a simulation of ``4 x seconds`` of the same road at *speed* (standard errors
    from 10 batch means)."""
    cars, designs = c.cars, c.designs
    check_label = c.actives["quarter"][0]
    iso = random_roads.RandomRoadSettings(road_class=road_class, speed=speed, length=seconds * speed * 4,
                                          seed=seed, dt=min(dt, 0.02 / speed))
    car, pid = actuators.design_population([designs["quarter"][check_label]], "quarter", cars["quarter"].params)
    simulated = actuators.simulate_sampled(car, random_roads.quarter_car_random_road(iso), pid, outputs=["travel_qc"])
    watts = simulated.power[0, 0]
    batches = watts[: watts.size // 10 * 10].reshape(10, -1).mean(axis=1)
    table = energy["quarter"]
    at_point = (table["design"] == check_label) & (table["road class"] == road_class) & (table["speed [m/s]"] == speed)
    exact_net, exact_drawn = (table.loc[at_point, column].iloc[0] for column in ("mean net power [W]", "mean power drawn [W]"))
    drawn_batches = np.maximum(watts[: watts.size // 10 * 10], 0).reshape(10, -1).mean(axis=1)
    check = {"design": check_label, "exact mean net power [W]": exact_net, "simulated [W]": watts.mean(),
             "standard error [W]": batches.std(ddof=1) / np.sqrt(batches.size),
             "exact mean power drawn [W]": exact_drawn, "simulated drawn [W]": np.maximum(watts, 0).mean(),
             "standard error, drawn [W]": drawn_batches.std(ddof=1) / np.sqrt(drawn_batches.size)}
    check["difference / standard error"] = (check["simulated [W]"] - exact_net) / check["standard error [W]"]
    display(report.titled(pd.DataFrame([check]).set_index("design"),
                          f"Exact against simulated mean power, class {road_class} at {speed:g} m/s", "design"))
    return check


def _kwh(x):
    return "less than 0.001 kWh/100 km" if x < 1e-3 else f"{x:.3g} kWh/100 km"


def _real_actuator_claims(m, on_bump, iso_real, real_words, road_class, speed):
    """The paper's claims of comfort and road holding, checked on the real actuator (the bump,
    and for comfort the ISO 8608 road too): two claims of the ledger for car *m*."""
    pre = "qc" if m == "quarter" else "fc"
    real, passive = on_bump[m]["real"], on_bump[m]["ideal"].loc["passive (Table 2)"]
    found = []
    for column, what, claim, kind in (
            ("a_w [m/s²]", "a_w", "the active suspension system ... demonstrated the superior riding comfort", "comfort"),
            ("peak tyre deflection [m]", "the peak tyre deflection", "... and road holding compared to a passive suspension system", "holding")):
        checks = {v: [claims.check(f"{column} on the bump, {real_words}", real.loc[label, column] if real.loc[label, "stable"] else np.inf,
                                   passive[column], "lower", claims.BANDS["reduced"])] for v, label in GA_CB.items()}
        if kind == "comfort":       # and on the ISO 8608 road
            iso_rows = iso_real[m]
            for v, label in GA_CB.items():
                checks[v].append(claims.check(f"a_w [m/s²] on ISO 8608 class {road_class} at {speed:g} m/s, {real_words}",
                                              iso_rows.loc[label, column] if iso_rows.loc[label, "stable"] else np.inf,
                                              iso_rows.loc["passive (Table 2)", column], "lower", claims.BANDS["reduced"]))
        ours = {v: (f"{real.loc[label, column]:.3g} against {passive[column]:.3g} passive on the bump" if real.loc[label, "stable"]
                    else "the sampled loop diverges") for v, label in GA_CB.items()}
        if kind == "comfort":
            for v, label in GA_CB.items():
                if iso_real[m].loc[label, "stable"]:
                    ours[v] += (f"; {iso_real[m].loc[label, column]:.3g} against "
                                f"{iso_real[m].loc['passive (Table 2)', column]:.3g} on class {road_class} at {speed:g} m/s "
                                f"({iso_real[m].loc[label, 'a_w, ideal actuator (exact) [m/s²]']:.3g} on the ideal actuator)")
        claim_found = claims.checked(f"{pre}_real_actuator_{kind}", "abstract and conclusions (an ideal actuator assumed; a real one here)",
                                     claim, "better than passive", checks, ours, f"{what} on {real_words} lower than passive" + (" on the bump and the ISO 8608 road" if kind == "comfort" else ""))
        claim_found["extension"] = True
        found.append(claim_found)
    return found


def _findings_of_a_car(m, designs, actives, on_bump, sweeps, holds_until, semi, dampers, iso_real, energy, real_words,
                       road_class, speed, first_speed, c_max):
    """``(findings, key)`` of car *m*: where each PID design stays better than the optimised
    passive car, the best semi-active damper, the best designs on the bump and on the ISO road,
    and the most energy an ideal actuator draws."""
    findings = []
    for label in actives[m]:
        ideal_a_w = on_bump[m]["ideal"].loc[label, "a_w [m/s²]"]
        if not ideal_a_w < on_bump[m]["below"]:
            findings.append(f"{m.capitalize()} car, {label}: no better than the optimised passive car ({OPTIMISED_PASSIVE}) "
                            f"even on the ideal actuator (a_w {ideal_a_w:.3g} against {on_bump[m]['bar']:.3g} m/s²).")
            continue
        row = holds_until[m].loc[label]
        least = {column: min(table[column]) for column, table in sweeps[m].items()}
        limits = "; ".join(
            f"at no {column.split(' [')[0]} of the sweep" if pd.isna(value) else
            f"at every {column.split(' [')[0]} of the sweep (down to {value:g} {column.split('[')[1][:-1]})" if value == least[column] else
            f"down to {value:g} {column.split('[')[1][:-1]} of {column.split(' [')[0]}" for column, value in row.items())
        findings.append(f"{m.capitalize()} car, {label}: better than the optimised passive car ({OPTIMISED_PASSIVE}, a_w "
                        f"{on_bump[m]['bar']:.3g} m/s²; its own {ideal_a_w:.3g} on the ideal actuator) {limits}.")
    real_rows = on_bump[m]["real"].loc[actives[m]]
    lost = [k for k in actives[m] if not real_rows.loc[k, "stable"]]
    kept = [k for k in actives[m] if real_rows.loc[k, "stable"] and real_rows.loc[k, "a_w [m/s²]"] < on_bump[m]["below"]]
    ideal_kept = int((on_bump[m]["ideal"].loc[actives[m], "a_w [m/s²]"] < on_bump[m]["below"]).sum())
    key = (f"{m.capitalize()} car on {real_words}: {len(kept)} of the {len(actives[m])} PID designs ride better than "
           f"the optimised passive car (a_w {on_bump[m]['bar']:.3g} m/s²; {ideal_kept} on the ideal actuator)"
           + (f": {', '.join(kept)}" if kept else "")
           + (f"; the sampled loop diverges for {', '.join(lost)}" if lost else "") + ".")
    best_pid = real_rows["a_w [m/s²]"].astype(float).idxmin()
    semi_only = semi[m].loc[list(dampers[m])]
    best_semi = semi_only["a_w [m/s²]"].astype(float).idxmin()
    c_row = energy[m][(energy[m]["road class"] == road_class) & (energy[m]["speed [m/s]"] == first_speed)].set_index("design")
    semi_gain = semi_only.loc[best_semi, "a_w [m/s²]"] / on_bump[m]["bar"] - 1
    findings.append(f"{m.capitalize()} car on the bump: the best semi-active damper ({best_semi}) is "
                    + (f"{-semi_gain:.1%} below" if semi_gain < 0 else f"no better than ({semi_gain:+.2%})")
                    + f" the optimised passive car it replaces the damper of (a_w {semi_only.loc[best_semi, 'a_w [m/s²]']:.4g} "
                    f"against {on_bump[m]['bar']:.4g} m/s²; that car's damping "
                    f"{designs[m][OPTIMISED_PASSIVE].get('cs', designs[m][OPTIMISED_PASSIVE].get('csf', float('nan'))):g} N s/m, c_max {c_max:g}).")
    findings.append(f"{m.capitalize()} car on {real_words}: the best PID design is {best_pid} (a_w "
                    f"{on_bump[m]['real'].loc[best_pid, 'a_w [m/s²]']:.3g} m/s², its ideal actuator drawing "
                    f"{_kwh(c_row.loc[best_pid, 'energy drawn [kWh/100 km]'])} on class {road_class} at {first_speed:g} m/s); "
                    f"the best semi-active damper, {best_semi}, reaches a_w {semi_only.loc[best_semi, 'a_w [m/s²]']:.3g} m/s² "
                    f"drawing nothing (it dissipates {_kwh(c_row.loc[best_semi, 'energy dissipated [kWh/100 km]'])} there); "
                    f"the optimised passive car {on_bump[m]['bar']:.3g} m/s², the passive car of Table 2 "
                    f"{on_bump[m]['ideal'].loc['passive (Table 2)', 'a_w [m/s²]']:.3g} m/s².")
    on_iso = iso_real[m][iso_real[m]["stable"].astype(bool)]
    iso_pid = on_iso.loc[[k for k in actives[m] if k in on_iso.index], "a_w [m/s²]"].astype(float).idxmin()
    drawn = on_iso.loc[iso_pid, "mean power drawn [W]"]
    iso_semi = on_iso.loc[[k for k in dampers[m] if k in on_iso.index], "a_w [m/s²]"].astype(float).idxmin()
    findings.append(f"{m.capitalize()} car on ISO 8608 class {road_class} at {speed:g} m/s: the best PID design on {real_words} is "
                    f"{iso_pid} (a_w {on_iso.loc[iso_pid, 'a_w [m/s²]']:.3g} m/s², its actuators drawing "
                    f"{drawn:.3g} W on average, {_kwh(actuators.energy_per_100km(drawn, speed))}), the best semi-active damper {iso_semi} "
                    f"(a_w {on_iso.loc[iso_semi, 'a_w [m/s²]']:.3g} m/s², drawing nothing), the passive car of Table 2 "
                    f"{on_iso.loc['passive (Table 2)', 'a_w [m/s²]']:.3g} m/s², the optimised passive car "
                    f"{on_iso.loc[OPTIMISED_PASSIVE, 'a_w [m/s²]']:.3g} m/s² (the optimised designs were optimised for the bump, not this road).")
    ideal_column, base = "a_w, ideal actuator (exact) [m/s²]", iso_real[m].loc["passive (Table 2)", "a_w [m/s²]"]
    ideal_worse = [v for v, label in GA_CB.items() if iso_real[m].loc[label, ideal_column] >= base]
    if ideal_worse:
        findings.append(f"{m.capitalize()} car on ISO 8608 class {road_class} at {speed:g} m/s: the GA-CB "
                        f"{' and '.join(ideal_worse)} design{'s' if len(ideal_worse) > 1 else ''} ride worse than the passive car "
                        f"of Table 2 (a_w {base:.3g} m/s², simulated) on the ideal actuator already ("
                        + ", ".join(f"{iso_real[m].loc[GA_CB[v], ideal_column]:.3g}" for v in ideal_worse)
                        + " m/s², exact): on that road the loss is the bump-optimised design's, not the actuator's.")
    valid = energy[m][energy[m]["design"].isin(actives[m]) & (energy[m]["within the linear model"] == True)]  # noqa: E712
    worst = valid.sort_values("energy drawn [kWh/100 km]").iloc[-1]
    findings.append(f"{m.capitalize()} car: the most energy an ideal actuator draws over the classes and speeds where the "
                    f"design stays within the linear model is "
                    f"{_kwh(worst['energy drawn [kWh/100 km]'])} ({worst['design']}, class {worst['road class']} "
                    f"at {worst['speed [m/s]']:g} m/s); the peak power on the bump is at most "
                    f"{on_bump[m]['ideal'].loc[actives[m], 'peak power [W]'].max():.3g} W.")
    return findings, key


def real_actuator_conclusion(c: StudyCars, *, on_bump, sweeps, holds_until, semi: SemiActive, iso_real, energy, check,
                             road_class, speed, speeds, c_max, inputs, output_dir, started) -> None:
    """Notebook 12's closing: the paper's claims checked on the real actuator, the findings (its
    key findings first), shown, and results.json written."""
    cars, designs, actives, real_words = c.cars, c.designs, c.actives, c.words
    dampers, grid_checks = semi.dampers, semi.grid_checks
    found, findings, key = [], [], []
    for m in cars:
        found += _real_actuator_claims(m, on_bump, iso_real, real_words, road_class, speed)
        car_findings, car_key = _findings_of_a_car(m, designs, actives, on_bump, sweeps, holds_until, semi.tables,
                                                   dampers, iso_real, energy, real_words, road_class, speed, speeds[0],
                                                   c_max)
        findings += car_findings
        key.append(car_key)
    for m, g in grid_checks.items():
        findings.append(f"{m.capitalize()} car: the hybrid semi-active GA's optimum costs {g['GA / grid']:.4g} times the best "
                        f"of a 12 x 12 grid of its gains ({g['GA evaluations']} evaluations against 144).")
    findings.append(f"Exact and simulated mean actuator power agree within {abs(check['difference / standard error']):.1f} "
                    f"standard errors ({check['design']}, class {road_class} at {speeds[0]:g} m/s).")
    key += [f for f in findings if "the best PID design" in f and "ISO 8608" not in f]
    key += [f for f in findings if "the best PID design" in f and "ISO 8608" in f][:1]
    findings = key[:len(cars)] + findings
    display(claims.ledger(found))
    display(report.markdown([claims.RULES_SENTENCE]))
    display(report.markdown(findings))

    metrics_out = {m: {"ideal": on_bump[m]["ideal"].to_dict(orient="index"), "real": on_bump[m]["real"].to_dict(orient="index"),
                       "semi_active": semi.tables[m].to_dict(orient="index")} for m in cars}
    results = {
        "claims": found, "findings": findings, "key_findings": key,
        "headline": {"quarter car, GA-CB physical on the real actuator: a_w [m/s²]": on_bump["quarter"]["real"].loc["GA-CB physical", "a_w [m/s²]"],
                     "quarter car, best semi-active damper: a_w [m/s²]": semi.tables["quarter"].loc[list(dampers["quarter"]), "a_w [m/s²]"].min()},
        "metrics": metrics_out,
        "iso_real": {m: iso_real[m].to_dict(orient="index") for m in cars},
        "better_until": {m: holds_until[m].to_dict(orient="index") for m in cars},
        "energy": {m: energy[m].to_dict(orient="records") for m in cars},
        "power_check": check, "grid_checks": grid_checks,
        "run_time_s": time.perf_counter() - started,
    }
    write_results(output_dir, "12_real_actuators", results, runs=semi.runs, inputs=inputs)
