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
   outperformed (no measure worse)            no measure above passive by more than 1 %
   the constraints are followed, met          every g_i at most 1e-3 (Table 1's constraint
                                              tolerance)
   similar (to another design)                on every quantity named, the same direction of
                                              change against passive as the other design
                                              (lower by more than 1 %, within 1 %, or higher
                                              by at least 1 %)
   the best (among the designs compared)      at most every other design's value
   the best balance (of two measures)         non-dominated: against every other design,
                                              lower or equal on at least one measure
                                              (``min(a / a_other, b / b_other) <= 1``)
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
import pandas as pd

from .report import metric_label, titled

VERDICTS = ("reproduced", "partly", "not reproduced", "not testable")

# the numeric band of each wording (rule 3)
BANDS = {"reduced": 0.01, "significant": 0.10, "considerable": 0.15, "unchanged": 0.10,
         "slight": 0.05, "about": 0.25}
IN_EFFECT_PASSIVE = 0.01        # peak force below 1 % of its limit (rule 4)
CONSTRAINT_TOLERANCE = 1e-3     # Table 1's constraint tolerance: g_i <= 1e-3 counts as met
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
            "passive_too": passive_too, "cause": cause_of(evidence)}


# Why a claim does not hold, in a few kinds, so that a study's disagreements can be counted by
# what accounts for them (the index's summary); the first that applies, in this order.
CAUSES = {
    "in effect passive": "an optimum whose actuator does essentially nothing cannot carry a claim "
                         "about active suspension",
    "settling": "the paper's settling times cannot come from its own Table 2 car",
    "worse": "the optimised design is not better on the quantity the paper says it improves",
    "smaller": "the effect goes the paper's way but is smaller than its number or qualifier",
    "number": "the value is not within the band of the paper's number",
    "limit": "a limit or constraint the paper says is met is not met",
}


def cause_of(evidence: dict) -> str | None:
    """The kind (:data:`CAUSES`) of the checks that fail under the variants where a claim does
    not hold, None where it holds everywhere."""
    failing = [e for e in evidence.values() if not e["holds"]]
    if not failing:
        return None
    checks = [c for e in failing for c in e["checks"]
              if not check_holds(c["test"], c["value"], c["reference"], c["band"])]
    if not checks and any(e.get("in_effect_passive") for e in failing):
        return "in effect passive"
    if any(c["quantity"].startswith("passive settling") for c in checks):
        return "settling"
    kinds = ["worse" if c["test"] == "lower" and c["value"] >= c["reference"] else
             "smaller" if c["test"] == "lower" else
             "number" if c["test"] == "within" else "limit" for c in checks]
    return max(CAUSES, key=lambda k: (kinds.count(k), -list(CAUSES).index(k))) if kinds else "limit"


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
    ok = bool(checks) and all(check_holds(c["test"], c["value"], c["reference"], c["band"])
                              for c in checks)
    rows = row if isinstance(row, (list, tuple)) else [] if row is None else [row]
    if active:                  # several designs: the least active one decides (rule 4)
        e["force_ratio"] = min(force_ratio(r, model) for r in rows)
        e["in_effect_passive"] = e["force_ratio"] < IN_EFFECT_PASSIVE
        ok = ok and not e["in_effect_passive"]
    if rows:
        e["near_boundary"] = any(_near(r) for r in rows)
    e["holds"] = bool(ok)
    return e


def _change(value, reference) -> str:
    return f"{100 * (value / reference - 1):+.1f} %" if reference else "-"


def _value(column, value) -> str:
    """``value`` of a metrics column in the reports' unit, the corner named."""
    _, unit, factor = metric_label(column)
    corner = column.rsplit("_", 1)[-1]
    prefix = f"{corner} " if corner in CORNERS else ""
    return f"{prefix}{value * (factor or 1.0):.4g} {unit}"


def metric_name(column) -> str:
    """The readable name of a metrics column, corners spelled out (``report.metric_label``)."""
    return metric_label(column)[0]


def _model_of(columns) -> str:
    return "full" if any(c.endswith(CORNERS) for c in columns) else "quarter"


# ---------------------------------------------------------------------------------------------
# the kinds of claim

