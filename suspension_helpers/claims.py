"""The paper's claims, each set beside this study's values and given a verdict by one rule set.

A claim is a dict: ``id``; ``claim`` (a short quote of the paper) and its ``section``;
``paper`` (what the paper says, with its number); ``ours`` (this study's value under each
objective variant, as text); ``verdict`` (one of :data:`VERDICTS`); ``reason``; and the
``evidence`` the verdict follows from, per variant: the numbers each test compared
(``checks``: quantity, value, reference, test, band), whether the claim ``holds`` there, and
for a claim about active suspension the design's ``force_ratio`` (peak actuator force over its
limit) and ``in_effect_passive``. ``passive_too`` marks a limit that the passive car meets as
well. A test recomputes every committed verdict from its evidence by the rules below.

The rules (docs/decisions.md §7), the same for every kind of claim:

1. **Per variant first.** A claim is judged on the design that each objective variant
   (``printed``, ``physical``) optimised. It holds under a variant when every test it names
   holds: every quantity, and at every corner it names ("at the four wheels" is all four).
2. **Then across variants.** Reproduced when it holds under every variant, partly when under
   some but not all, not reproduced when under none; not testable when the study cannot
   measure it (the reason says why).
3. **Each wording has one numeric test** (:data:`BANDS`); changes are always signed against
   the reference, ``value / reference - 1`` (negative: lower):

   =========================================  ==============================================
   the paper says                             holds when
   =========================================  ==============================================
   reduced, lower, improved                   lower than passive by more than 1 %
   significant, prominent, appreciable        lower by at least 10 %
   considerable reduction, reduced            lower by at least 15 % (the paper calls its own
   considerably                               "around 17 %" reduction considerable, 5.1-5.2)
   reduced by more than X %                   lower by at least X %
   no significant difference                  within 10 % of passive
   only a slight difference                   within 5 %
   about X, around X                          within 25 % of X (a change of "about -17 %":
                                              within 25 % of -17 %)
   almost X                                   within 25 % of X and not above it
   from A to B (a settling time)              the passive car within 25 % of A and the
                                              design within 25 % of B
   below L, less than L                       below L; marked "holds for passive too" when
                                              the passive car is below L as well (the limit
                                              then tells nothing about the design)
   =========================================  ==============================================

   Direction alone never earns "partly": where the paper gives a number, the number is tested.
4. **Active claims on active designs.** A claim about what active suspension does is judged
   on designs that are active: a design whose peak actuator force on the bump is below 1 % of
   its force limit (400 N; 1000 N front, 1500 N rear) is *in effect passive* and cannot carry
   such a claim (the claim does not hold under that variant, and the reason says so).
5. Designs near the stability boundary (``models.mode_margins``) are named in the reason.
"""
from __future__ import annotations

import numpy as np

VERDICTS = ("reproduced", "partly", "not reproduced", "not testable")

# the numeric band of each wording (rule 3)
BANDS = {"reduced": 0.01, "significant": 0.10, "considerable": 0.15, "unchanged": 0.10,
         "slight": 0.05, "about": 0.25}
IN_EFFECT_PASSIVE = 0.01        # peak force below 1 % of its limit (rule 4)
FORCE_LIMITS = {"qc": 400.0, "fl": 1000.0, "fr": 1000.0, "rl": 1500.0, "rr": 1500.0}
CORNERS = ("fl", "fr", "rl", "rr")

RULES_SENTENCE = (
    "Verdicts by one rule set (docs/decisions.md §7): a claim is judged per objective variant "
    "on every quantity and corner it names, then reproduced if it holds under every variant, "
    "partly under some, not reproduced under none; \"reduced\" means lower than passive by more "
    "than 1 %, \"significant\" by at least 10 %, \"considerable\" by at least 15 %, \"no "
    "significant difference\" within 10 %, \"slight\" within 5 %, \"about x\" within 25 % of x "
    "(\"almost x\" also not above x); "
    "a design whose peak actuator force stays below 1 % of its limit is in effect passive and "
    "cannot carry a claim about active suspension; a limit the passive car meets too is marked so.")


# ---------------------------------------------------------------------------------------------
# the tests and the verdict

