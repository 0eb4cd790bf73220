"""The verdict rules of claims.py's docstring (docs/decisions.md §7), two ways:

* constructed cases, one per rule, on small hand-made metric rows whose right verdict is known:
  per variant then across variants, every corner, the numeric band of each qualifier, no
  "partly" for direction alone, designs in effect passive, limits the passive car meets too;
* every claim of every committed reference (data/reference/*.json): its verdict recomputed
  from the numbers stored with it, by the written rules implemented here anew, and the band of
  each test checked against the paper's wording in the quote.
"""
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from suspension_helpers import claims

REFERENCES = sorted((Path(__file__).resolve().parents[1] / "data" / "reference").glob("*.json"))

# a passive quarter car's metrics and a full car's (only the columns the cases use)
PASSIVE = pd.Series({"peak_travel": 0.10, "peak_sprung_acc": 3.0, "peak_sprung_disp": 0.10,
                     "a_w": 1.0, "peak_force": 0.0, "peak_tyre_deflection": 0.002})
FC_PASSIVE = pd.Series({**{f"peak_travel_{c}": 0.10 for c in claims.CORNERS},
                        **{f"peak_force_{c}": 0.0 for c in claims.CORNERS},
                        "peak_sprung_disp": 0.10, "rms_roll_acc": 1.0})
ACTIVE = {"peak_force": 100.0}                        # 25 % of the 400 N limit
FC_ACTIVE = {f"peak_force_{c}": 300.0 for c in claims.CORNERS}


def qc(**values):
    return pd.Series({**PASSIVE.to_dict(), **ACTIVE, **values})


def fc(**values):
    return pd.Series({**FC_PASSIVE.to_dict(), **FC_ACTIVE, **values})


def verdict(claim):
    return claim["verdict"]


def reduced(actives, column="peak_travel", wording="reduced", passive=PASSIVE):
    return claims.against_passive("x", "5.1", "q", passive, actives, [column], "w", wording)


# --------------------------------------------------------------------------
# constructed cases
# --------------------------------------------------------------------------

def test_per_variant_then_across_variants():
    both = {"printed": qc(peak_travel=0.05), "physical": qc(peak_travel=0.08)}
    assert verdict(reduced(both)) == "reproduced"
    one = {"printed": qc(peak_travel=0.05), "physical": qc(peak_travel=0.0995)}   # -0.5 %
    assert verdict(reduced(one)) == "partly"
    none = {"printed": qc(peak_travel=0.12), "physical": qc(peak_travel=0.10)}
    found = reduced(none)
    assert verdict(found) == "not reproduced"
    assert found["ours"]["printed"] == "0.12 m (+20.0 %)"             # one sign convention


def test_every_corner_means_every_corner():
    """Three corners lower under both variants, the fourth higher: not reproduced (the pooled
    rule of before said partly)."""
    three = fc(**{f"peak_travel_{c}": 0.05 for c in ("fl", "fr", "rl")}, peak_travel_rr=0.118)
    found = claims.against_passive("x", "5.3", "q", FC_PASSIVE, {"printed": three, "physical": three},
                                   [f"peak_travel_{c}" for c in claims.CORNERS], "w")
    assert verdict(found) == "not reproduced"
    assert all(len(e["checks"]) == 4 for e in found["evidence"].values())


@pytest.mark.parametrize("wording, change, holds", [
    ("considerable", -0.14, False), ("considerable", -0.16, True),
    ("significant", -0.07, False), ("significant", -0.12, True),
    ("reduced", -0.005, False), ("reduced", -0.02, True),
    (30.0, -0.29, False), (30.0, -0.31, True),
    ("unchanged", 0.09, True), ("unchanged", -0.11, False),
    ("slight", 0.04, True), ("slight", 0.06, False),
])
def test_each_qualifier_has_its_band(wording, change, holds):
    design = fc(peak_sprung_disp=0.10 * (1 + change))
    found = claims.against_passive("x", "5.4", "q", FC_PASSIVE, {"printed": design, "physical": design},
                                   ["peak_sprung_disp"], "w", wording, "full")
    assert verdict(found) == ("reproduced" if holds else "not reproduced")


