"""The paper's claims, each set beside this study's value and given a verdict.

A claim is a dict: ``id``, ``claim`` (a short quote of the paper), ``paper`` (its figure),
``ours`` (this study's value under each objective variant), ``verdict`` (``"reproduced"``,
``"partly"``, ``"not reproduced"`` or ``"not testable"``) and ``reason``. The functions below
take the metrics rows (``metrics.compare_designs``) of the passive car and of the optimised
design under each variant, and return a notebook's claims; notebooks show them with
:func:`ledger` and store them in results.json under ``"claims"``.

Verdict rules, the same for every claim: a quantity "reduced" is reproduced when it is lower
than passive by more than 1 % under every variant (and at every corner the claim names),
partly when under some; "not significantly changed" means within 10 % of passive; "about x"
means within 25 % of x; a limit ("below x") must hold under every variant.
"""
from __future__ import annotations

import numpy as np

VERDICTS = ("reproduced", "partly", "not reproduced", "not testable")
CHANGE = 0.01          # a reduction must exceed 1 % to count
UNCHANGED = 0.10       # "no significant change": within 10 %
ABOUT = 0.25           # "about x": within 25 %


def _claim(id, claim, paper, ours, verdict, reason):
    assert verdict in VERDICTS
    return {"id": id, "claim": claim, "paper": paper, "ours": ours, "verdict": verdict,
            "reason": reason}


def _of_all(flags):
    flags = list(flags)
    return "reproduced" if all(flags) else "partly" if any(flags) else "not reproduced"


def _against_passive(passive, actives, columns, holds):
    """(ours, flags): per variant the ``columns`` against passive as text (:func:`_pct`), and
    ``holds(active, passive)`` for every variant and column."""
    ours, flags = {}, []
    for variant, row in actives.items():
        pairs = [(float(row[column]), float(passive[column])) for column in columns]
        flags += [holds(a, p) for a, p in pairs]
        ours[variant] = ", ".join(_pct(column, a, p) for column, (a, p) in zip(columns, pairs))
    return ours, flags


def reduced(id, claim, passive, actives, columns, what):
    """Each of ``columns`` lower than passive under every variant."""
    ours, flags = _against_passive(passive, actives, columns, lambda a, p: a < p * (1 - CHANGE))
    verdict = _of_all(flags)
    reason = {"reproduced": f"{what} lower than passive under both variants",
              "partly": f"{what} lower than passive only in some cases (see the figures)",
              "not reproduced": f"{what} not lower than passive"}[verdict]
    return _claim(id, claim, "reduced", ours, verdict, reason)


def unchanged(id, claim, passive, actives, columns, what):
    """Each of ``columns`` within 10 % of passive under every variant."""
    ours, flags = _against_passive(passive, actives, columns, lambda a, p: abs(a - p) <= UNCHANGED * p)
    verdict = _of_all(flags)
    reason = {"reproduced": f"{what} within 10 % of passive",
              "partly": f"{what} within 10 % of passive only in some cases",
              "not reproduced": f"{what} changes by more than 10 %"}[verdict]
    return _claim(id, claim, "no significant change", ours, verdict, reason)


def below(id, claim, actives, column, limit, unit):
    """A peak below ``limit`` under every variant (SI units)."""
    ours = {v: f"{float(r[column]):.4g} {unit}" for v, r in actives.items()}
    verdict = _of_all(float(r[column]) < limit for r in actives.values())
    return _claim(id, claim, f"below {limit:g} {unit}", ours, verdict,
                  f"peak {'below' if verdict == 'reproduced' else 'not always below'} "
                  f"{limit:g} {unit}")


def about(id, claim, values: dict, target, paper, unit="", direction=None):
    """``values`` (variant -> number) within 25 % of ``target``; partly if at least the
    direction holds (``direction(value)`` True)."""
    ours = {v: f"{x:.3g}{unit}" for v, x in values.items()}
    close = [abs(x - target) <= ABOUT * abs(target) for x in values.values()]
    if all(close):
        verdict, reason = "reproduced", f"within 25 % of {target:g}{unit}"
    elif direction is not None and all(direction(x) for x in values.values()):
        verdict, reason = "partly", f"the direction holds, the size is not within 25 % of {target:g}{unit}"
    else:
        verdict, reason = "not reproduced", f"not within 25 % of {target:g}{unit}"
    return _claim(id, claim, paper, ours, verdict, reason)


def at_least(id, claim, values: dict, limit, paper, unit=""):
    """``values`` (variant -> number) at least ``limit`` under every variant."""
    ours = {v: f"{x:.3g}{unit}" for v, x in values.items()}
    verdict = _of_all(x >= limit for x in values.values())
    return _claim(id, claim, paper, ours, verdict,
                  f"{'at least' if verdict == 'reproduced' else 'not always at least'} "
                  f"{limit:g}{unit}")