def against_passive(id, section, claim, passive, actives, columns, what, wording="reduced",
                    model=None, active=True):
    """Each of ``columns`` of every variant's design (``actives``: variant -> metrics row)
    against the passive car's: ``wording`` "reduced", "significant", "considerable" (lower by
    the band), "unchanged" or "slight" (within the band), "not_worse" (at most 1 % above:
    the reference stored is passive's value times 1.01), or a number X for "reduced by more
    than X %" (rule 3)."""
    model = model or _model_of(columns)
    test, band = (("within", BANDS[wording]) if wording in ("unchanged", "slight") else
                  ("at_most", BANDS["reduced"]) if wording == "not_worse" else
                  ("lower", wording / 100 if isinstance(wording, (int, float)) else BANDS[wording]))
    paper = (f"lower by more than {wording:g} %" if isinstance(wording, (int, float)) else
             {"reduced": "lower than passive", "significant": "significantly lower (>= 10 %)",
              "considerable": "considerably lower (>= 15 %)",
              "unchanged": "no significant change (within 10 %)",
              "slight": "a slight difference (within 5 %)",
              "not_worse": "no measure worse than passive (by more than 1 %)"}[wording])
    scale = 1 + BANDS["reduced"] if wording == "not_worse" else 1.0
    evidence, ours = {}, {}
    for variant, row in actives.items():
        checks = [_check(c, row[c], passive[c] * scale, test, band) for c in columns]
        evidence[variant] = _evidence(checks, row, model, active)
        named = len({c[:-3] if c.endswith(CORNERS) else c for c in columns}) > 1
        ours[variant] = ", ".join(
            (f"{metric_name(c[:-3] if c.endswith(CORNERS) else c)} " if named else "")
            + f"{_value(c, float(row[c]))} ({_change(float(row[c]), float(passive[c]))})"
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
    """Per variant, ``designs[v][column]`` (one column or a list, every one) within the band of
    ``wording`` of ``others[v][column]``; both active (rule 4)."""
    columns = [column] if isinstance(column, str) else list(column)
    evidence, ours = {}, {}
    for v in designs:
        e = _evidence([_check(c, designs[v][c], others[v][c], "within", BANDS[wording])
                       for c in columns], designs[v], model, active=True)
        other = _evidence([], others[v], model, active=True)
        if other["in_effect_passive"] and not e["in_effect_passive"]:
            e.update(force_ratio=other["force_ratio"], in_effect_passive=True, holds=False)
        evidence[v] = e
        ours[v] = ", ".join(f"{metric_name(c)} {_change(float(designs[v][c]), float(others[v][c]))}"
                            for c in columns)
    return _claim(id, section, claim, f"within {100 * BANDS[wording]:g} %", evidence, ours, what)


def checked(id, section, claim, paper, checks: dict, ours: dict, what, rows=None, model=None,
            active=False) -> dict:
    """The general kind: per variant, every one of ``checks[v]`` (made by :func:`check`)
    holds; ``rows[v]`` (a metrics row, or a list of them) names designs near the stability
    boundary and, for an ``active`` claim, the designs that must be active (rule 4)."""
    evidence = {v: _evidence(c, None if rows is None else rows[v], model, active)
                for v, c in checks.items()}
    return _claim(id, section, claim, paper, evidence, ours, what)


def check(quantity, value, reference, test, band=None) -> dict:
    """One check of rule 3's tests (``lower``, ``within``, ``below``, ``at_most``,
    ``at_least``), as the evidence stores it."""
    return _check(quantity, value, reference, test, band)


def constraints_met(id, section, claim, g: dict, names, what, rows=None, model=None,
                    shown=None) -> dict:
    """"The constraints are followed": per variant every constraint of ``names`` of every
    design of ``g[v]`` (design label -> {constraint: g value}) at most
    :data:`CONSTRAINT_TOLERANCE` (Table 1's 1e-3); ``what`` says which designs. ``shown`` (label -> {constraint: g}) are
    further designs whose violations ``ours`` lists without judging them."""
    checks, ours = {}, {}
    for v, designs in g.items():
        checks[v] = [_check(f"{label}: {n}", values[n], CONSTRAINT_TOLERANCE, "at_most")
                     for label, values in designs.items() for n in names]
        ours[v] = _violations(designs, names)
    for label, values in (shown or {}).items():
        ours[label] = _violations({label: values}, names)
    return checked(id, section, claim, f"every g_i <= {CONSTRAINT_TOLERANCE:g} ({_range(names)})",
                   checks, ours, f"{_range(names)} at most {CONSTRAINT_TOLERANCE:g} (met)"
                   + (f" {what}" if what else ""), rows, model)


def _range(names) -> str:
    names = list(names)
    return names[0] if len(names) == 1 else f"{names[0]}..{names[-1]}" if len(names) > 3 else ", ".join(names)


def _violations(designs: dict, names) -> str:
    parts = []
    for label, values in designs.items():
        bad = {n: float(values[n]) for n in names if float(values[n]) > CONSTRAINT_TOLERANCE}
        worst = max(names, key=lambda n: float(values[n]))
        parts.append(f"{label}: " + (", ".join(f"{n} {x:+.3g}" for n, x in bad.items()) + " violated"
                                     if bad else f"all met (largest {worst} = {float(values[worst]):+.3g})"))
    return "; ".join(parts)


def _readable(quantity) -> str:
    """A metrics column's readable name; any other quantity as it is."""
    try:
        return metric_name(quantity)
    except (KeyError, ValueError):
        return quantity


def _direction(value, reference) -> str:
    change = value / reference - 1 if reference else 0.0
    return ("lower" if change < -BANDS["reduced"] else "higher" if change > BANDS["reduced"]
            else "unchanged")


def similar(id, section, claim, pairs: dict, what, rows=None, model=None, names=("A", "B")):
    """"Similar results": per variant, on every quantity of ``pairs[v]`` (a list of
    ``(quantity, a, a_passive, b, b_passive)``), design A changes against its passive car in
    the direction design B does against its own: where B is lower by more than 1 %, A lower
    by more than 1 % (``lower``); where B is within 1 %, A within 1 % (``within``); where B is
    higher, A at least 1 % higher (``at_least`` passive times 1.01). Both must be active
    (``rows[v]``: their two metrics rows, rule 4)."""
    checks, ours = {}, {}
    for v, items in pairs.items():
        checks[v], parts = [], []
        for quantity, a, a_ref, b, b_ref in items:
            way = _direction(float(b), float(b_ref))
            label = f"{quantity} ({names[1]} {_change(float(b), float(b_ref))}: {way})"
            checks[v].append(
                _check(label, a, a_ref, "lower", BANDS["reduced"]) if way == "lower" else
                _check(label, a, a_ref, "within", BANDS["reduced"]) if way == "unchanged" else
                _check(label, a, float(a_ref) * (1 + BANDS["reduced"]), "at_least"))
            parts.append(f"{_readable(quantity)} {_change(float(a), float(a_ref))} against "
                         f"{_change(float(b), float(b_ref))}")
        ours[v] = f"{names[0]} against {names[1]}, each against passive: " + ", ".join(parts)
    return checked(id, section, claim, "the same direction of change against passive", checks,
                   ours, what, rows, model, active=rows is not None)


def lowest(id, section, claim, tables: dict, designs: dict, column, what, model,
           paper="the lowest of the designs compared"):
    """"The best": per variant, design ``designs[v]`` of ``tables[v]`` (label -> metrics row,
    the designs compared under that variant) at most every other design's ``column``; the
    design must be active (rule 4)."""
    checks, ours, rows = {}, {}, {}
    for v, table in tables.items():
        mine = table[designs[v]]
        checks[v] = [_check(f"{column} against {label}", mine[column], row[column], "at_most")
                     for label, row in table.items() if label != designs[v]]
        best = min(table, key=lambda label: float(table[label][column]))
        ours[v] = (f"{designs[v]} {_value(column, float(mine[column]))}; the lowest: {best} "
                   f"{_value(column, float(table[best][column]))}")
        rows[v] = mine
    return checked(id, section, claim, paper, checks, ours, what, rows, model, active=True)


def non_dominated(id, section, claim, tables: dict, designs: dict, columns, what, model,
                  paper="non-dominated among the designs compared"):
    """"The best balance" of two measures (``columns``, lower is better): per variant, no
    other design of ``tables[v]`` is lower on both. One check per other design:
    ``min(a / a_other, b / b_other)`` at most 1 (lower or equal on at least one measure);
    the design must be active (rule 4). ``tables[v][label][column]`` may be any number (a
    worst corner, say) besides a metrics column."""
    first, second = columns
    checks, ours, rows = {}, {}, {}
    for v, table in tables.items():
        mine = table[designs[v]]
        checks[v], beaten = [], []
        for label, row in table.items():
            if label == designs[v]:
                continue
            ratio = min(float(mine[first]) / float(row[first]), float(mine[second]) / float(row[second]))
            checks[v].append(_check(f"min({first}, {second} over {label}'s)", ratio, 1.0, "at_most"))
            if ratio > 1.0:
                beaten.append(label)
        ours[v] = (f"{designs[v]}: " + (f"dominated by {_names(beaten)}" if beaten else
                                        "no design lower on both"))
        rows[v] = mine
    return checked(id, section, claim, paper, checks, ours, what, rows, model, active=True)


# ---------------------------------------------------------------------------------------------
# showing them

def ledger(claims):
    """The claims as a table for a notebook's report, one row each in the paper's words (the
    claims' ids stay in results.json)."""
    rows = []
    for c in claims:
        ours = "; ".join(f"{k}: {v}" for k, v in c["ours"].items())
        verdict = c["verdict"] + (" (holds for passive too)" if c.get("passive_too") else "")
        rows.append({"the paper says": c["claim"], "section": c["section"], "paper's figure": c["paper"],
                     "this study": ours, "verdict": verdict, "reason": c["reason"]})
    return titled(pd.DataFrame(rows), "The paper's claims, this study's values and the verdicts")



def summary(claims) -> str:
    """``"k of n of the paper's claims reproduced (p partly)"``; claims that test the paper
    beyond what it reports (``extension``) are counted apart."""
    def count(found):
        k = sum(c["verdict"] == "reproduced" for c in found)
        p = sum(c["verdict"] == "partly" for c in found)
        return k, len(found), p

    papers = [c for c in claims if not c.get("extension")]
    beyond = [c for c in claims if c.get("extension")]
    parts = []
    if papers or not beyond:
        k, n, p = count(papers)
        parts.append(f"{k} of {n} of the paper's claims reproduced ({p} partly)")
    if beyond:
        k, n, p = count(beyond)
        parts.append(f"{k} of {n} claims of an extension beyond the paper (roads it did not "
                     f"test) hold ({p} partly)")
    return "; ".join(parts)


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
        settling(f"{pre}_vst", section, "The VST reduced from around 25 to 7 seconds" if
                 approach == "GA-LQR" else "the VST is reduced from 25 to 7 seconds as compared "
                 "to the PSS [the paper's times; 'around' is 5.1's word]",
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
        response = [c for c in passive.index if c in _RESPONSE_COLUMNS]
        claims += [
            against_passive("qc_lqr_outperforms", "5.1", "for all simulated instances ... the "
                            "GA-LQR optimised ASS for the QC model outperformed the PSS [every "
                            "response measure but the actuator force]", passive, actives,
                            response, "no response measure above passive by more than 1 %",
                            "not_worse", "quarter"),
            against_passive("qc_lqr_comfort", "5.1", "which translates to improved ride comfort "
                            "(sprung mass acceleration) [RMS and peak body acceleration, a_w]",
                            passive, actives, ["rms_sprung_acc", "peak_sprung_acc", "a_w"],
                            "RMS and peak body acceleration and a_w lower than passive",
                            model="quarter"),
            against_passive("qc_lqr_unsprung_acc", "5.1", "[improved] tyre deflection (unsprung "
                            "mass acceleration) for the ASS [RMS wheel acceleration, peak tyre "
                            "deflection]", passive, actives,
                            ["rms_unsprung_acc", "peak_tyre_deflection"],
                            "RMS wheel acceleration and peak tyre deflection lower than passive",
                            model="quarter"),
            against_passive("qc_lqr_ride_quality_significant", "conclusions", "The optimised "
                            "quarter car active suspension model shows a significant improvement "
                            "in ride quality [a_w, RMS body acceleration]", passive, actives,
                            ["a_w", "rms_sprung_acc"],
                            "a_w and RMS body acceleration lower than passive by at least 10 %",
                            "significant", "quarter"),
        ]
    else:
        claims += [
            against_passive("qc_cb_comfort_prominent", "5.2", "The prominent improvement in the "
                            "rider comfort can be observed considering the VST [settling time, "
                            "a_w]", passive, actives, ["settling_time", "a_w"],
                            "settling time and a_w lower than passive by at least 10 %",
                            "significant", "quarter"),
            against_passive("qc_cb_peak_zs_considerable", "5.2", "The peak amplitudes of the "
                            "sprung mass displacement ... is reduced considerably", passive,
                            actives, ["peak_sprung_disp"],
                            "peak body displacement lower than passive by at least 15 %",
                            "considerable", "quarter"),
        ]
    # 5.2: "In both the approaches ... maximum suspension travel is less than 0.127m ..."
    claims += [
        below(f"{pre}_travel_limit", "5.2", "In both the approaches ... the values of maximum "
              "suspension travel is less than 0.127m", passive, actives, "peak_travel", 0.127, "m"),
        about(f"{pre}_travel_002", "5.2", "[In both the approaches the travel] stayed at the "
              "nominal value of around 0.02m", {v: float(r["peak_travel"]) for v, r in actives.items()},
              0.02, "about 0.02 m", " m", actives),
        below(f"{pre}_acc_45", "5.2", "[In both the approaches] the maximum value of the sprung "
              "mass acceleration observed was less than 4.5m/s^2", passive, actives,
              "peak_sprung_acc", 4.5, "m/s²"),
        below(f"{pre}_acc_1", "5.2", "[In both the approaches the maximum sprung mass "
              "acceleration] was below 1 m/s^2", passive, actives, "peak_sprung_acc", 1.0, "m/s²"),
    ]
    return claims


# the response measures of a metrics table ("outperformed": every one but the actuator force)
_RESPONSE_COLUMNS = ("rms_sprung_acc", "peak_sprung_acc", "peak_jerk", "peak_sprung_disp",
                     "peak_sprung_vel", "a_w", "mtvv", "vdv", "peak_travel",
                     "peak_tyre_deflection", "peak_unsprung_disp", "peak_unsprung_vel",
                     "peak_unsprung_acc", "rms_unsprung_acc", "settling_time")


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
        settling(f"{pre}_vst", section, "A reduction from around 20 seconds to 6 seconds can "
                 "be observed in the VST" if approach == "GA-LQR" else "The VST reduced from 20 "
                 "to 5 seconds for the fully optimised ASS case [the paper's times; 'around' is "
                 "5.3's word]",
                 float(passive["settling_time"]), 20.0,
                 {v: float(r["settling_time"]) for v, r in actives.items()}, vst, actives,
                 "full"),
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
            _vibrations_die(passive, actives, end_of_input),
            against_passive("fc_cb_heave_30", "5.4", "the maximum displacement of the sprung "
                            "mass has reduced by more than 30%", passive, actives,
                            ["peak_sprung_disp"], "peak heave lower by at least 30 %", 30.0,
                            "full"),
            against_passive("fc_cb_road_holding", "5.4", "This indicates an appreciable road "
                            "holding compared to the PSS [peak tyre deflection, every corner]",
                            passive, actives, [f"peak_tyre_deflection_{c}" for c in CORNERS],
                            "peak tyre deflection lower than passive by at least 10 % at every "
                            "corner", "significant"),
            against_passive("fc_cb_pitch_acc_amplitude", "5.4", "the [pitch] acceleration "
                            "amplitude range is lower [peak pitch acceleration]", passive, actives,
                            ["peak_pitch_acc"], "peak pitch acceleration lower than passive",
                            model="full"),
        ]
    else:
        claims += [
            against_passive("fc_lqr_heave", "5.3", "A considerable reduction in the sprung mass "
                            "displacement can be observed in Figure 8 (e)", passive, actives,
                            ["peak_sprung_disp"], "peak heave lower than passive by at least 15 %",
                            "considerable", "full"),
            against_passive("fc_lqr_road_holding", "5.3", "This indicates an appreciable road "
                            "holding [peak tyre deflection, every corner]", passive, actives,
                            [f"peak_tyre_deflection_{c}" for c in CORNERS],
                            "peak tyre deflection lower than passive by at least 10 % at every "
                            "corner", "significant"),
            against_passive("fc_lqr_pitch_amplitude", "5.3", "With regards to pitch angular "
                            "acceleration furnished in Figure 8 (c), for the ASS, the acceleration "
                            "amplitude range is lower [peak pitch acceleration and angle]", passive,
                            actives, ["peak_pitch_acc", "peak_pitch"],
                            "peak pitch acceleration and peak pitch lower than passive",
                            model="full"),
            against_passive("fc_lqr_comfort", "conclusions", "the genetic algorithm provides the "
                            "optimisation solution to get PID parameters for achieving a better "
                            "response [a_w]", passive, actives, ["a_w"],
                            "a_w lower than passive", model="full"),
            against_passive("fc_lqr_amplitudes_considerable", "conclusions", "For the optimised "
                            "system, the amplitudes of the displacements, velocities and "
                            "accelerations are reduced considerably [peaks of heave, pitch and "
                            "roll]", passive, actives,
                            ["peak_sprung_disp", "peak_sprung_vel", "peak_sprung_acc", "peak_pitch",
                             "peak_pitch_rate", "peak_pitch_acc", "peak_roll", "peak_roll_rate",
                             "peak_roll_acc"],
                            "peak heave, pitch and roll displacement, velocity and acceleration "
                            "lower than passive by at least 15 %", "considerable", "full"),
        ]
    return claims


def _vibrations_die(passive, actives, end_of_input):
    """5.4's "the vibrations die down as soon as the rear wheel passes the second bump": the
    heave, pitch and roll settled within 0.5 s of the last wheel leaving the last bump."""
    limit = end_of_input + 0.5
    signals = {"settling_time": "heave", "settling_time_pitch": "pitch",
               "settling_time_roll": "roll"}
    checks = {v: [check(f"{name} settling time [s]", r[c], limit, "at_most")
                  for c, name in signals.items()] for v, r in actives.items()}
    ours = {v: ", ".join(f"{name} {float(r[c]):.2f} s" for c, name in signals.items())
            for v, r in actives.items()}
    return checked("fc_cb_vibrations_die", "5.4", "The vibrations die down as soon as the rear "
                   "wheel passes the second bump [heave, pitch and roll settled within 0.5 s of "
                   "the road's end]", f"settled by {limit:.2f} s", checks, ours,
                   f"heave, pitch and roll settled by {limit:.2f} s", actives, "full", active=True)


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
    if model == "quarter":
        claims.append(lower_than("qc_cb_better", "conclusions", "the objective function utilised "
                                 "in the quarter car model provided the best performance leading "
                                 "to its use in the full car model [the CB objective's design: "
                                 "lower a_w than GA-LQR's]", cb, lqr, "a_w",
                                 "GA-CB's a_w lower than GA-LQR's", model,
                                 "GA-CB better (lower a_w)"))
        shown = ["peak_travel", "peak_sprung_disp", "peak_unsprung_disp", "settling_time"]
        claims.append(within_of("qc_lqr_cb_slight", "5.2", "there is only a slight difference in "
                                "the performance of the GA-LQR and GA-CB optimization approach "
                                "[the responses of Figures 6-7: travel, body and wheel "
                                "displacement, settling time]", cb, lqr, shown,
                                "GA-CB's peak travel, body and wheel displacement and settling "
                                "time each within 5 % of GA-LQR's", model, "slight"))
    return claims


def optimisation(pre, section, optimum: dict, passive: dict, paper: dict, stages=None,
                 rows=None):
    """The GA's own results, from the costs J under each variant's objective (``optimum``,
    ``passive``, ``paper``: variant -> J of this study's optimum, of the passive car, of the
    paper's published design): the Conclusions' "the genetic algorithm can be used to perform
    a successful optimisation" (the optimum below passive, and not above the paper's design by
    more than 1 %); for GA-CB the published design's optimality (the paper's J not above ours
    by more than 1 %); with ``stages`` (variant -> {stage: J}, the last the full one) the
    Conclusions' "more control parameters to converge to the optimal solution" (the last
    stage's J at most every earlier stage's, 1e-6 relative: the search spaces are nested)."""
    model = "quarter" if pre.startswith("qc") else "full"
    tables = {"qc_lqr": "Table 3", "qc_cb": "Tables 3, 5", "fc_lqr": "Table 4", "fc_cb": "Tables 4, 5"}
    cost = lambda x: f"{x:.5g}"
    checks = {v: [check("J optimum against J passive", optimum[v], passive[v], "below"),
                  check(f"J optimum against J paper ({tables[pre]}) + 1 %", optimum[v],
                        paper[v] * (1 + BANDS["reduced"]), "at_most")] for v in optimum}
    ours = {v: f"J {cost(optimum[v])}, passive {cost(passive[v])}, paper {cost(paper[v])}"
            for v in optimum}
    found = [checked(f"{pre}_ga_successful", "conclusions", "the genetic algorithm can be used "
                     "to perform a successful optimisation [J of the optimum below passive's, not "
                     "above the paper's design's]", "successful: J below passive and the paper's",
                     checks, ours, "J below passive's and at most 1 % above the paper design's",
                     rows, model)]
    if pre.endswith("_cb"):
        checks = {v: [check("J paper against J optimum + 1 %", paper[v],
                            optimum[v] * (1 + BANDS["reduced"]), "at_most")] for v in optimum}
        found.append(checked(
            f"{pre}_paper_design_optimal", "5.2" if model == "quarter" else "5.4",
            f"Optimised ... GA-CB [parameters] ({tables[pre]}) [optimal: no design of lower cost "
            "J under the CB objective]", "the published design optimal", checks, ours,
            "the paper's J at most 1 % above this study's optimum"))
    if stages:
        checks, ours = {}, {}
        for v, js in stages.items():
            *earlier, last = js
            checks[v] = [check(f"J {last} against J {s} (+1e-6)", js[last], js[s] * (1 + 1e-6),
                               "at_most") for s in earlier]
            ours[v] = ", ".join(f"{s}: {cost(j)}" for s, j in js.items())
        found.append(checked(
            f"{pre}_stage3_lowest_cost", "conclusions", "pertaining to the availability of more "
            "control parameters to converge to the optimal solution [stage 3 (Ks, Cs and PID) "
            "reaches the lowest J]", "the most parameters, the lowest J", checks, ours,
            "the last stage's J at most every earlier stage's"))
    return found


def delay_induces(with_delay, without_delay, delay):
    """Notebook 04: the passive full car's peak roll and pitch with the left/right delay
    (``with_delay``, a metrics row) and on the same road without it (``without_delay``).
    Roll: at least 1e-6 rad with the delay, below 1e-9 rad (numerically zero) and lower by
    more than 1 % without it; pitch: lower by more than 1 % without it."""
    roll = [check("peak roll with the delay [rad]", with_delay["peak_roll"], 1e-6, "at_least"),
            check("peak roll without the delay [rad]", without_delay["peak_roll"], 1e-9, "below"),
            check("peak roll without against with the delay", without_delay["peak_roll"],
                  with_delay["peak_roll"], "lower", BANDS["reduced"])]
    pitch = [check("peak pitch without against with the delay", without_delay["peak_pitch"],
                   with_delay["peak_pitch"], "lower", BANDS["reduced"])]
    def shown(c, value):
        # a roll of rounding noise (1e-14 rad) differs in every digit from one CPU's BLAS to
        # another's: it is shown as what it is, not as its digits
        return (f"below {_value(c, 1e-9)} (numerically zero)" if abs(value) < 1e-9
                else _value(c, value))

    text = lambda c: (f"{delay:g} s delay: {shown(c, float(with_delay[c]))}; no delay: "
                      f"{shown(c, float(without_delay[c]))}")
    return [
        checked("fc_delay_induces_roll", "5.3; conclusions", "The delay is maintained between "
                "the bumps on the right and left side of the vehicle to induce rolling movement "
                "[a delayed bump on the right side induces the rolling motion]",
                "roll with the delay, none without", {"passive": roll},
                {"passive": text("peak_roll")}, "peak roll with the delay, zero without it"),
        checked("fc_delay_induces_pitch", "conclusions", "A delayed bump on the right side ... "
                "induces the rolling and pitching motion to the vehicle [peak pitch with the "
                "delay higher than without]", "more pitch with the delay", {"passive": pitch},
                {"passive": text("peak_pitch")},
                "peak pitch without the delay lower by more than 1 %"),
    ]


def full_car_constraints(passive, actives, g: dict, closed_loop: dict):
    """The Conclusions' sentences on the full car's GA-CB constraints (section 4.3): each
    variant's GA-CB design (``actives``: variant -> metrics row) meets the constraints it was
    optimised under (``g``: variant -> {constraint: value} under that variant); the
    frequencies judged on the closed loop (``closed_loop``: variant -> the design's g under
    the physical variant, whose g15-g20 take the PID into account); the jerk also against
    passive."""
    names = lambda first, last: [f"g{i}" for i in range(first, last + 1)]
    cases = [
        ("fc_cb_acc_constraints", "The sprung mass acceleration constraints provide control over "
         "the maximum as well as RMS acceleration [g1, g6 met]", ["g1", "g6"], g),
        ("fc_cb_wheel_constraint_met", "road handling is taken care of by the unsprung mass "
         "displacement constraint [g11-g14 met]", names(11, 14), g),
        ("fc_cb_tyre_constraints", "The tyre deflection constraints help in reducing the dynamic "
         "forces of the tyres [g7-g10 met]", names(7, 10), g),
        ("fc_cb_travel_constraints", "The suspension travel constraints help in reducing the "
         "possibility of suspension hitting the suspension stops [g2-g5 met]", names(2, 5), g),
        ("fc_cb_frequencies_assured", "the comfortable ride frequency as well as the roll and "
         "pitch frequencies are assured [g15, g16, g18, g19, g20 met by the closed loop]",
         ["g15", "g16", "g18", "g19", "g20"], closed_loop),
        ("fc_cb_force_limits", "The constraints applied to the actuating forces as any actuator "
         "can provide a limited amount of force [g21-g24 met]", names(21, 24), g),
    ]
    found = [constraints_met(id, "conclusions", claim, {v: {f"GA-CB {v}": values[v]} for v in actives},
                             chosen, "by the GA-CB design of each variant"
                             + (" (closed loop)" if values is closed_loop else ""), actives, "full")
             for id, claim, chosen, values in cases]
    jerk = {v: [check("g17", g[v]["g17"], CONSTRAINT_TOLERANCE, "at_most"),
                check("peak_jerk", r["peak_jerk"], passive["peak_jerk"], "lower", BANDS["reduced"])]
            for v, r in actives.items()}
    ours = {v: f"g17 {float(g[v]['g17']):+.3g}; {_value('peak_jerk', float(r['peak_jerk']))} "
               f"({_change(float(r['peak_jerk']), float(passive['peak_jerk']))})"
            for v, r in actives.items()}
    found.append(checked("fc_cb_jerk", "conclusions", "The added constraint on the jerk "
                         "experienced by the occupants of the vehicle reduces the sudden changes "
                         "in the acceleration [g17 met, peak jerk lower than passive]",
                         "g17 met and the jerk reduced", jerk, ours,
                         "g17 met and peak jerk lower than passive", actives, "full", active=True))
    return found


def designs_compared(qc: dict, fc: dict, qc_g: dict, variants=("printed", "physical")):
    """Notebook 07's claims across the designs (``qc``, ``fc``: label -> metrics row, the
    labels of notebook 07; ``qc_g``: variant -> label -> {constraint: g} under that variant):
    5.2's "In both the approaches the physical constraints ... are followed" and "similar
    results", 5.3's "Similar performance ... in the case of quarter car", 5.4's "similar
    results (Figure 9)", and the Conclusions' "are high", "the best performance" and "the
    best ... balance"."""
    P = "passive (Table 2)"
    own = lambda table, v: {label: row for label, row in table.items()
                            if not any(label.endswith(f" {o}") for o in variants if o != v)}
    found = [constraints_met(
        "qc_constraints_met", "5.2", "In both the approaches the physical constraints mentioned "
        "in the GA-CB sections are followed [g1-g8 of the GA-LQR and GA-CB designs]",
        {v: {f"GA-LQR {v}": qc_g[v][f"GA-LQR {v}"], f"GA-CB {v}": qc_g[v][f"GA-CB {v}"]} for v in variants},
        [f"g{i}" for i in range(1, 9)], "by this study's GA-LQR and GA-CB designs of each "
        "variant (the paper's designs shown, not judged)",
        {v: [qc[f"GA-LQR {v}"], qc[f"GA-CB {v}"]] for v in variants},
        "quarter", shown={f"{label} ({v})": qc_g[v][label] for v in variants
                          for label in qc_g[v] if label.startswith("paper")})]

    both = lambda table, a, b, columns: {v: [(c, table[f"{a} {v}"][c], table[P][c], table[f"{b} {v}"][c],
                                              table[P][c]) for c in columns] for v in variants}
    qc_shown = ["peak_travel", "peak_sprung_disp", "peak_unsprung_disp", "settling_time"]
    found.append(similar(
        "qc_cb_similar_to_lqr", "5.2", "the GA-CB optimisation showed similar results in all "
        "simulated instances as was observed for the GA-LQR approach [travel, body and wheel "
        "displacement, settling time: the same direction against passive]",
        both(qc, "GA-CB", "GA-LQR", qc_shown),
        "GA-CB changes travel, body and wheel displacement and settling time against passive "
        "the way GA-LQR does", {v: [qc[f"GA-CB {v}"], qc[f"GA-LQR {v}"]] for v in variants},
        "quarter", ("GA-CB", "GA-LQR")))
    pairs = {}
    for v in variants:
        a, b = fc[f"GA-LQR {v}"], qc[f"GA-LQR {v}"]
        pairs[v] = ([(f"peak_travel_{c}", a[f"peak_travel_{c}"], fc[P][f"peak_travel_{c}"],
                      b["peak_travel"], qc[P]["peak_travel"]) for c in CORNERS]
                    + [("peak_sprung_disp", a["peak_sprung_disp"], fc[P]["peak_sprung_disp"],
                        b["peak_sprung_disp"], qc[P]["peak_sprung_disp"])]
                    + [(f"peak_unsprung_disp_{c}", a[f"peak_unsprung_disp_{c}"],
                        fc[P][f"peak_unsprung_disp_{c}"], b["peak_unsprung_disp"],
                        qc[P]["peak_unsprung_disp"]) for c in CORNERS]
                    + [("settling_time", a["settling_time"], fc[P]["settling_time"],
                        b["settling_time"], qc[P]["settling_time"])])
    found.append(similar(
        "fc_lqr_similar_to_qc", "5.3", "Similar performance of the ASS over the PSS has been "
        "observed in the case of quarter car model results [travel and wheel displacement at "
        "every corner, heave, settling time: the same direction against passive]", pairs,
        "the full car's GA-LQR design changes travel, heave, wheel displacement and settling "
        "time against passive the way the quarter car's does",
        {v: [fc[f"GA-LQR {v}"], qc[f"GA-LQR {v}"]] for v in variants}, "full",
        ("full car", "quarter car")))
    fc_shown = ([f"peak_travel_{c}" for c in CORNERS] + [f"peak_unsprung_disp_{c}" for c in CORNERS]
                + ["peak_sprung_disp", "peak_pitch", "peak_roll"])
    found.append(similar(
        "fc_cb_similar_to_lqr", "5.4", "the GA-CB optimisation showed similar results (Figure 9) "
        "as was for observed for the GA-LQR optimisation in terms of suspension travel ... roll "
        "angle [travel and wheel displacement at every corner, heave, pitch, roll]",
        both(fc, "GA-CB", "GA-LQR", fc_shown),
        "GA-CB changes travel, wheel displacement, heave, pitch and roll against passive the "
        "way GA-LQR does", {v: [fc[f"GA-CB {v}"], fc[f"GA-LQR {v}"]] for v in variants}, "full",
        ("GA-CB", "GA-LQR")))

    amplitudes = ["peak_sprung_disp", "peak_sprung_vel", "peak_sprung_acc", "peak_unsprung_disp",
                  "peak_unsprung_vel", "peak_unsprung_acc"]
    checks = {v: [check(f"{c}: GA-{a} {v} against passive", qc[f"GA-{a} {v}"][c], qc[P][c], "lower",
                        BANDS["reduced"]) for a in ("LQR", "CB") for c in amplitudes] for v in variants}
    ours = {v: "; ".join(f"GA-{a}: " + ", ".join(f"{metric_name(c)} {_change(float(qc[f'GA-{a} {v}'][c]), float(qc[P][c]))}"
                                                 for c in amplitudes) for a in ("LQR", "CB"))
            for v in variants}
    found.append(checked(
        "qc_passive_amplitudes_high", "conclusions", "[of the passive quarter car] the amplitude "
        "of displacements, velocities and accelerations for sprung and unsprung masses are high "
        "[above every optimised active design's]", "passive higher than the active designs",
        checks, ours, "every active design's peak body and wheel displacement, velocity and "
        "acceleration lower than passive", {v: [qc[f"GA-LQR {v}"], qc[f"GA-CB {v}"]] for v in variants},
        "quarter", active=True))

    found.append(lowest(
        "qc_cb_best_performance", "conclusions", "This model shows the best performance amongst "
        "the quarter car models [the GA-CB design: the lowest a_w of the quarter-car designs]",
        {v: own(qc, v) for v in variants}, {v: f"GA-CB {v}" for v in variants}, "a_w",
        "GA-CB's a_w the lowest of the quarter-car designs (passive, optimised passive, GA-LQR, "
        "the paper's)", "quarter"))
    found.append(non_dominated(
        "qc_cb_best_balance", "conclusions", "the active suspension system with optimised spring "
        "stiffnesses, damping coefficients and PID gains provides the best rider comfort and road "
        "handling balance [quarter car: a_w and peak tyre deflection, non-dominated]",
        {v: own(qc, v) for v in variants}, {v: f"GA-CB {v}" for v in variants},
        ("a_w", "peak_tyre_deflection"), "no quarter-car design lower on both a_w and peak tyre "
        "deflection than GA-CB's", "quarter"))
    worst = {label: row.copy() for label, row in fc.items()}
    for row in worst.values():
        row["worst_tyre_deflection"] = max(float(row[f"peak_tyre_deflection_{c}"]) for c in CORNERS)
    found.append(non_dominated(
        "fc_cb_best_balance", "conclusions", "the active suspension system with optimised spring "
        "stiffnesses, damping coefficients and PID gains provides the best rider comfort and road "
        "handling balance [full car: a_w and the worst corner's peak tyre deflection, "
        "non-dominated]", {v: own(worst, v) for v in variants}, {v: f"GA-CB {v}" for v in variants},
        ("a_w", "worst_tyre_deflection"), "no full-car design lower on both a_w and the worst "
        "corner's peak tyre deflection than GA-CB's", "full"))
    return found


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
        found = _claim(f"{pre}_random_{'comfort' if column.startswith('a_w') else 'holding'}",
                       EXTENSION_SECTION, claim, "better than passive", evidence, ours,
                       f"{what} lower than passive at every class and speed")
        found["extension"] = True
        claims.append(found)
    return claims


# the random roads test the abstract's aim on roads the paper did not ride (an extension)
EXTENSION_SECTION = "abstract (aim; roads the paper did not test)"