def test_direction_alone_is_never_partly_where_the_paper_gives_a_number():
    """"about 17 % lower" on a 1.58 % reduction, and "VST 25 -> 7 s" on a passive car that
    settles in 6.6 s and designs 11-19 % sooner: not reproduced (before: partly)."""
    changes = {"printed": -1.58, "physical": -1.6}
    assert verdict(claims.about("x", "5.1", "q", changes, -17.0, "about -17 %", " %")) == "not reproduced"
    assert verdict(claims.about("x", "5.1", "q", {"printed": -14.0}, -17.0, "p", " %")) == "reproduced"
    rows = {"printed": qc(), "physical": qc()}
    vst = claims.settling("x", "5.1", "q", 6.6, 25.0, {"printed": 5.9, "physical": 5.3}, 7.0, rows)
    assert verdict(vst) == "not reproduced"
    assert verdict(claims.settling("x", "5.1", "q", 24.0, 25.0, {"printed": 7.5, "physical": 6.0},
                                   7.0, rows)) == "reproduced"


def test_settling_explains_a_passive_time_the_model_cannot_give():
    f, zeta = 1.2, 0.25
    found = claims.settling("x", "5.1", "q", 4.0, 25.0, body=(f, zeta))
    assert verdict(found) == "not reproduced"
    assert f"decays to 2 % in {np.log(50) / (zeta * 2 * np.pi * f):.1f} s" in found["reason"]
    assert verdict(claims.settling("x", "5.1", "q", 24.0, 25.0)) == "reproduced"


def test_a_design_in_effect_passive_cannot_carry_an_active_claim():
    """The quarter car's earlier physical optimum: gains at 1 and a peak force of 0.033 N, with
    a lower a_w than passive; the genuinely active printed optimum has a higher one. The claim
    "active suspension gives superior comfort" is then not reproduced (before: partly)."""
    actives = {"printed": qc(a_w=1.2), "physical": qc(a_w=0.9, peak_force=0.033)}
    found = claims.against_passive("x", "abstract", "q", PASSIVE, actives, ["a_w"], "w")
    assert verdict(found) == "not reproduced"
    assert found["evidence"]["physical"]["in_effect_passive"]
    assert "in effect passive" in found["reason"]
    active = {"printed": qc(a_w=0.9, peak_force=4.1), "physical": qc(a_w=0.9, peak_force=4.1)}
    assert verdict(claims.against_passive("x", "a", "q", PASSIVE, active, ["a_w"], "w")) == "reproduced"
    # on the full car the ratio is each corner's peak over its own limit (1000 N front, 1500 rear)
    quiet = fc(**{f"peak_force_{c}": 9.0 for c in claims.CORNERS})
    assert claims.force_ratio(quiet, "full") == pytest.approx(0.009)
    # GA-CB against GA-LQR: either design in effect passive, and the comparison cannot hold
    better = claims.lower_than("x", "5.2", "q", {"physical": qc(a_w=0.9)},
                               {"physical": qc(a_w=1.0, peak_force=0.01)}, "a_w", "w", "quarter", "p")
    assert verdict(better) == "not reproduced" and "in effect passive" in better["reason"]


def test_a_limit_the_passive_car_meets_too_is_marked():
    actives = {"printed": qc(peak_sprung_acc=0.9), "physical": qc(peak_sprung_acc=0.8)}
    loose = claims.below("x", "5.2", "q", PASSIVE, actives, "peak_sprung_acc", 4.5, "m/s²")
    tight = claims.below("x", "5.2", "q", PASSIVE, actives, "peak_sprung_acc", 1.0, "m/s²")
    assert verdict(loose) == verdict(tight) == "reproduced"
    assert loose["passive_too"] and "holds for passive too" in loose["reason"]
    assert not tight["passive_too"]
    assert "holds for passive too" in claims.ledger([loose])["verdict"].iloc[0]
    half = {"printed": qc(peak_sprung_acc=0.9), "physical": qc(peak_sprung_acc=1.1)}
    assert verdict(claims.below("x", "5.2", "q", PASSIVE, half, "peak_sprung_acc", 1.0, "m/s²")) == "partly"