def check_holds(test: str, value: float, reference: float, band: float | None) -> bool:
    """One numeric test of rule 3: ``lower`` (value below reference by more than ``band``),
    ``within`` (value within ``band`` of reference, relative), ``below``, ``at_most``,
    ``at_least``."""
    if not (np.isfinite(value) and np.isfinite(reference)):
        return False
    if test == "lower":
        return value < reference * (1 - band)
    if test == "within":
        return abs(value - reference) <= band * abs(reference)
    if test == "below":
        return value < reference
    if test == "at_most":
        return value <= reference
    if test == "at_least":
        return value >= reference
    raise ValueError(f"unknown test {test!r}")


def verdict_of(holds: dict) -> str:
    """Rule 2: the verdict across variants from ``holds`` (variant -> bool)."""
    flags = list(holds.values())
    return "reproduced" if all(flags) else "partly" if any(flags) else "not reproduced"


def _check(quantity, value, reference, test, band=None) -> dict:
    return {"quantity": quantity, "value": float(value), "reference": float(reference),
            "test": test, "band": band}


def force_ratio(row, model: str) -> float:
    """The largest peak actuator force of a design over its limit (:data:`FORCE_LIMITS`), from a
    metrics row (``metrics.compare_designs``); 0 for a passive design."""
    corners = ("qc",) if model == "quarter" else CORNERS
    columns = ["peak_force"] if model == "quarter" else [f"peak_force_{c}" for c in CORNERS]
    return max((float(row[col]) / FORCE_LIMITS[c] for col, c in zip(columns, corners)
                if col in row.index), default=0.0)


def _near(row) -> bool:
    return bool(row.get("near_boundary", False)) if hasattr(row, "get") else False


def _claim(id, section, claim, paper, evidence: dict, ours: dict, what: str,
           passive_too=None) -> dict:
    """The claim with its verdict (rule 2) and a reason generated from the evidence."""
    holds = {v: e["holds"] for v, e in evidence.items()}
    verdict = verdict_of(holds)
    failed = [v for v, ok in holds.items() if not ok]
    effect = [v for v, e in evidence.items() if e.get("in_effect_passive")]
    near = [v for v, e in evidence.items() if e.get("near_boundary")]
    if verdict == "reproduced":
        reason = f"{what}: holds under {_both(holds)}"
    elif verdict == "partly":
        reason = f"{what}: holds under {_names(v for v in holds if holds[v])}, not under {_names(failed)}"
    else:
        reason = f"{what}: holds under no variant"
    if effect:
        reason += (f"; the {_names(effect)} optimum is in effect passive (peak actuator force "
                   f"{_names(_percent(evidence[v]['force_ratio']) for v in effect)} of its "
                   "limit) and cannot carry a claim about active suspension")
    if near:
        reason += f"; the {_names(near)} design is near the stability boundary"
    if passive_too:
        reason += "; holds for passive too (the passive car meets this limit as well)"
    return {"id": id, "section": section, "claim": claim, "paper": paper, "ours": ours,
            "verdict": verdict, "reason": reason, "evidence": evidence,
            "passive_too": passive_too}


def _percent(ratio) -> str:
    return f"{100 * ratio:.2g} %"


def _names(items) -> str:
    items = list(items)
    return " and ".join(items) if len(items) <= 2 else ", ".join(items[:-1]) + " and " + items[-1]


def _both(holds) -> str:
    return "the passive car" if list(holds) == ["passive"] else (
        "every variant" if len(holds) > 1 else _names(holds))


def _evidence(checks, row=None, model=None, active=False) -> dict:
    """One variant's evidence: its checks, and (``active``) whether the design is in effect
    passive (rule 4); ``holds`` when every check holds and the design can carry the claim."""
    e = {"checks": checks}
    ok = all(check_holds(c["test"], c["value"], c["reference"], c["band"]) for c in checks)
    if active:
        e["force_ratio"] = force_ratio(row, model)
        e["in_effect_passive"] = e["force_ratio"] < IN_EFFECT_PASSIVE
        ok = ok and not e["in_effect_passive"]
    if row is not None:
        e["near_boundary"] = _near(row)
    e["holds"] = bool(ok)
    return e


def _change(value, reference) -> str:
    return f"{100 * (value / reference - 1):+.1f} %" if reference else "-"