def at_most(id, claim, values: dict, limit, paper, unit=""):
    """``values`` (variant -> number) at most ``limit`` under every variant."""
    ours = {v: f"{x:.3g}{unit}" for v, x in values.items()}
    verdict = _of_all(x <= limit for x in values.values())
    return _claim(id, claim, paper, ours, verdict,
                  f"{'at most' if verdict == 'reproduced' else 'not always at most'} "
                  f"{limit:g}{unit}")


def settling(id, claim, passive_time, paper_passive, active_times=None, paper_active=None,
             body=None):
    """The paper's settling times (vibration settling time, from the start of the run)."""
    ours = {"passive": f"{passive_time:.2f} s"}
    ok = [abs(passive_time - paper_passive) <= ABOUT * paper_passive]
    paper = f"{paper_passive:g} s"
    if active_times is not None:
        ours.update({v: f"{t:.2f} s" for v, t in active_times.items()})
        ok += [abs(t - paper_active) <= ABOUT * paper_active for t in active_times.values()]
        paper = f"{paper_passive:g} s passive, {paper_active:g} s active"
    if all(ok):
        return _claim(id, claim, paper, ours, "reproduced", "within 25 % of the paper's times")
    reason = (f"the passive car settles in {passive_time:.1f} s from the start of the run "
              f"(2 % band), not {paper_passive:g} s")
    if body is not None:
        f, zeta = body
        reason += (f": its body mode ({f:.2f} Hz, damping ratio {zeta:.2f}) decays to 2 % "
                   f"{np.log(50) / (zeta * 2 * np.pi * f):.1f} s after the last bump, so the "
                   f"paper's time cannot come from Table 2's parameters")
    partly = active_times is not None and all(t < passive_time for t in active_times.values())
    return _claim(id, claim, paper, ours, "partly" if partly else "not reproduced",
                  reason + ("; the active designs do settle sooner" if partly else ""))


def _pct(column, a, p):
    """``a`` in the reports' unit, with its change against ``p``; a corner named."""
    from .report import metric_label

    _, unit, factor = metric_label(column)
    corner = column.rsplit("_", 1)[1]
    prefix = f"{corner} " if corner in CORNERS else ""
    change = f" ({100 * (a / p - 1):+.0f} %)" if p else ""
    return f"{prefix}{a * (factor or 1.0):.4g} {unit}{change}"


def ledger(claims):
    """The claims as a table (one row each) for a notebook."""
    import pandas as pd

    rows = []
    for c in claims:
        ours = "; ".join(f"{k}: {v}" for k, v in c["ours"].items())
        rows.append({"claim": c["claim"], "paper": c["paper"], "this study": ours,
                     "verdict": c["verdict"], "reason": c["reason"]})
    return pd.DataFrame(rows, index=[c["id"] for c in claims])


def summary(claims) -> str:
    """``"k of n claims reproduced (p partly)"``."""
    n = len(claims)
    k = sum(c["verdict"] == "reproduced" for c in claims)
    p = sum(c["verdict"] == "partly" for c in claims)
    return f"{k} of {n} of the paper's claims reproduced ({p} partly)"


# ---------------------------------------------------------------------------------------------
# the claims of each part of the paper

CORNERS = ("fl", "fr", "rl", "rr")


def quarter_car_active(passive, actives, approach, body=None):
    """Sections 5.1 (GA-LQR) and 5.2 (GA-CB) of the quarter car."""
    pre = "qc_lqr" if approach == "GA-LQR" else "qc_cb"
    claims = [
        reduced(f"{pre}_travel", "the suspension travel ... reduced", passive, actives,
                ["peak_travel"], "peak travel"),
        reduced(f"{pre}_sprung", "the sprung mass displacement ... reduced", passive, actives,
                ["peak_sprung_disp"], "peak body displacement"),
        reduced(f"{pre}_unsprung", "the unsprung mass displacement ... reduced", passive,
                actives, ["peak_unsprung_disp"], "peak wheel displacement"),
        settling(f"{pre}_vst", "the VST reduced from around 25 to 7 seconds",
                 float(passive["settling_time"]), 25.0,
                 {v: float(r["settling_time"]) for v, r in actives.items()}, 7.0, body),
    ]
    if approach == "GA-LQR":
        reductions = {v: 100 * (1 - float(r["peak_sprung_disp"]) / float(passive["peak_sprung_disp"]))
                      for v, r in actives.items()}
        claims.append(about("qc_lqr_peak_zs", "the peak amplitude of sprung mass displacement "
                            "... around 17 % less than the PSS", reductions, 17.0,
                            "17 % lower", " %", lambda x: x > 0))
        ratios = {v: float(passive["peak_travel"]) / float(r["peak_travel"])
                  for v, r in actives.items()}
        claims.append(about("qc_lqr_travel_ratio", "the maximum suspension travel for the PSS "
                            "is almost double of that for the ASS", ratios, 2.0, "about 2",
                            "", lambda x: x > 1))
    else:
        claims += [
            below("qc_cb_travel_limit", "maximum suspension travel is less than 0.127 m",
                  actives, "peak_travel", 0.127, "m"),
            about("qc_cb_travel_002", "[travel] stayed at the nominal value of around 0.02 m",
                  {v: float(r["peak_travel"]) for v, r in actives.items()}, 0.02,
                  "about 0.02 m", " m"),
            below("qc_cb_acc_45", "the maximum value of the sprung mass acceleration ... less "
                  "than 4.5 m/s^2", actives, "peak_sprung_acc", 4.5, "m/s²"),
            below("qc_cb_acc_1", "... and was below 1 m/s^2", actives, "peak_sprung_acc", 1.0,
                  "m/s²"),
        ]
    return claims