def test_the_cause_of_a_disagreement():
    """claims.cause_of names what makes a claim fail, in CAUSES' order: an optimum in effect
    passive, a passive settling time the model cannot give, a design worse than passive, an
    effect smaller than the paper's qualifier, a value outside the paper's number, a limit."""
    worse = reduced({"printed": qc(peak_travel=0.12), "physical": qc(peak_travel=0.11)})
    smaller = reduced({"printed": qc(peak_travel=0.095)}, wording="considerable")
    idle = claims.against_passive("x", "a", "q", PASSIVE, {"physical": qc(a_w=0.9, peak_force=0.01)}, ["a_w"], "w")
    number = claims.about("x", "5.1", "q", {"printed": -1.6}, -17.0, "about -17 %", " %")
    rows = {"printed": qc()}
    settle = claims.settling("x", "5.1", "q", 6.6, 25.0, {"printed": 5.0}, 7.0, rows)
    limit = claims.below("x", "5.2", "q", PASSIVE, {"printed": qc(peak_sprung_acc=1.2)}, "peak_sprung_acc", 1.0, "m/s²")
    held = reduced({"printed": qc(peak_travel=0.05)})
    assert [c["cause"] for c in (worse, smaller, idle, number, settle, limit, held)] == [
        "worse", "smaller", "in effect passive", "number", "settling", "limit", None]
    assert set(claims.CAUSES) == {"worse", "smaller", "in effect passive", "number", "settling", "limit"}


def test_summary_and_ledger_count_every_claim():
    made = [claims.about(f"c{i}", "5.1", "q", {"a": v}, 1.0, "p") for i, v in enumerate([1.0, 1.1, 9.0])]
    assert claims.summary(made) == "2 of 3 of the paper's claims reproduced (0 partly)"
    table = claims.ledger(made)
    assert list(table["verdict"]) == ["reproduced", "reproduced", "not reproduced"]
    shown = set(map(str, table.index)) | set(map(str, table.to_numpy().ravel()))
    assert not {"c0", "c1", "c2"} & shown                 # the ids stay in results.json


# --------------------------------------------------------------------------
# every committed verdict, recomputed from its numbers
# --------------------------------------------------------------------------

def _holds(check) -> bool:
    """Rule 3's tests, implemented here from the docstring (not imported)."""
    v, r, band = check["value"], check["reference"], check["band"]
    if not (np.isfinite(v) and np.isfinite(r)):
        return False
    return {"lower": lambda: v < r * (1 - band), "within": lambda: abs(v - r) <= band * abs(r),
            "below": lambda: v < r, "at_most": lambda: v <= r, "at_least": lambda: v >= r}[check["test"]]()


def _committed_claims():
    for path in REFERENCES:
        for claim in json.loads(path.read_text(encoding="utf-8")).get("claims", []):
            yield pytest.param(claim, id=f"{path.stem[:2]}-{claim['id']}")


@pytest.mark.parametrize("claim", list(_committed_claims()))
def test_every_committed_verdict_follows_from_its_numbers(claim):
    if claim["verdict"] == "not testable":
        assert claim["reason"] and not claim["evidence"]
        return
    holds = {}
    for variant, e in claim["evidence"].items():
        ok = all(_holds(c) for c in e["checks"]) and e["checks"]
        if "force_ratio" in e:                                  # rule 4
            assert e["in_effect_passive"] == (e["force_ratio"] < 0.01)
            ok = ok and not e["in_effect_passive"]
        assert e["holds"] == bool(ok), (variant, e)
        holds[variant] = bool(ok)
    expected = ("reproduced" if all(holds.values()) else
                "partly" if any(holds.values()) else "not reproduced")
    assert claim["verdict"] == expected
    if claim.get("passive_too") is not None:
        assert claim["passive_too"] == _holds(claim["passive_check"])


@pytest.mark.parametrize("claim", list(_committed_claims()))
def test_every_committed_test_keeps_the_papers_qualifier(claim):
    """The band of each test follows the quote's wording (rule 3): "considerable" at least
    15 %, "significant" at least 10 %, "more than X %" X %, "slight" within 5 %, "no
    significant" within 10 %, "about"/"around"/"almost" within 25 %; "at the four wheels"
    tests four corners."""
    quote = claim["claim"].lower()
    checks = [c for e in claim["evidence"].values() for c in e["checks"]]
    lowers = [c["band"] for c in checks if c["test"] == "lower"]
    withins = [c["band"] for c in checks if c["test"] == "within"]
    if "considerable" in quote or "considerably" in quote:
        assert lowers and min(lowers) >= 0.15
    if "significant improvement" in quote:
        assert lowers and min(lowers) >= 0.10
    more = re.search(r"more than (\d+) ?%", quote)
    if more:
        assert lowers and min(lowers) >= int(more.group(1)) / 100
    if "slight" in quote:
        assert withins and max(withins) <= 0.05
    if "no significant" in quote:
        assert withins and max(withins) <= 0.10
    if re.search(r"\b(about|around|almost)\b", quote):
        assert withins and max(withins) <= 0.25
    if re.search(r"\balmost\b", quote):
        for e in claim["evidence"].values():
            assert any(c["test"] == "at_most" for c in e["checks"])
    if "four wheels" in quote:
        for e in claim["evidence"].values():
            corners = {c["quantity"].rsplit("_", 1)[-1] for c in e["checks"]}
            assert corners == set(claims.CORNERS)


