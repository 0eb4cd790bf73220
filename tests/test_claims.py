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


def test_summary_and_ledger_count_every_claim():
    made = [claims.about(f"c{i}", "5.1", "q", {"a": v}, 1.0, "p") for i, v in enumerate([1.0, 1.1, 9.0])]
    assert claims.summary(made) == "2 of 3 of the paper's claims reproduced (0 partly)"
    table = claims.ledger(made)
    assert list(table.index) == ["c0", "c1", "c2"]
    assert list(table["verdict"]) == ["reproduced", "reproduced", "not reproduced"]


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