def passive_settling(model, passive, body):
    if model == "quarter":
        return [settling("qc_passive_vst", "the system takes a long time to settle [VST of "
                         "the PSS around 25 s]", float(passive["settling_time"]), 25.0,
                         body=body)]
    return [settling("fc_passive_vst", "[VST of the full car PSS] around 20 seconds",
                     float(passive["settling_time"]), 20.0, body=body)]


def full_car_active(passive, actives, approach, end_of_input=None):
    """Sections 5.3 (GA-LQR) and 5.4 (GA-CB) of the full car."""
    pre = "fc_lqr" if approach == "GA-LQR" else "fc_cb"
    vst = 6.0 if approach == "GA-LQR" else 5.0
    claims = [
        reduced(f"{pre}_travel", "reduced the suspension travel (at the four wheels)", passive,
                actives, [f"peak_travel_{c}" for c in CORNERS], "peak travel at every corner"),
        reduced(f"{pre}_pitch_acc", "reduced ... the pitch angular acceleration", passive,
                actives, ["rms_pitch_acc"], "RMS pitch acceleration"),
        reduced(f"{pre}_sprung_acc", "reduced ... the sprung mass acceleration", passive,
                actives, ["rms_sprung_acc"], "RMS body acceleration"),
        unchanged(f"{pre}_roll_acc", "no significant differences ... roll angular "
                  "acceleration", passive, actives, ["rms_roll_acc"], "RMS roll acceleration"),
        unchanged(f"{pre}_unsprung_acc", "no significant differences ... unsprung mass "
                  "accelerations (at the four wheels)", passive, actives,
                  [f"rms_unsprung_acc_{c}" for c in CORNERS], "RMS wheel acceleration"),
        settling(f"{pre}_vst", f"the VST reduced from around 20 to {vst:g} seconds",
                 float(passive["settling_time"]), 20.0,
                 {v: float(r["settling_time"]) for v, r in actives.items()}, vst),
        reduced(f"{pre}_heave", "a considerable reduction in the sprung mass displacement",
                passive, actives, ["peak_sprung_disp"], "peak heave"),
        reduced(f"{pre}_unsprung", "the overall displacement of the unsprung mass ... is lower",
                passive, actives, [f"peak_unsprung_disp_{c}" for c in CORNERS],
                "peak wheel displacement at every corner"),
        about(f"{pre}_pitch_acc_6s", "[pitch acceleration] returns to zero very fast at about "
              "6 sec", {v: float(r["settling_time_pitch_acc"]) for v, r in actives.items()},
              6.0, "about 6 s", " s"),
    ]
    if approach == "GA-CB":
        claims += [
            reduced("fc_cb_pitch", "reduced ... the pitch angle", passive, actives,
                    ["peak_pitch"], "peak pitch"),
            reduced("fc_cb_pitch_rate", "reduced ... the pitch angular velocity", passive,
                    actives, ["peak_pitch_rate"], "peak pitch rate"),
            at_most("fc_cb_vibrations_die", "the vibrations die down as soon as the rear wheel "
                    "passes the second bump [the heave settled within 0.5 s of the road's end]",
                    {v: float(r["settling_time"]) for v, r in actives.items()},
                    end_of_input + 0.5, f"settled by {end_of_input + 0.5:.2f} s", " s"),
            at_least("fc_cb_heave_30", "the maximum displacement of the sprung mass has reduced "
                     "by more than 30 %",
                     {v: 100 * (1 - float(r["peak_sprung_disp"]) / float(passive["peak_sprung_disp"]))
                      for v, r in actives.items()}, 30.0, "more than 30 %", " %"),
        ]
    return claims