def _value(column, value) -> str:
    """``value`` of a metrics column in the reports' unit, the corner named."""
    from .report import metric_label

    _, unit, factor = metric_label(column)
    corner = column.rsplit("_", 1)[1]
    prefix = f"{corner} " if corner in CORNERS else ""
    return f"{prefix}{value * (factor or 1.0):.4g} {unit}"


def _model_of(columns) -> str:
    return "full" if any(c.endswith(CORNERS) for c in columns) else "quarter"


# ---------------------------------------------------------------------------------------------
# the kinds of claim

def against_passive(id, section, claim, passive, actives, columns, what, wording="reduced",
                    model=None, active=True):
    """Each of ``columns`` of every variant's design (``actives``: variant -> metrics row)
    against the passive car's: ``wording`` "reduced", "significant", "considerable" (lower by
    the band), "unchanged" or "slight" (within the band), or a number X for "reduced by more
    than X %" (rule 3)."""
    model = model or _model_of(columns)
    test, band = (("within", BANDS[wording]) if wording in ("unchanged", "slight") else
                  ("lower", wording / 100 if isinstance(wording, (int, float)) else BANDS[wording]))
    paper = (f"lower by more than {wording:g} %" if isinstance(wording, (int, float)) else
             {"reduced": "lower than passive", "significant": "significantly lower (>= 10 %)",
              "considerable": "considerably lower (>= 15 %)",
              "unchanged": "no significant change (within 10 %)",
              "slight": "a slight difference (within 5 %)"}[wording])
    evidence, ours = {}, {}
    for variant, row in actives.items():
        checks = [_check(c, row[c], passive[c], test, band) for c in columns]
        evidence[variant] = _evidence(checks, row, model, active)
        ours[variant] = ", ".join(f"{_value(c, float(row[c]))} ({_change(float(row[c]), float(passive[c]))})"
                                  for c in columns)
    return _claim(id, section, claim, paper, evidence, ours, what)


def below(id, section, claim, passive, actives, column, limit, unit):
    """A peak below ``limit`` (SI) for every variant's design; ``passive_too`` when the passive
    car's is below it as well."""
    evidence = {v: _evidence([_check(column, r[column], limit, "below")], r) for v, r in actives.items()}
    ours = {v: f"{float(r[column]):.4g} {unit}" for v, r in actives.items()}
    ours["passive"] = f"{float(passive[column]):.4g} {unit}"
    passive_check = _check(column, passive[column], limit, "below")
    found = _claim(id, section, claim, f"below {limit:g} {unit}", evidence, ours,
                   f"peak below {limit:g} {unit}", passive_too=bool(
                       check_holds("below", passive_check["value"], limit, None)))
    found["passive_check"] = passive_check
    return found


def about(id, section, claim, values: dict, target, paper, unit="", rows=None, almost=False):
    """``values`` (variant -> number) within 25 % of ``target`` (rule 3), and for ``almost``
    not above it; ``rows`` (variant -> metrics row) to name designs near the stability
    boundary."""
    def checks(x):
        return [_check(paper, x, target, "within", BANDS["about"])] + (
            [_check(paper, x, target, "at_most")] if almost else [])
    evidence = {v: _evidence(checks(x), None if rows is None else rows[v]) for v, x in values.items()}
    ours = {v: f"{x:.3g}{unit}" for v, x in values.items()}
    return _claim(id, section, claim, paper, evidence, ours, f"within 25 % of {target:g}{unit}"
                  + (" and not above it" if almost else ""))


def at_most(id, section, claim, values: dict, limit, paper, unit="", rows=None):
    """``values`` (variant -> number) at most ``limit``."""
    evidence = {v: _evidence([_check(paper, x, limit, "at_most")],
                             None if rows is None else rows[v]) for v, x in values.items()}
    ours = {v: f"{x:.3g}{unit}" for v, x in values.items()}
    return _claim(id, section, claim, paper, evidence, ours, f"at most {limit:g}{unit}")