# --------------------------------------------------------------------------
# the kinds of claim added for the catalogue (issue 18 item 3), constructed cases
# --------------------------------------------------------------------------

def test_outperformed_means_no_measure_worse_than_passive():
    """"outperformed the PSS": every measure at most 1 % above passive; one measure 2 % above
    under one variant gives partly."""
    good = qc(peak_travel=0.05, a_w=1.005)                    # +0.5 %: not worse
    bad = qc(peak_travel=0.05, a_w=1.02)                      # +2 %: worse
    found = claims.against_passive("x", "5.1", "q", PASSIVE, {"printed": good, "physical": bad},
                                   ["peak_travel", "a_w"], "w", "not_worse", "quarter")
    assert verdict(found) == "partly"
    assert all(c["test"] == "at_most" for e in found["evidence"].values() for c in e["checks"])
    assert found["evidence"]["printed"]["checks"][1]["reference"] == pytest.approx(1.01)


def test_constraints_met_within_the_tolerance_of_table_1():
    met = {"d": {"g1": -0.2, "g2": 5e-4}}                       # under 1e-3: met
    broken = {"d": {"g1": -0.2, "g2": 2e-3}}
    found = claims.constraints_met("x", "c", "q", {"printed": met, "physical": broken},
                                   ["g1", "g2"], "by d")
    assert verdict(found) == "partly"
    assert "g2 +0.002 violated" in found["ours"]["physical"]
    assert verdict(claims.constraints_met("x", "c", "q", {"printed": met}, ["g1", "g2"], "")) == "reproduced"
    # every design of a variant must meet every constraint named
    two = {"a": {"g1": -1.0}, "b": {"g1": 0.01}}
    assert verdict(claims.constraints_met("x", "c", "q", {"printed": two}, ["g1"], "")) == "not reproduced"


def test_similar_means_the_same_direction_against_passive():
    """A lower where B is lower, A within 1 % where B is, A higher where B is higher."""
    same = [("travel", 0.05, 0.10, 0.08, 0.10), ("body", 0.1002, 0.10, 0.0998, 0.10),
            ("time", 3.0, 2.0, 2.5, 2.0)]
    rows = [qc(), qc()]
    found = claims.similar("x", "5.2", "q", {"printed": same}, "w", {"printed": rows}, "quarter")
    assert verdict(found) == "reproduced"
    assert [c["test"] for c in found["evidence"]["printed"]["checks"]] == ["lower", "within", "at_least"]
    for flipped in ([("travel", 0.12, 0.10, 0.08, 0.10)],          # A higher, B lower
                    [("body", 0.095, 0.10, 0.0998, 0.10)],          # A lower, B unchanged
                    [("time", 1.5, 2.0, 2.5, 2.0)]):                # A lower, B higher
        assert verdict(claims.similar("x", "5.2", "q", {"printed": flipped}, "w",
                                      {"printed": rows}, "quarter")) == "not reproduced"
    # a design in effect passive cannot carry it (rule 4)
    quiet = [qc(peak_force=0.01), qc()]
    assert verdict(claims.similar("x", "5.2", "q", {"printed": same}, "w", {"printed": quiet},
                                  "quarter")) == "not reproduced"


def test_the_best_is_the_lowest_of_the_designs_compared():
    table = {"passive": qc(a_w=1.0, peak_force=0.0), "lqr": qc(a_w=0.8), "cb": qc(a_w=0.7)}
    found = claims.lowest("x", "c", "q", {"printed": table}, {"printed": "cb"}, "a_w", "w", "quarter")
    assert verdict(found) == "reproduced"
    assert len(found["evidence"]["printed"]["checks"]) == 2         # every other design
    table["lqr"] = qc(a_w=0.69)
    found = claims.lowest("x", "c", "q", {"printed": table}, {"printed": "cb"}, "a_w", "w", "quarter")
    assert verdict(found) == "not reproduced" and "the lowest: lqr" in found["ours"]["printed"]
    # the lowest, but in effect passive
    table = {"passive": qc(a_w=1.0), "cb": qc(a_w=0.7, peak_force=1.0)}
    assert verdict(claims.lowest("x", "c", "q", {"printed": table}, {"printed": "cb"}, "a_w", "w",
                                 "quarter")) == "not reproduced"