def overall(passive, actives, passive_optimised, lqr, cb, model):
    """The abstract's and the conclusions' claims, on one model: ``actives`` the optimised
    active designs (label -> metrics row), ``passive_optimised`` the optimised passive
    designs, ``lqr`` and ``cb`` the GA-LQR and GA-CB designs under each variant."""
    pre = "qc" if model == "quarter" else "fc"
    tyre = (["peak_tyre_deflection"] if model == "quarter"
            else [f"peak_tyre_deflection_{c}" for c in CORNERS])
    claims = [
        reduced(f"{pre}_superior_comfort", "the active suspension system with optimised ... "
                "demonstrated the superior riding comfort [a_w]", passive, actives, ["a_w"],
                "the Wk-weighted RMS acceleration"),
        reduced(f"{pre}_superior_road_holding", "... and road holding [peak tyre deflection]",
                passive, actives, tyre, "peak tyre deflection"),
        reduced(f"{pre}_passive_optimised", "[optimised passive suspensions] show significant "
                "improvement over the un-optimised passive suspension models [a_w]", passive,
                passive_optimised, ["a_w"], "the Wk-weighted RMS acceleration"),
    ]
    better = {v: float(cb[v]["a_w"]) < float(lqr[v]["a_w"]) * (1 - CHANGE) for v in cb}
    claims.append(_claim(
        f"{pre}_cb_better", "the GA-CB optimisation approach is a better alternative [lower a_w "
        "than GA-LQR]", "GA-CB better",
        {v: f"a_w {float(cb[v]['a_w']):.4g} (CB) against {float(lqr[v]['a_w']):.4g} (LQR) m/s²"
         for v in cb}, _of_all(better.values()),
        "judged on comfort, the quantity both objectives weigh most"))
    if model == "quarter":
        close = {v: abs(float(cb[v]["a_w"]) / float(lqr[v]["a_w"]) - 1) <= UNCHANGED for v in cb}
        claims.append(_claim(
            "qc_lqr_cb_slight", "only a slight difference in the performance of the GA-LQR and "
            "GA-CB optimization approach [a_w within 10 %]", "slight difference",
            {v: f"{100 * (float(cb[v]['a_w']) / float(lqr[v]['a_w']) - 1):+.0f} % (CB against "
             f"LQR)" for v in cb}, _of_all(close.values()), "on the Wk-weighted RMS acceleration"))
    return claims


def random_roads(table, passive: str, actives: dict, model: str):
    """The abstract's "different road profile or road surface condition" on ISO 8608 roads:
    the optimised active designs (``actives``: variant -> design label in ``table``) against
    the passive car, on comfort (a_w) and on road holding (the dynamic tyre load ratio), at
    every class and speed of ``table`` (rows: design, road class, speed [m/s], a_w [m/s²],
    tyre load / static load). Reproduced when lower than passive by more than 1 % at every
    point under every variant; ``ours`` gives the range of the ratio to passive."""
    pre = "qc" if model == "quarter" else "fc"
    keys = ["road class", "speed [m/s]"]
    base = table[table["design"] == passive].set_index(keys)
    claims = []
    for column, what, claim in (
            ("a_w [m/s²]", "a_w", "superior riding comfort ... when the vehicle is subjected to "
                                  "different road profile or road surface condition"),
            ("tyre load / static load", "the RMS dynamic tyre load", "[superior] road holding "
                                                                      "... on different road surfaces")):
        ours, flags = {}, []
        for variant, label in actives.items():
            ratio = (table[table["design"] == label].set_index(keys)[column] / base[column]).astype(float)
            flags.append(bool(np.all(ratio < 1 - CHANGE)))
            if np.isclose(ratio.min(), ratio.max(), rtol=1e-6):
                ours[variant] = (f"{ratio.min():.3g} times passive at all {ratio.size} class/speed "
                                 "points (a linear car's ratio: both scale alike)")
            else:
                ours[variant] = (f"{ratio.min():.3g} to {ratio.max():.3g} times passive over "
                                 f"{ratio.size} class/speed points")
        verdict = _of_all(flags)
        reason = {"reproduced": f"{what} lower than passive at every class and speed, under both variants",
                  "partly": f"{what} lower than passive at every point under some variants only",
                  "not reproduced": f"{what} not lower than passive at every point under any variant"}[verdict]
        claims.append(_claim(f"{pre}_random_{'comfort' if column.startswith('a_w') else 'holding'}",
                             claim, "better than passive", ours, verdict, reason))
    return claims