def settling(id, section, claim, passive_time, paper_passive, active_times=None,
             paper_active=None, rows=None, model="quarter", body=None):
    """The paper's settling times (from the start of the run): the passive car within 25 % of
    ``paper_passive`` and, per variant, the design within 25 % of ``paper_active`` (rule 3);
    an active claim (rule 4) when ``rows`` (variant -> metrics row) are given."""
    passive_check = _check("passive settling time [s]", passive_time, paper_passive, "within",
                           BANDS["about"])
    if active_times is None:
        evidence = {"passive": _evidence([passive_check])}
        ours = {"passive": f"{passive_time:.2f} s"}
        paper = f"{paper_passive:g} s"
    else:
        evidence = {v: _evidence([passive_check, _check("settling time [s]", t, paper_active,
                                                        "within", BANDS["about"])],
                                 rows[v], model, active=True) for v, t in active_times.items()}
        ours = {"passive": f"{passive_time:.2f} s", **{v: f"{t:.2f} s" for v, t in active_times.items()}}
        paper = f"{paper_passive:g} s passive, {paper_active:g} s active"
    what = "both times within 25 % of the paper's" if active_times else "within 25 % of the paper's time"
    found = _claim(id, section, claim, paper, evidence, ours, what)
    if not check_holds("within", passive_time, paper_passive, BANDS["about"]):
        found["reason"] += (f"; the passive car settles in {passive_time:.1f} s from the start "
                            f"of the run (2 % band), not {paper_passive:g} s")
        if body is not None:
            f, zeta = body
            found["reason"] += (f": its body mode ({f:.2f} Hz, damping ratio {zeta:.2f}) decays "
                                f"to 2 % in {np.log(50) / (zeta * 2 * np.pi * f):.1f} s, so the "
                                "paper's time cannot come from Table 2's parameters")
    return found


def lower_than(id, section, claim, designs: dict, others: dict, column, what, model, paper):
    """Per variant, ``designs[v][column]`` lower than ``others[v][column]`` by more than 1 %;
    both must be active (rule 4)."""
    evidence, ours = {}, {}
    for v in designs:
        e = _evidence([_check(column, designs[v][column], others[v][column], "lower",
                              BANDS["reduced"])], designs[v], model, active=True)
        other = _evidence([], others[v], model, active=True)
        if other["in_effect_passive"] and not e["in_effect_passive"]:
            e.update(force_ratio=other["force_ratio"], in_effect_passive=True, holds=False)
        evidence[v] = e
        a, b = float(designs[v][column]), float(others[v][column])
        ours[v] = f"{_value(column, a)} against {_value(column, b)} ({_change(a, b)})"
    return _claim(id, section, claim, paper, evidence, ours, what)


def within_of(id, section, claim, designs: dict, others: dict, column, what, model, wording):
    """Per variant, ``designs[v][column]`` within the band of ``wording`` of
    ``others[v][column]``; both active (rule 4)."""
    evidence, ours = {}, {}
    for v in designs:
        e = _evidence([_check(column, designs[v][column], others[v][column], "within",
                              BANDS[wording])], designs[v], model, active=True)
        other = _evidence([], others[v], model, active=True)
        if other["in_effect_passive"] and not e["in_effect_passive"]:
            e.update(force_ratio=other["force_ratio"], in_effect_passive=True, holds=False)
        evidence[v] = e
        a, b = float(designs[v][column]), float(others[v][column])
        ours[v] = _change(a, b)
    return _claim(id, section, claim, f"within {100 * BANDS[wording]:g} %", evidence, ours, what)


def not_testable(id, section, claim, reason) -> dict:
    return {"id": id, "section": section, "claim": claim, "paper": "-", "ours": {},
            "verdict": "not testable", "reason": reason, "evidence": {}, "passive_too": None}


# ---------------------------------------------------------------------------------------------
# showing them

def ledger(claims):
    """The claims as a table (one row each) for a notebook."""
    import pandas as pd

    rows = []
    for c in claims:
        ours = "; ".join(f"{k}: {v}" for k, v in c["ours"].items())
        verdict = c["verdict"] + (" (holds for passive too)" if c.get("passive_too") else "")
        rows.append({"claim": c["claim"], "section": c["section"], "paper": c["paper"],
                     "this study": ours, "verdict": verdict, "reason": c["reason"]})
    return pd.DataFrame(rows, index=[c["id"] for c in claims])