def test_the_best_balance_is_non_dominated():
    """A trade-off (lower a_w, higher tyre deflection) is not dominated; a design lower on
    both dominates."""
    cb = qc(a_w=0.7, peak_tyre_deflection=0.003)
    trade = {"cb": cb, "passive": qc(a_w=1.0, peak_tyre_deflection=0.002)}
    found = claims.non_dominated("x", "c", "q", {"printed": trade}, {"printed": "cb"},
                                 ("a_w", "peak_tyre_deflection"), "w", "quarter")
    assert verdict(found) == "reproduced"
    assert found["evidence"]["printed"]["checks"][0]["value"] == pytest.approx(0.7)
    beaten = {**trade, "lqr": qc(a_w=0.6, peak_tyre_deflection=0.0025)}
    found = claims.non_dominated("x", "c", "q", {"printed": trade, "physical": beaten},
                                 {"printed": "cb", "physical": "cb"},
                                 ("a_w", "peak_tyre_deflection"), "w", "quarter")
    assert verdict(found) == "partly" and "dominated by lqr" in found["ours"]["physical"]


def test_the_optimisation_claims_compare_costs():
    """Successful: J below passive and at most 1 % above the paper's design; the paper's
    design optimal: its J at most 1 % above ours; more parameters: the last stage lowest."""
    found = {c["id"]: c for c in claims.optimisation(
        "qc_cb", "c", {"printed": 300.0, "physical": 0.11}, {"printed": 400.0, "physical": 0.10},
        {"printed": 3651.0, "physical": 0.111},
        stages={"printed": {"1": 302.0, "2": 304.7, "3": 300.0},
                "physical": {"1": 0.10827, "2": 0.2, "3": 0.10864}})}
    assert verdict(found["qc_cb_ga_successful"]) == "partly"          # physical: above passive
    assert verdict(found["qc_cb_paper_design_optimal"]) == "partly"   # physical: 0.111 <= 0.1111
    assert verdict(found["qc_cb_stage3_lowest_cost"]) == "partly"     # physical: stage 1 lower
    lqr = claims.optimisation("qc_lqr", "c", {"printed": 1.0}, {"printed": 2.0}, {"printed": 0.995})
    assert [c["id"] for c in lqr] == ["qc_lqr_ga_successful"]          # 1.0 <= 0.995 * 1.01
    assert verdict(lqr[0]) == "reproduced"
    assert verdict(claims.optimisation("qc_lqr", "c", {"printed": 1.0}, {"printed": 2.0},
                                       {"printed": 0.98})[0]) == "not reproduced"


def test_the_delay_induces_roll_and_pitch():
    with_delay = pd.Series({"peak_roll": 0.01, "peak_pitch": 0.02})
    found = claims.delay_induces(with_delay, pd.Series({"peak_roll": 1e-15, "peak_pitch": 0.015}), 0.25)
    assert [verdict(c) for c in found] == ["reproduced", "reproduced"]
    found = claims.delay_induces(with_delay, pd.Series({"peak_roll": 1e-4, "peak_pitch": 0.0199}), 0.25)
    assert [verdict(c) for c in found] == ["not reproduced", "not reproduced"]


def test_the_vibrations_die_on_heave_pitch_and_roll():
    every = {c: 1.0 for c in ("rms_pitch_acc", "rms_sprung_acc", "rms_roll_acc", "peak_pitch",
                              "peak_pitch_rate", "peak_pitch_acc", "settling_time_pitch_acc")}
    every.update({f"{kind}_{c}": 1.0 for c in claims.CORNERS for kind in (
        "rms_unsprung_acc", "peak_unsprung_disp", "peak_tyre_deflection")})
    settled = fc(**every, settling_time=6.0, settling_time_pitch=6.5, settling_time_roll=7.0)
    late_roll = fc(**every, settling_time=6.0, settling_time_pitch=6.5, settling_time_roll=8.8)
    passive = fc(**every, settling_time=20.0)
    found = {c["id"]: c for c in claims.full_car_active(
        passive, {"printed": late_roll, "physical": settled}, "GA-CB", end_of_input=7.0)
        if c["id"] == "fc_cb_vibrations_die"}
    claim = found["fc_cb_vibrations_die"]
    assert verdict(claim) == "partly"
    assert len(claim["evidence"]["printed"]["checks"]) == 3