def summary(claims) -> str:
    """``"k of n claims reproduced (p partly)"``."""
    n = len(claims)
    k = sum(c["verdict"] == "reproduced" for c in claims)
    p = sum(c["verdict"] == "partly" for c in claims)
    return f"{k} of {n} of the paper's claims reproduced ({p} partly)"


# ---------------------------------------------------------------------------------------------
# the claims of each part of the paper

def quarter_car_active(passive, actives, approach, body=None):
    """Sections 5.1 (GA-LQR) and 5.2 (GA-CB) of the quarter car."""
    pre, section = ("qc_lqr", "5.1") if approach == "GA-LQR" else ("qc_cb", "5.2")
    claims = [
        against_passive(f"{pre}_travel", section, "the suspension travel ... reduced with the "
                        "implementation of the active elements", passive, actives,
                        ["peak_travel"], "peak travel lower than passive"),
        against_passive(f"{pre}_sprung", section, "the sprung mass displacement ... reduced",
                        passive, actives, ["peak_sprung_disp"],
                        "peak body displacement lower than passive"),
        against_passive(f"{pre}_unsprung", section, "the unsprung mass displacement all reduced",
                        passive, actives, ["peak_unsprung_disp"],
                        "peak wheel displacement lower than passive"),
        settling(f"{pre}_vst", section, "the VST reduced from around 25 to 7 seconds",
                 float(passive["settling_time"]), 25.0,
                 {v: float(r["settling_time"]) for v, r in actives.items()}, 7.0, actives,
                 "quarter", body),
    ]
    if approach == "GA-LQR":
        changes = {v: 100 * (float(r["peak_sprung_disp"]) / float(passive["peak_sprung_disp"]) - 1)
                   for v, r in actives.items()}
        claims.append(about("qc_lqr_peak_zs", "5.1", "the peak amplitude of sprung mass "
                            "displacement ... around 17 % less than the PSS", changes, -17.0,
                            "a change of about -17 %", " %", actives))
        ratios = {v: float(passive["peak_travel"]) / float(r["peak_travel"])
                  for v, r in actives.items()}
        claims.append(about("qc_lqr_travel_ratio", "5.1", "the maximum suspension travel for the "
                            "PSS is almost double of that for the ASS", ratios, 2.0,
                            "passive / active almost 2", "", actives, almost=True))
    else:
        claims += [
            below("qc_cb_travel_limit", "5.2", "maximum suspension travel is less than 0.127m",
                  passive, actives, "peak_travel", 0.127, "m"),
            about("qc_cb_travel_002", "5.2", "[travel] stayed at the nominal value of around "
                  "0.02m", {v: float(r["peak_travel"]) for v, r in actives.items()}, 0.02,
                  "about 0.02 m", " m", actives),
            below("qc_cb_acc_45", "5.2", "the maximum value of the sprung mass acceleration ... "
                  "less than 4.5m/s^2", passive, actives, "peak_sprung_acc", 4.5, "m/s²"),
            below("qc_cb_acc_1", "5.2", "... and was below 1 m/s^2", passive, actives,
                  "peak_sprung_acc", 1.0, "m/s²"),
        ]
    return claims


def passive_settling(model, passive, body):
    if model == "quarter":
        return [settling("qc_passive_vst", "5.1", "the system takes a long time to settle [VST "
                         "of the PSS around 25 s]", float(passive["settling_time"]), 25.0,
                         body=body)]
    return [settling("fc_passive_vst", "5.3", "[VST of the full car PSS] around 20 seconds",
                     float(passive["settling_time"]), 20.0, body=body)]


def full_car_active(passive, actives, approach, end_of_input=None):
    """Sections 5.3 (GA-LQR) and 5.4 (GA-CB) of the full car."""
    pre, section = ("fc_lqr", "5.3") if approach == "GA-LQR" else ("fc_cb", "5.4")
    vst = 6.0 if approach == "GA-LQR" else 5.0
    claims = [
        against_passive(f"{pre}_travel", section, "reduced the suspension travel (at the four "
                        "wheels)", passive, actives, [f"peak_travel_{c}" for c in CORNERS],
                        "peak travel lower than passive at every corner"),
        against_passive(f"{pre}_pitch_acc", section, "reduced ... the pitch angular "
                        "acceleration", passive, actives, ["rms_pitch_acc"],
                        "RMS pitch acceleration lower than passive", model="full"),
        against_passive(f"{pre}_sprung_acc", section, "reduced ... the sprung mass "
                        "acceleration", passive, actives, ["rms_sprung_acc"],
                        "RMS body acceleration lower than passive", model="full"),
        against_passive(f"{pre}_roll_acc", section, "no significant differences ... roll "
                        "angular acceleration", passive, actives, ["rms_roll_acc"],
                        "RMS roll acceleration within 10 % of passive", "unchanged", "full"),
        against_passive(f"{pre}_unsprung_acc", section, "no significant differences ... "
                        "unsprung mass accelerations (at the four wheels)", passive, actives,
                        [f"rms_unsprung_acc_{c}" for c in CORNERS],
                        "RMS wheel acceleration within 10 % of passive at every corner",
                        "unchanged"),
        settling(f"{pre}_vst", section, f"the VST reduced from around 20 to {vst:g} seconds",
                 float(passive["settling_time"]), 20.0,
                 {v: float(r["settling_time"]) for v, r in actives.items()}, vst, actives,
                 "full"),
        against_passive(f"{pre}_heave", section, "a considerable reduction in the sprung mass "
                        "displacement", passive, actives, ["peak_sprung_disp"],
                        "peak heave lower than passive by at least 15 %", "considerable", "full"),
        against_passive(f"{pre}_unsprung", section, "the overall displacement of the unsprung "
                        "mass ... is lower", passive, actives,
                        [f"peak_unsprung_disp_{c}" for c in CORNERS],
                        "peak wheel displacement lower than passive at every corner"),
        about(f"{pre}_pitch_acc_6s", section, "[pitch acceleration] returns to zero very fast "
              "at about 6 sec", {v: float(r["settling_time_pitch_acc"]) for v, r in actives.items()},
              6.0, "about 6 s", " s", actives),
    ]
    if approach == "GA-CB":
        claims += [
            against_passive("fc_cb_pitch", "5.4", "reduced ... the pitch angle", passive, actives,
                            ["peak_pitch"], "peak pitch lower than passive", model="full"),
            against_passive("fc_cb_pitch_rate", "5.4", "reduced ... the pitch angular velocity",
                            passive, actives, ["peak_pitch_rate"],
                            "peak pitch rate lower than passive", model="full"),
            at_most("fc_cb_vibrations_die", "5.4", "the vibrations die down as soon as the rear "
                    "wheel passes the second bump [the heave settled within 0.5 s of the road's "
                    "end]", {v: float(r["settling_time"]) for v, r in actives.items()},
                    end_of_input + 0.5, f"settled by {end_of_input + 0.5:.2f} s", " s", actives),
            against_passive("fc_cb_heave_30", "5.4", "the maximum displacement of the sprung "
                            "mass has reduced by more than 30%", passive, actives,
                            ["peak_sprung_disp"], "peak heave lower by at least 30 %", 30.0,
                            "full"),
        ]
    return claims