def test_the_full_cars_constraint_claims():
    passive = fc(peak_jerk=10.0)
    design = fc(peak_jerk=9.0)
    g = {f"g{i}": -0.5 for i in range(1, 25)}
    broken = {**g, "g12": 0.03}
    closed = {**g, "g19": 1.5}
    found = {c["id"]: c for c in claims.full_car_constraints(
        passive, {"printed": design, "physical": design}, {"printed": g, "physical": broken},
        {"printed": closed, "physical": g})}
    assert verdict(found["fc_cb_wheel_constraint_met"]) == "partly"
    assert verdict(found["fc_cb_frequencies_assured"]) == "partly"      # closed loop, printed
    assert verdict(found["fc_cb_travel_constraints"]) == "reproduced"
    assert verdict(found["fc_cb_jerk"]) == "reproduced"
    up = claims.full_car_constraints(passive, {"printed": fc(peak_jerk=11.0)}, {"printed": g},
                                     {"printed": g})
    assert verdict([c for c in up if c["id"] == "fc_cb_jerk"][0]) == "not reproduced"


def test_slight_difference_on_several_responses():
    a = qc(peak_travel=0.05, peak_sprung_disp=0.10)
    b = qc(peak_travel=0.052, peak_sprung_disp=0.11)                   # -3.8 %, -9.1 %
    found = claims.within_of("x", "5.2", "q", {"printed": a}, {"printed": b},
                             ["peak_travel", "peak_sprung_disp"], "w", "quarter", "slight")
    assert verdict(found) == "not reproduced"
    assert len(found["evidence"]["printed"]["checks"]) == 2
    assert verdict(claims.within_of("x", "5.2", "q", {"printed": a}, {"printed": b},
                                    ["peak_travel"], "w", "quarter", "slight")) == "reproduced"


def test_summary_counts_an_extension_apart():
    paper = claims.about("a", "5.1", "q", {"v": 1.0}, 1.0, "p")
    beyond = {**claims.about("b", "abstract", "q", {"v": 9.0}, 1.0, "p"), "extension": True}
    assert claims.summary([paper, beyond]) == (
        "1 of 1 of the paper's claims reproduced (0 partly); 0 of 1 claims of an extension "
        "beyond the paper (roads it did not test) hold (0 partly)")


# --------------------------------------------------------------------------
# the catalogue of the paper's claims (data/paper/claims_catalogue.json) and the ledgers
# --------------------------------------------------------------------------

CATALOGUE = json.loads((Path(__file__).resolve().parents[1] / "data" / "paper"
                        / "claims_catalogue.json").read_text(encoding="utf-8"))


def _reference_ids() -> set:
    return {c["id"] for path in REFERENCES
            for c in json.loads(path.read_text(encoding="utf-8")).get("claims", [])}


def test_every_catalogue_entry_is_in_a_ledger_or_not_testable():
    for entry in CATALOGUE:
        assert entry["status"] in ("ledger", "not testable"), entry["quote"]
        assert not entry.get("proposed"), entry["quote"]
        if entry["status"] == "ledger":
            assert entry["claim_ids"], entry["quote"]


def test_every_not_testable_catalogue_entry_has_a_reason():
    for entry in CATALOGUE:
        if entry["status"] == "not testable":
            assert entry["reason"].strip() and not entry["claim_ids"], entry["quote"]


def test_every_catalogue_ledger_id_is_in_the_committed_references():
    """(a) every claim id of a "ledger" entry is a claim of some notebook's results."""
    found = _reference_ids()
    missing = sorted({i for e in CATALOGUE if e["status"] == "ledger" for i in e["claim_ids"]} - found)
    assert not missing, missing


def test_every_committed_claim_id_is_in_the_catalogue():
    """(b) every claim of the references is placed in the catalogue: as a ledger entry's
    claim, or (notebook 08) as an extension that tests a sentence beyond what the paper did."""
    placed = {i for e in CATALOGUE for i in e["claim_ids"] + e.get("tested_as_extension_by", [])}
    missing = sorted(_reference_ids() - placed)
    assert not missing, missing