def overall(passive, actives, passive_optimised, lqr, cb, model):
    """The abstract's and the conclusions' claims, on one model: ``actives`` the optimised
    active designs (variant -> metrics row), ``passive_optimised`` the optimised passive
    designs, ``lqr`` and ``cb`` the GA-LQR and GA-CB designs under each variant."""
    pre = "qc" if model == "quarter" else "fc"
    tyre = (["peak_tyre_deflection"] if model == "quarter"
            else [f"peak_tyre_deflection_{c}" for c in CORNERS])
    claims = [
        against_passive(f"{pre}_superior_comfort", "abstract", "the active suspension system "
                        "with optimised ... demonstrated the superior riding comfort [a_w]",
                        passive, actives, ["a_w"], "Wk-weighted RMS acceleration lower than "
                        "passive", model=model),
        against_passive(f"{pre}_superior_road_holding", "abstract", "... and road holding "
                        "[peak tyre deflection]", passive, actives, tyre,
                        "peak tyre deflection lower than passive"
                        + (" at every corner" if model == "full" else ""), model=model),
    ]
    improved = against_passive(
        f"{pre}_passive_optimised", "conclusions", "[optimised passive suspensions] show "
        "significant improvement over the un-optimised passive suspension models [a_w, without "
        "giving up road holding]", passive, passive_optimised, ["a_w"],
        "a_w lower than passive by at least 10 %, peak tyre deflection at most 10 % higher",
        "significant", model, active=False)
    for v, row in passive_optimised.items():     # an improvement not bought with road holding
        extra = [_check(c, row[c], passive[c] * (1 + BANDS["unchanged"]), "at_most") for c in tyre]
        e = improved["evidence"][v]
        e["checks"] += extra
        e["holds"] = e["holds"] and all(check_holds(c["test"], c["value"], c["reference"], None)
                                        for c in extra)
        improved["ours"][v] += "; " + ", ".join(
            f"{_value(c, float(row[c]))} ({_change(float(row[c]), float(passive[c]))})" for c in tyre)
    claims.append(_claim(improved["id"], improved["section"], improved["claim"],
                         "significantly better (>= 10 % lower a_w), road holding kept",
                         improved["evidence"], improved["ours"],
                         "a_w at least 10 % lower and peak tyre deflection at most 10 % higher"))
    claims.append(lower_than(f"{pre}_cb_better", "5.2", "the GA-CB optimisation approach is a "
                             "better alternative [lower a_w than GA-LQR]", cb, lqr, "a_w",
                             "GA-CB's a_w lower than GA-LQR's", model, "GA-CB better (lower a_w)"))
    if model == "quarter":
        claims.append(within_of("qc_lqr_cb_slight", "5.2", "only a slight difference in the "
                                "performance of the GA-LQR and GA-CB optimization approach "
                                "[a_w]", cb, lqr, "a_w", "GA-CB's a_w within 5 % of GA-LQR's",
                                model, "slight"))
    return claims


def random_roads(table, passive: str, actives: dict, model: str, force_ratios: dict):
    """The abstract's "different road profile or road surface condition" on ISO 8608 roads:
    the optimised active designs (``actives``: variant -> design label in ``table``) against
    the passive car, on comfort (a_w) and on road holding (the dynamic tyre load ratio), at
    every class and speed of ``table`` (rows: design, road class, speed [m/s], a_w [m/s²],
    tyre load / static load). A variant holds when its design is lower than passive by more
    than 1 % at every point and active on the bump (``force_ratios``: variant -> its peak
    force over the limit there, :func:`force_ratio`)."""
    pre = "qc" if model == "quarter" else "fc"
    keys = ["road class", "speed [m/s]"]
    base = table[table["design"] == passive].set_index(keys)
    claims = []
    for column, what, claim in (
            ("a_w [m/s²]", "a_w", "superior riding comfort ... when the vehicle is subjected to "
                                  "different road profile or road surface condition"),
            ("tyre load / static load", "the RMS dynamic tyre load", "[superior] road holding "
                                                                      "... on different road surfaces")):
        evidence, ours = {}, {}
        for variant, label in actives.items():
            rows = table[table["design"] == label].set_index(keys)
            checks = [_check(f"{column} at class {k[0]}, {k[1]:g} m/s", rows.loc[k, column],
                             base.loc[k, column], "lower", BANDS["reduced"]) for k in rows.index]
            e = {"checks": checks, "force_ratio": float(force_ratios[variant])}
            e["in_effect_passive"] = e["force_ratio"] < IN_EFFECT_PASSIVE
            e["holds"] = bool(all(check_holds(c["test"], c["value"], c["reference"], c["band"])
                                  for c in checks) and not e["in_effect_passive"])
            evidence[variant] = e
            ratio = (rows[column] / base[column]).astype(float)
            ours[variant] = (f"{ratio.min():.3g} times passive at all {ratio.size} class/speed "
                             "points (a linear car's ratio: both scale alike)"
                             if np.isclose(ratio.min(), ratio.max(), rtol=1e-6) else
                             f"{ratio.min():.3g} to {ratio.max():.3g} times passive over "
                             f"{ratio.size} class/speed points")
        claims.append(_claim(f"{pre}_random_{'comfort' if column.startswith('a_w') else 'holding'}",
                             "abstract", claim, "better than passive", evidence, ours,
                             f"{what} lower than passive at every class and speed"))
    return claims
